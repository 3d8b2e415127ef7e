"""An episode's frames at the export's rate: the state log's frames taken every
STATE_HZ / fps, as observation.state and action vectors."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from trajgen.environments.state_log import STATE_HZ, EpisodeStates
from trajgen.errors import InvalidValueError

__all__ = [
    "EXPORT_FPS",
    "EpisodeFrames",
    "action_names",
    "check_fps",
    "episode_frames",
    "state_names",
]

EXPORT_FPS = tuple(f for f in range(1, STATE_HZ + 1) if STATE_HZ % f == 0)
"""The frame rates an export takes (Hz): those that divide the state log's STATE_HZ, so
each frame is one logged state, none interpolated."""


def check_fps(fps: int) -> int:
    """fps when an export can take it; else InvalidValueError naming the valid rates."""
    if fps not in EXPORT_FPS:
        raise InvalidValueError(
            f"--fps {fps}: the export takes a rate that divides the state log's {STATE_HZ} Hz; "
            f"valid: {', '.join(map(str, EXPORT_FPS))}"
        )
    return fps


def state_names(joint_names: tuple[str, ...]) -> list[str]:
    """observation.state's names: the arm's joints (rad), then the gripper opening (m)."""
    return [*(f"{j}_rad" for j in joint_names), "gripper_opening_m"]


def action_names(joint_names: tuple[str, ...]) -> list[str]:
    """action's names: the commanded end-effector pose (the gripper pointing down, yaw
    about +z), the gripper command (0 open .. 1 closed), the joint targets (rad)."""
    return [
        "ee_x_m",
        "ee_y_m",
        "ee_z_m",
        "ee_yaw_rad",
        "gripper_command",
        *(f"{j}_target_rad" for j in joint_names),
    ]


@dataclass(frozen=True)
class EpisodeFrames:
    """N frames of one episode. qpos: (N, nq) for re-rendering. state: (N, J + 1) float32.
    action: (N, 5 + J) float32. timestamp: (N,) s from the episode's first frame (1/fps
    apart: the attempts' frames follow each other)."""

    qpos: NDArray[np.float32]
    state: NDArray[np.float32]
    action: NDArray[np.float32]
    timestamp: NDArray[np.float32]

    @property
    def length(self) -> int:
        return len(self.timestamp)


def episode_frames(states: EpisodeStates, fps: int) -> EpisodeFrames:
    """The frames of states at fps (check_fps's rates)."""
    if states.hz % check_fps(fps):
        raise InvalidValueError(f"--fps {fps} does not divide this state log's {states.hz} Hz")
    pick = slice(None, None, states.hz // fps)
    state = np.concatenate([states.joints[pick], states.gripper[pick, None]], axis=1)
    action = np.concatenate(
        [states.ee_command[pick], states.gripper_command[pick, None], states.joint_targets[pick]],
        axis=1,
    )
    n = len(state)
    return EpisodeFrames(
        qpos=states.qpos[pick],
        state=state.astype(np.float32),
        action=action.astype(np.float32),
        timestamp=(np.arange(n) / fps).astype(np.float32),
    )
