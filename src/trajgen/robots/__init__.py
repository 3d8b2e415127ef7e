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
from trajgen.robots.franky import (
    FrankyRobot,
    FrankySetupError,
    RobotMotionError,
    connect_franky,
)
from trajgen.robots.ik import IKResult, IKSolver, top_down_quat
from trajgen.robots.panda import SimPanda
from trajgen.robots.sim_arm import (
    CONTROL_PERIOD,
    GRIPPER_RAMP,
    MAX_JOINT_JUMP,
    MAX_JOINT_SPEED,
    SETTLE_TIMEOUT,
    SimArm,
)
from trajgen.robots.sim_facts import PANDA_LIMITS, SAWYER_LIMITS, SIM_ARMS

__all__ = [
    "CONTROL_PERIOD",
    "GRIPPER_RAMP",
    "MAX_JOINT_JUMP",
    "MAX_JOINT_SPEED",
    "PANDA_LIMITS",
    "SAWYER_LIMITS",
    "SETTLE_TIMEOUT",
    "SIM_ARMS",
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
    "SimArm",
    "SimPanda",
    "connect_franky",
    "top_down_quat",
]
