"""What every robot offers the rest of trajgen: the Robot protocol and its values."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

__all__ = ["ExecutionResult", "GripperSpec", "GripperState", "Pose", "Robot"]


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


@runtime_checkable
class Robot(Protocol):
    """A robot that follows dense sequences of top-down poses."""

    @property
    def gripper(self) -> GripperSpec:
        """The gripper's dimensions."""
        ...

    def execute(self, poses: Sequence[Sequence[float]]) -> ExecutionResult:
        """Follow poses [x, y, z, yaw] in order; raise TrajectoryError before moving if invalid."""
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
