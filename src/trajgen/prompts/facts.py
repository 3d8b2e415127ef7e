"""The robot's facts the prompt states, passed in by the robot layer so they cannot drift."""

from __future__ import annotations

import math
from dataclasses import dataclass

from trajgen.trajectory import WorkspaceLimits

__all__ = ["RobotFacts"]

_ANGLE_EPS = 1e-3
"""rad: how close a yaw must be to a multiple of pi/2 to be named by its axis."""


def _fixed(value: float) -> str:
    """value to 3 decimals; one that rounds to zero is 0.000, never -0.000 (a pose read
    from the simulator may hold -0.0)."""
    text = f"{value:.3f}"
    return text[1:] if text == "-0.000" else text


def _angle_text(value: float) -> str:
    """-pi, pi, 0 or the value in rad to 3 decimals."""
    for k, name in ((-1, "-pi"), (1, "pi")):
        if abs(value - k * math.pi) < _ANGLE_EPS:
            return name
    return _fixed(value)


def _finger_axis(yaw: float) -> str:
    """Which world axis the line through the two fingers is parallel to at yaw (rad)."""
    if abs(math.sin(yaw)) < _ANGLE_EPS:
        return "x-axis"
    if abs(math.cos(yaw)) < _ANGLE_EPS:
        return "y-axis"
    return f"line at {_fixed(yaw)} rad anticlockwise from the x-axis"


@dataclass(frozen=True)
class RobotFacts:
    """What the model is told about the robot and its workspace.

    finger_length_m: length of the fingers below the hand, m. max_opening_m: widest gap
    between the open fingers, m (the widest graspable side). start_pose: [x, y, z, yaw]
    of the controlled point (midway between the fingertips) at the start, m and rad; at
    yaw 0 the line through the two fingers is parallel to the x-axis. workspace: where
    poses may go (its yaw range is the rotation range the prompt states).
    points_per_trajectory: poses in one trajectory at the default speed (code output).
    point_spacing_m: m between consecutive poses at the default speed (numbers output).
    table_z_m: height of the table top, m.
    """

    finger_length_m: float
    max_opening_m: float
    start_pose: tuple[float, float, float, float]
    workspace: WorkspaceLimits
    points_per_trajectory: int
    point_spacing_m: float = 0.01
    table_z_m: float = 0.0

    def __post_init__(self) -> None:
        if not self.finger_length_m > 0 or not self.max_opening_m > 0:
            raise ValueError(
                f"finger_length_m and max_opening_m must be positive, got "
                f"{self.finger_length_m} and {self.max_opening_m}"
            )
        if len(self.start_pose) != 4 or not all(math.isfinite(v) for v in self.start_pose):
            raise ValueError(
                f"start_pose must be 4 finite numbers [x, y, z, yaw], got {self.start_pose}"
            )
        if self.points_per_trajectory < 2:
            raise ValueError(
                f"points_per_trajectory must be >= 2, got {self.points_per_trajectory}"
            )
        if not 0 < self.point_spacing_m < self.workspace.max_step:
            raise ValueError(
                f"point_spacing_m must be in (0, {self.workspace.max_step}) m (the largest "
                f"step the robot accepts), got {self.point_spacing_m}"
            )

    def placeholders(self) -> dict[str, str]:
        """The values the prompt templates may name ($finger_length, ...), as text."""
        x, y, z, yaw = self.start_pose
        return {
            "finger_length": _fixed(self.finger_length_m),
            "max_opening": _fixed(self.max_opening_m),
            "start_position": f"[{_fixed(x)}, {_fixed(y)}, {_fixed(z)}]",
            "start_yaw": _fixed(yaw),
            "finger_axis": _finger_axis(yaw),
            "yaw_min": _angle_text(self.workspace.yaw_min),
            "yaw_max": _angle_text(self.workspace.yaw_max),
            "workspace": self.workspace.describe(),
            "points_per_trajectory": str(self.points_per_trajectory),
            "point_spacing": _fixed(self.point_spacing_m),
            "table_z": _fixed(self.table_z_m),
        }
