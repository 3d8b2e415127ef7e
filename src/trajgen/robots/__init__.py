"""Robots that follow dense top-down pose sequences: the Robot protocol, the simulated arms
(the Panda and the Sawyer with a Robotiq 2F-85) and a real Franka through franky-control
(franky itself is imported only when one is built)."""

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
from trajgen.robots.catalog import ROBOTS, RobotEntry, robot_entry
from trajgen.robots.franky import (
    FrankyRobot,
    FrankySetupError,
    RobotMotionError,
    connect_franky,
)
from trajgen.robots.ik import IKResult, IKSettings, IKSolver, top_down_quat
from trajgen.robots.panda import SimPanda
from trajgen.robots.sim_arm import (
    CONTROL_PERIOD,
    GRIPPER_RAMP,
    MAX_JOINT_JUMP,
    MAX_JOINT_SPEED,
    SETTLE_TIMEOUT,
    SimArm,
)

__all__ = [
    "CONTROL_PERIOD",
    "GRIPPER_RAMP",
    "MAX_JOINT_JUMP",
    "MAX_JOINT_SPEED",
    "ROBOTS",
    "SETTLE_TIMEOUT",
    "ExecutionResult",
    "FrankyRobot",
    "FrankySetupError",
    "GripperSpec",
    "GripperState",
    "IKResult",
    "IKSettings",
    "IKSolver",
    "Pose",
    "Robot",
    "RobotEntry",
    "RobotMotionError",
    "SimArm",
    "SimPanda",
    "connect_franky",
    "robot_entry",
    "top_down_quat",
]
