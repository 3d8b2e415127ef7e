"""The state log of a simulated episode: its robot's and objects' states at a fixed
simulated-time rate, kept beside the record as `<record>.states.npz`.

Each frame (STATE_HZ frames per simulated second, float32) holds the full MuJoCo qpos
(robot and objects: setting it and running forward kinematics re-renders that instant
exactly), the arm's joint positions, the gripper opening, and what the robot was told:
the commanded end-effector pose [x, y, z, yaw] (the project's convention: gripper
pointing down, yaw about +z), the gripper command (0 open .. 1 closed) and the arm's
joint targets (the servos' references). Frames are taken while the world steps (a model
thinking adds none); every frame carries its attempt and simulated time, which restarts
at 0 when a scene reset starts an attempt.

Memory is bounded: at most MAX_STATE_BYTES per episode (the log stops and says it was
truncated), a few hundred kB for an ordinary episode.
"""

from __future__ import annotations

import io
import zipfile
from dataclasses import dataclass
from itertools import pairwise
from pathlib import Path
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from trajgen.errors import UsageError
from trajgen.sim import World

__all__ = [
    "MAX_STATE_BYTES",
    "STATES_SUFFIX",
    "STATE_HZ",
    "CommandingRobot",
    "EpisodeStates",
    "StateLog",
    "StatesFileError",
    "load_states",
    "states_path",
]

STATE_HZ = 30
"""Frames per simulated second of the state log (every 33.3 ms of simulated time)."""
MAX_STATE_BYTES = 16_000_000
"""The most bytes one episode's log holds in memory (about 40 min of simulated time of
a Panda with three objects); later frames are dropped and the log marked truncated."""
STATES_SUFFIX = ".states.npz"
"""The state log's file beside a record: <record stem>.states.npz."""
_FORMAT = 1
_GROW = 512  # frames added to the buffer when it is full


class StatesFileError(UsageError):
    """A state log file that is missing, not one, or of another format."""


@runtime_checkable
class CommandingRobot(Protocol):
    """A simulated robot that tells the pose it is being driven to (trajgen.robots.SimArm)."""

    def commanded_pose(self) -> NDArray[np.float64]: ...


@dataclass(frozen=True)
class EpisodeStates:
    """One episode's state log (N frames).

    time: (N,) s of simulated time of each frame since its attempt's scene was built or
    reset. attempt: (N,) int32 attempt index. qpos: (N, nq) MuJoCo qpos (rad, m,
    quaternions w-x-y-z). joints: (N, J) arm joint positions (rad), joint_names (J,).
    gripper: (N,) m between the fingertip pads. ee_command: (N, 4) commanded [x, y, z, yaw]
    (m, rad). gripper_command: (N,) 0 = open .. 1 = closed. joint_targets: (N, J) the
    arm's position-servo references (rad). hz: frames per simulated second. truncated:
    the log hit MAX_STATE_BYTES and dropped later frames. All arrays float32 but attempt.
    """

    hz: int
    joint_names: tuple[str, ...]
    time: NDArray[np.float32]
    attempt: NDArray[np.int32]
    qpos: NDArray[np.float32]
    joints: NDArray[np.float32]
    gripper: NDArray[np.float32]
    ee_command: NDArray[np.float32]
    gripper_command: NDArray[np.float32]
    joint_targets: NDArray[np.float32]
    truncated: bool = False

    @property
    def frames(self) -> int:
        return len(self.time)

    def to_npz(self) -> bytes:
        """The log as a compressed .npz file's bytes."""
        buf = io.BytesIO()
        np.savez_compressed(
            buf,
            format=np.asarray(_FORMAT),
            hz=np.asarray(self.hz),
            joint_names=np.asarray(self.joint_names, dtype=np.str_),
            truncated=np.asarray(self.truncated),
            time=self.time,
            attempt=self.attempt,
            qpos=self.qpos,
            joints=self.joints,
            gripper=self.gripper,
            ee_command=self.ee_command,
            gripper_command=self.gripper_command,
            joint_targets=self.joint_targets,
        )
        return buf.getvalue()


def states_path(record_path: Path) -> Path:
    """The state log's file beside a record file (x.json -> x.states.npz)."""
    return record_path.with_name(record_path.name.removesuffix(".json") + STATES_SUFFIX)


def load_states(path: Path) -> EpisodeStates:
    """Read a state log file; StatesFileError says why one cannot be read."""
    try:
        with np.load(path, allow_pickle=False) as z:
            if int(z["format"]) != _FORMAT:
                raise StatesFileError(
                    f"{path}: state log format {int(z['format'])}; this trajgen reads {_FORMAT}"
                )
            return EpisodeStates(
                hz=int(z["hz"]),
                joint_names=tuple(str(n) for n in z["joint_names"]),
                time=z["time"],
                attempt=z["attempt"],
                qpos=z["qpos"],
                joints=z["joints"],
                gripper=z["gripper"],
                ee_command=z["ee_command"],
                gripper_command=z["gripper_command"],
                joint_targets=z["joint_targets"],
                truncated=bool(z["truncated"]),
            )
    except FileNotFoundError:
        raise StatesFileError(f"no state log at {path}") from None
    except (KeyError, ValueError, OSError, zipfile.BadZipFile) as exc:
        raise StatesFileError(f"{path} is not a trajgen state log ({exc})") from None


class StateLog:
    """Takes a frame every 1/hz s of simulated time while world steps (a step callback,
    installed by the constructor after the robot's controller, so a frame holds the
    command of its step). robot: its commanded_pose() when it has one (CommandingRobot),
    else the pose measured at the tool (then the action is what the arm did)."""

    def __init__(
        self,
        world: World,
        robot: object,
        *,
        hz: int = STATE_HZ,
        max_bytes: int = MAX_STATE_BYTES,
    ) -> None:
        if not hz > 0:
            raise ValueError(f"state log rate must be > 0 Hz, got {hz}")
        self.hz = hz
        self._world = world
        self._robot = robot if isinstance(robot, CommandingRobot) else None
        rm = world.built.robot
        self._g_open, self._g_span = (
            rm.gripper_ctrl_open,
            rm.gripper_ctrl_closed - rm.gripper_ctrl_open,
        )
        self._joint_names = tuple(rm.arm_joints)
        nq, nj = world.model.nq, len(world.arm_qpos_adr)
        # columns: time, attempt, qpos, joints, gripper, ee_command, gripper_command, targets
        self._cols = [1, 1, nq, nj, 1, 4, 1, nj]
        self._width = sum(self._cols)
        edges = np.cumsum(self._cols)
        self._slices = [slice(int(a), int(b)) for a, b in pairwise(edges[1:])]  # after attempt
        self._max_frames = max(1, max_bytes // (4 * self._width))
        self._buf = np.empty((0, self._width), dtype=np.float32)
        self._n = 0
        self._attempt = 0
        self._next_t = world.time
        self.truncated = False
        world.add_step_callback(self._sample)
        world.add_reset_callback(self._restart)

    def begin_attempt(self, index: int) -> None:
        """Frames from now on belong to attempt index."""
        self._attempt = index

    def _restart(self, world: World) -> None:
        self._next_t = world.time

    def _sample(self, world: World) -> None:
        t = world.data.time  # every physics step: the cheapest test first
        if t + 1e-9 < self._next_t:
            return
        self._next_t += 1.0 / self.hz
        if self._n >= self._max_frames:
            self.truncated = True
            return
        if self._n == len(self._buf):
            grow = min(_GROW, self._max_frames - self._n)
            self._buf = np.concatenate([self._buf, np.empty((grow, self._width), np.float32)])
        d = world.data
        cmd = self._robot.commanded_pose() if self._robot is not None else world.tcp_pose()
        g = (float(d.ctrl[world.gripper_act]) - self._g_open) / self._g_span + 0.0  # not -0
        row, (q, j, grip, ee, gc, tg) = self._buf[self._n], self._slices
        row[0], row[1] = t, self._attempt
        row[q] = d.qpos
        row[j] = d.qpos[world.arm_qpos_adr]
        row[grip] = world.gripper_width()
        row[ee] = cmd
        row[gc] = g
        row[tg] = d.ctrl[world.arm_act]
        self._n += 1

    def states(self) -> EpisodeStates:
        """The frames taken so far."""
        parts = np.split(self._buf[: self._n], np.cumsum(self._cols)[:-1], axis=1)
        t, attempt, qpos, joints, gripper, ee, g, targets = parts
        return EpisodeStates(
            hz=self.hz,
            joint_names=self._joint_names,
            time=t[:, 0].copy(),
            attempt=attempt[:, 0].astype(np.int32),
            qpos=qpos.copy(),
            joints=joints.copy(),
            gripper=gripper[:, 0].copy(),
            ee_command=ee.copy(),
            gripper_command=g[:, 0].copy(),
            joint_targets=targets.copy(),
            truncated=self.truncated,
        )
