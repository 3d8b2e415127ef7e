"""Robots that follow dense top-down pose sequences: the Robot protocol, the simulated Panda
and a real Franka through franky-control (franky itself is imported only when one is built)."""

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
from trajgen.robots.franky import (
    FrankyRobot,
    FrankySetupError,
    RobotMotionError,
    connect_franky,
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
    "FrankyRobot",
    "FrankySetupError",
    "GripperSpec",
    "GripperState",
    "IKResult",
    "IKSolver",
    "Pose",
    "Robot",
    "RobotMotionError",
    "SimPanda",
    "connect_franky",
    "top_down_quat",
    "wrap_angle",
]
