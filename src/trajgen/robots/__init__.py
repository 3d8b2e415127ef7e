"""Robots that follow dense top-down pose sequences: the Robot protocol and the simulated Panda."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("PYOPENGL_PLATFORM", "egl")

from trajgen.robots.base import (
    ExecutionResult,
    GripperSpec,
    GripperState,
    Pose,
    Robot,
)
from trajgen.robots.ik import IKResult, IKSolver, top_down_quat
from trajgen.robots.panda import (
    CONTROL_PERIOD,
    GRIPPER_RAMP,
    MAX_JOINT_JUMP,
    MAX_JOINT_SPEED,
    PANDA_LIMITS,
    SETTLE_TIMEOUT,
    SimPanda,
    wrap_angle,
)

__all__ = [
    "CONTROL_PERIOD",
    "GRIPPER_RAMP",
    "MAX_JOINT_JUMP",
    "MAX_JOINT_SPEED",
    "PANDA_LIMITS",
    "SETTLE_TIMEOUT",
    "ExecutionResult",
    "GripperSpec",
    "GripperState",
    "IKResult",
    "IKSolver",
    "Pose",
    "Robot",
    "SimPanda",
    "top_down_quat",
    "wrap_angle",
]
