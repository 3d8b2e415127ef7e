"""What every robot offers the rest of trajgen: the Robot protocol and its values."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from trajgen.trajectory import WorkspaceLimits

__all__ = [
    "ExecutionResult",
    "GripperSpec",
    "GripperState",
    "Pose",
    "Robot",
    "RobotInfo",
    "RobotState",
    "Runs",
]

Runs = Literal["simulation", "real"]
"""Where a robot runs: in trajgen's MuJoCo world, or a physical arm over the network."""


@dataclass(frozen=True)
class Pose:
    """An end-effector pose: the gripper points straight down.

    x, y, z: m, the controlled point (midpoint between the fingertip pads).
    yaw: rad in [-pi, pi], anticlockwise about +z; at yaw 0 the fingers close
    along the x axis.
    """

    x: float
    y: float
    z: float
    yaw: float

    def to_list(self) -> list[float]:
        """[x, y, z, yaw]."""
        return [self.x, self.y, self.z, self.yaw]


@dataclass(frozen=True)
class GripperSpec:
    """Gripper dimensions the prompt tells the model.

    max_opening: m between the fingertip pads when fully open. finger_length:
    m from the palm down to the controlled point (a grasp lower than
    object_top - finger_length makes the palm hit the object). tip_below_tcp:
    m from the controlled point down to the lowest point of the fingers.
    pad_height: m, vertical extent of the fingertip pads.
    """

    max_opening: float
    finger_length: float
    tip_below_tcp: float
    pad_height: float


@dataclass(frozen=True)
class GripperState:
    """closed: the commanded state. width: m between the pads now.
    holding: closed but stopped by something (width > 5 mm), as a real
    gripper's width sensor would suggest.
    """

    closed: bool
    width: float
    holding: bool


@dataclass(frozen=True)
class ExecutionResult:
    """What one execute() did.

    n_poses: poses followed. duration: s of robot time, including settling.
    final: where the controlled point ended. final_error: m from the last
    commanded position. settled: the arm came to rest within the time bound.
    """

    n_poses: int
    duration: float
    final: Pose
    final_error: float
    settled: bool


@dataclass(frozen=True)
class RobotInfo:
    """What a robot is: name as --robot spells it, the arm and gripper models, where it runs."""

    name: str
    arm: str
    gripper: str
    runs: Runs


@dataclass(frozen=True)
class RobotState:
    """A robot's reading now: the controlled point, the gripper, the arm's joints (rad)."""

    pose: Pose
    gripper: GripperState
    joints: tuple[float, ...]


@runtime_checkable
class Robot(Protocol):
    """A robot that follows dense sequences of top-down poses.

    Everything the loop and the prompt need of a robot is here: the loop and the
    prompt never reach past it (no world, no joints, no simulator).
    """

    @property
    def info(self) -> RobotInfo:
        """Which robot this is."""
        ...

    @property
    def gripper(self) -> GripperSpec:
        """The gripper's dimensions."""
        ...

    @property
    def limits(self) -> WorkspaceLimits:
        """The region poses are validated against and the prompt states (m, rad)."""
        ...

    @property
    def start_pose(self) -> Pose:
        """Where home() puts the controlled point (the pose the prompt states)."""
        ...

    def state(self) -> RobotState:
        """The controlled point, gripper and joints now."""
        ...

    def check(self, poses: object) -> NDArray[np.float64]:
        """Validate poses [x, y, z, yaw] and plan them, moving nothing.

        Returns the validated (N, 4) array; raises TrajectoryError naming the first
        pose that is malformed, outside limits or unreachable for this arm.
        """
        ...

    def execute(self, poses: Sequence[Sequence[float]] | NDArray[np.float64]) -> ExecutionResult:
        """Follow poses [x, y, z, yaw] in order; check() first, so a bad pose moves nothing."""
        ...

    def open_gripper(self) -> GripperState:
        """Open the fingers fully."""
        ...

    def close_gripper(self) -> GripperState:
        """Close until the fingers meet resistance, then keep squeezing."""
        ...

    def ee_pose(self) -> Pose:
        """Where the controlled point is now."""
        ...

    def home(self) -> None:
        """Move to the start pose (the gripper state is kept)."""
        ...

    def gripper_state(self) -> GripperState:
        """The gripper's commanded state and width."""
        ...
