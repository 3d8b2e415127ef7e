"""A robot and an environment without a simulator, for driving the real episode loop:
the robot moves its controlled point to each pose it is given (after the same
validation a real one does); the environment detects a fixed set of boxes, records
what the model's code did and judges by where the robot ended."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from trajgen.agent.record import DetectedBox, GroundTruth
from trajgen.environments.attempt import AttemptLog
from trajgen.perception import Box3D
from trajgen.robots import ExecutionResult, GripperSpec, GripperState, Pose
from trajgen.robots.base import RobotInfo, RobotState
from trajgen.sandbox import Reply
from trajgen.trajectory import WorkspaceLimits, validate_trajectory

__all__ = ["GOAL", "START", "FakeEnvironment", "PointRobot"]

START = Pose(0.0, 0.35, 0.4, 0.0)
GOAL = (0.1, 0.5, 0.1)
"""m, where the loop tests' fake world puts its cube and wants it to end."""
"""The point robot's start pose (m, rad)."""


class PointRobot:
    """A Robot whose controlled point jumps to each validated pose (no dynamics)."""

    def __init__(self, start: Pose = START) -> None:
        self._start = start
        self._pose = start
        self._closed = False
        self.executed: list[NDArray[np.float64]] = []

    @property
    def info(self) -> RobotInfo:
        return RobotInfo("point", "a point", "two fingers", "simulation")

    @property
    def gripper(self) -> GripperSpec:
        return GripperSpec(max_opening=0.05, finger_length=0.03, tip_below_tcp=0.0, pad_height=0.01)

    @property
    def limits(self) -> WorkspaceLimits:
        return WorkspaceLimits(reach_min=0.2, reach_max=0.8)

    @property
    def start_pose(self) -> Pose:
        return self._start

    def state(self) -> RobotState:
        return RobotState(self._pose, self.gripper_state(), ())

    def check(self, poses: object) -> NDArray[np.float64]:
        return validate_trajectory(poses, self.limits, start=self._pose.to_list()[:3])

    def execute(self, poses: Sequence[Sequence[float]] | NDArray[np.float64]) -> ExecutionResult:
        arr = self.check(poses)
        self.executed.append(arr)
        self._pose = Pose(*(float(v) for v in arr[-1]))
        return ExecutionResult(len(arr), 0.05 * len(arr), self._pose, 0.0, True)

    def open_gripper(self) -> GripperState:
        self._closed = False
        return self.gripper_state()

    def close_gripper(self) -> GripperState:
        self._closed = True
        return self.gripper_state()

    def gripper_state(self) -> GripperState:
        return GripperState(self._closed, 0.0 if self._closed else 0.05, False)

    def ee_pose(self) -> Pose:
        return self._pose

    def home(self) -> None:
        self._pose = self._start


@dataclass
class FakeEnvironment(AttemptLog):
    """An Environment over a PointRobot: detect_object prints the boxes it is given; the
    ground truth is success when the robot's point ends within 1 cm of goal (x, y, z)."""

    robot: PointRobot
    boxes: Mapping[str, tuple[float, float, float]]
    goal: tuple[float, float, float]
    attempts_begun: list[int] = field(default_factory=list)
    _queries: list[str] = field(default_factory=list)
    _found: list[DetectedBox] = field(default_factory=list)
    _completed: bool = False

    # the main prompt's tools (trajgen.prompts.RobotApi), returning plain data: None
    def execute_trajectory(self, trajectory: object) -> None:
        self.robot.execute(trajectory)

    def open_gripper(self) -> None:
        self.robot.open_gripper()

    def close_gripper(self) -> None:
        self.robot.close_gripper()

    def detect_object(self, name: object) -> Reply:
        if not isinstance(name, str) or name not in self.boxes:
            raise ValueError(f"no {name!r} in view; objects: {', '.join(self.boxes)}")
        self._queries.append(name)
        x, y, z = self.boxes[name]
        self._found.append(DetectedBox(query=name, name=name, box=Box3D(
            center=(x, y, z), width=0.04, length=0.04, height=0.04, yaw_width=0.0,
            yaw_length=-1.5707963)))  # fmt: skip
        return Reply(value=None, text=f"{name}: center [{x:.3f}, {y:.3f}, {z:.3f}]")

    def begin_attempt(self, index: int) -> None:
        self.attempts_begun.append(index)
        self.robot.home()
        self._queries, self._found, self._completed = [], [], False

    def tracks(self) -> str:
        p = self.robot.ee_pose()
        return f"gripper ended at [{p.x:.3f}, {p.y:.3f}, {p.z:.3f}]"

    def ground_truth(self) -> GroundTruth | None:
        p = self.robot.ee_pose()
        dist = float(np.linalg.norm(np.subtract([p.x, p.y, p.z], self.goal)))
        return GroundTruth(success=dist < 0.01, reason=f"{dist:.3f} m from the goal",
                           measured={"distance_m": dist})  # fmt: skip

    def sim_time(self) -> float:
        return 0.05 * sum(len(a) for a in self.robot.executed)
