"""Robot models the scene builder can mount at the origin.

Only the Menagerie Franka Panda ships with the asset wheel. Its stock MJCF is
adjusted here with the grasp settings measured in the design notes: finger
actuator gain 100 -> 1000, stiff finger joint limits, gravity compensation on
every robot body, no torque clamp on the arm servos (see _panda_spec), and a
site "tcp" at the midpoint between the fingertip pads whose x axis is the
fingers' closing direction and whose z axis points out of the palm (down when
the gripper points down).
"""

from __future__ import annotations

import functools
import math
import warnings
from dataclasses import dataclass

import mujoco

from trajgen.sim.assets import panda_xml

__all__ = ["PANDA", "ROBOT_MODELS", "RobotModel", "UnknownRobotError", "get_robot_model"]


@dataclass(frozen=True)
class RobotModel:
    """Names and dimensions of a mounted robot model.

    prefix: name prefix of every element in the compiled model. arm_joints,
    arm_actuators: the 7 arm joint/actuator names (without prefix).
    finger_joints: the two finger slide joints. gripper_actuator: the finger
    actuator; gripper_ctrl_open/closed: its control values. tcp_site: the
    controlled point. tcp_in_hand: m, the controlled point below the hand origin.
    finger_length: m from the palm to the controlled point. tip_below_tcp: m from
    the controlled point down to the lowest point of the fingers.
    width_offset: m, fingertip-pad gap = sum of finger joint positions + this.
    max_opening: m between the pads when fully open. home_qpos: 7 arm angles
    (rad) of the start pose: tcp at home_pose, pointing down.
    home_pose: [x, y, z, yaw] (m, rad) of the controlled point at home_qpos.
    """

    name: str
    prefix: str
    arm_joints: tuple[str, ...]
    arm_actuators: tuple[str, ...]
    finger_joints: tuple[str, str]
    gripper_actuator: str
    gripper_ctrl_open: float
    gripper_ctrl_closed: float
    tcp_site: str
    hand_body: str
    tcp_in_hand: float
    finger_length: float
    tip_below_tcp: float
    width_offset: float
    max_opening: float
    home_qpos: tuple[float, ...]
    home_pose: tuple[float, float, float, float]


PANDA = RobotModel(
    name="panda",
    prefix="panda/",
    arm_joints=tuple(f"joint{i}" for i in range(1, 8)),
    arm_actuators=tuple(f"actuator{i}" for i in range(1, 8)),
    finger_joints=("finger_joint1", "finger_joint2"),
    gripper_actuator="actuator8",
    gripper_ctrl_open=255.0,
    gripper_ctrl_closed=0.0,
    tcp_site="tcp",
    hand_body="hand",
    tcp_in_hand=0.1029,
    finger_length=0.0445,
    tip_below_tcp=0.0096,
    width_offset=0.0,
    max_opening=0.08,
    home_qpos=(0.0, -0.665128, 0.0, -2.505268, 0.0, 1.840140, 0.785397),
    home_pose=(0.0, 0.35, 0.4, 0.0),
)

ROBOT_MODELS: dict[str, RobotModel] = {"panda": PANDA}


class UnknownRobotError(KeyError):
    """A robot name not in ROBOT_MODELS; the message names the valid ones."""

    def __str__(self) -> str:
        return str(self.args[0])


def get_robot_model(name: str) -> RobotModel:
    """The robot model called name; raises UnknownRobotError naming the valid ones."""
    try:
        return ROBOT_MODELS[name]
    except KeyError:
        raise UnknownRobotError(
            f"unknown robot {name!r}; valid robots: {sorted(ROBOT_MODELS)}"
        ) from None


@functools.cache
def _panda_spec() -> mujoco.MjSpec:
    spec = mujoco.MjSpec.from_file(str(panda_xml()))
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    for body in spec.bodies:
        if body.name != "world":
            body.gravcomp = 1.0
    for aname in PANDA.arm_actuators:
        # A force-clamped servo loses MuJoCo's implicit damping and chatters at the
        # 2 ms step (a 2-step limit cycle at the clamp); the arm servos are therefore
        # not torque-clamped (the trajectory's step limit bounds the commands instead).
        spec.actuator(aname).forcelimited = mujoco.mjtLimited.mjLIMITED_FALSE
    act = spec.actuator(PANDA.gripper_actuator)
    act.gainprm[0] = 0.04 * 1000.0 / 255.0
    act.biasprm[1] = -1000.0
    act.biasprm[2] = -30.0
    for j in PANDA.finger_joints:
        spec.joint(j).solref_limit = [0.004, 1.0]
    hand = spec.body(PANDA.hand_body)
    c = math.cos(math.pi / 4)
    hand.add_site(
        name=PANDA.tcp_site,
        pos=[0.0, 0.0, PANDA.tcp_in_hand],
        quat=[c, 0.0, 0.0, c],
        size=[0.004, 0.0, 0.0],
        group=5,
    )
    for light in list(spec.lights):
        spec.delete(light)
    return spec


def mount_robot(spec: mujoco.MjSpec, model: RobotModel) -> None:
    """Attach the robot at the origin, facing +y, to spec (in place)."""
    if model.name != "panda":
        raise UnknownRobotError(f"no model builder for robot {model.name!r}")
    c = math.cos(math.pi / 4)
    frame = spec.worldbody.add_frame(pos=[0.0, 0.0, 0.0], quat=[c, 0.0, 0.0, c])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        spec.attach(_panda_spec().copy(), prefix=model.prefix, frame=frame)
