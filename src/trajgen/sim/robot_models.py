"""Robot models the scene builder can mount at the origin, facing +y.

- "panda": the Menagerie Franka Panda with its own hand (from the asset wheel). Its stock
  MJCF is adjusted with the grasp settings measured in the design notes: finger actuator
  gain 100 -> 1000, stiff finger joint limits, gravity compensation on every robot body,
  no torque clamp on the arm servos (see _panda_spec).
- "sawyer": the Rethink Sawyer of robosuite's assets (the package robosuite, read from
  the installed wheel and never imported) with the Menagerie Robotiq 2F-85 (v4, from the
  asset wheel) at its flange: the torque motors are replaced by joint position servos,
  gravity compensation on every body, the gripper's squeeze raised (see _sawyer_spec).

Both get a site "tcp" midway between the fingertip pads whose x axis is the fingers'
closing direction and whose z axis points out of the palm (down when the gripper points
down). Visual geoms are in group 2 (the robot, hidden from the top camera), collision
geoms in group 3 (never drawn).
"""

from __future__ import annotations

import functools
import math
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field

import mujoco
import numpy as np
from numpy.typing import NDArray

from trajgen.errors import UnknownNameError
from trajgen.sim.assets import panda_xml, robotiq_2f85_xml, sawyer_xml

__all__ = [
    "PANDA",
    "PANDA_TCP_IN_HAND",
    "ROBOT_MODELS",
    "SAWYER",
    "RobotModel",
    "UnknownRobotModelError",
    "get_robot_model",
    "mount_robot",
    "pad_gap",
]


# --- the Sawyer with a Robotiq 2F-85 (measured: benchmarks/arm_model.py) -------------
SAWYER_BASE_Z = 0.0
"""m, the Sawyer's base above the table top."""
SAWYER_HOME_QPOS = (-0.381697, -1.96223, -0.080427, 1.930021, -0.03067, 1.601842, -0.28249)
"""rad, the Sawyer's start configuration (the tcp at its start pose, pointing down)."""
_SAWYER_KP = (4500.0, 4500.0, 3500.0, 3500.0, 2000.0, 2000.0, 2000.0)  # N m / rad
_SAWYER_ARMATURE = (0.1,) * 7  # kg m^2, as the Panda's (the servos are stable with it)
_SAWYER_DAMPING = 1.0  # N m s / rad
_FLANGE_QUAT = (1.0, 0.0, 0.0, 0.0)  # the gripper base in the Sawyer's hand frame
_2F85_PAD_HALF_THICKNESS = 0.002  # m, half the pad box along the closing direction
# The fingertips of the 2F-85 move 1.4 cm away from the palm while closing (pad bottoms at
# 0.121 / 0.131 / 0.136 m below the base at 87 / 56 / 0 mm apart); the controlled point
# sits 1 cm above the fingertips of a 5 cm grasp, 2.9 cm below the pads' top edge then.
_2F85_TCP_IN_BASE = 0.160  # m, the controlled point out from the gripper base
_2F85_TENDON_RANGE = 0.8  # the tendon length the control range spans (rad of the drivers)
_2F85_KP = 1000.0
_2F85_KV = 30.0
_2F85_FORCE = 50.0  # N on the tendon


@dataclass(frozen=True)
class RobotModel:
    """Names and dimensions of a mounted robot model: the simulator's side of a robot (what
    trajgen states about the robot, its gripper, workspace and start pose, is its entry in
    trajgen.robots.catalog, which names this model).

    prefix: name prefix of every element in the compiled model. base_body: the arm's
    root body (every robot geom hangs below it). base_z: m, height of the arm's base
    above the table top (the mount block's top). arm_joints, arm_actuators: the arm's
    joint/actuator names (without prefix), base to wrist; the servos are joint position
    actuators whose damping-to-stiffness ratio is servo_kv_over_kp (s).
    finger_joints: the gripper joints whose sum is the pad gap (with width_offset) when
    pad_geoms is empty. pad_geoms: one pad geom on each finger; when given, the pad gap
    is their centres' distance along the tcp x axis less pad_inset (m). open_qpos:
    gripper joint values (rad or m) of the fully open hand. gripper_actuator: the
    finger actuator; gripper_ctrl_open/closed: its control values. tcp_site: the
    controlled point. hand_body: the body the fingers hang from (a held cloth is tied
    to it). home_qpos: arm angles (rad) of the start pose: the tcp at the catalogue
    entry's start_pose, pointing down. spec: the model's MjSpec (built once; mount_robot
    attaches a copy).
    """

    name: str
    prefix: str
    base_body: str
    base_z: float
    arm_joints: tuple[str, ...]
    arm_actuators: tuple[str, ...]
    servo_kv_over_kp: float
    finger_joints: tuple[str, ...]
    pad_geoms: tuple[str, ...]
    pad_inset: float
    open_qpos: tuple[tuple[str, float], ...]
    gripper_actuator: str
    gripper_ctrl_open: float
    gripper_ctrl_closed: float
    tcp_site: str
    hand_body: str
    width_offset: float
    home_qpos: tuple[float, ...]
    spec: Callable[[], mujoco.MjSpec] = field(repr=False, compare=False)

    def closed_command(self, ctrl: float) -> bool:
        """Whether a finger actuator control value commands the fingers towards closed."""
        mid = (self.gripper_ctrl_open + self.gripper_ctrl_closed) / 2
        return (ctrl - mid) * (self.gripper_ctrl_closed - self.gripper_ctrl_open) > 0


PANDA_TCP_IN_HAND = 0.1029
"""m, the controlled point (between the pads) below the Franka Hand's origin."""


def pad_gap(pads: NDArray[np.float64], tcp_mat: NDArray[np.float64], inset: float) -> float:
    """m between two pads: their centres' (2, 3) distance along the tcp x axis (tcp_mat:
    the site's row-major 3x3 rotation, 9 values) less inset (the pads' own thickness)."""
    x_axis = np.asarray(tcp_mat).reshape(3, 3)[:, 0]
    return float(abs(float(np.dot(pads[0] - pads[1], x_axis))) - inset)


def _drop_lights(spec: mujoco.MjSpec) -> None:
    for light in list(spec.lights):
        spec.delete(light)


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
        pos=[0.0, 0.0, PANDA_TCP_IN_HAND],
        quat=[c, 0.0, 0.0, c],
        size=[0.004, 0.0, 0.0],
        group=5,
    )
    _drop_lights(spec)
    return spec


@functools.cache
def _sawyer_spec() -> mujoco.MjSpec:
    spec = mujoco.MjSpec.from_file(str(sawyer_xml()))
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    # the scene's contact options, as the gripper's model asks for them
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.impratio = 10.0
    for act in list(spec.actuators):  # torque motors: replaced by position servos
        spec.delete(act)
    for cam in list(spec.cameras):
        spec.delete(cam)
    for geom in spec.geoms:
        visual = geom.contype == 0 and geom.conaffinity == 0
        geom.group = 2 if visual else 3
    for i, (jname, aname) in enumerate(zip(SAWYER.arm_joints, SAWYER.arm_actuators, strict=True)):
        joint = spec.joint(jname)
        joint.armature = _SAWYER_ARMATURE[i]
        joint.damping = [_SAWYER_DAMPING, 0.0, 0.0]
        kp = _SAWYER_KP[i]
        spec.add_actuator(
            name=aname,
            target=jname,
            trntype=mujoco.mjtTrn.mjTRN_JOINT,
            gaintype=mujoco.mjtGain.mjGAIN_FIXED,
            biastype=mujoco.mjtBias.mjBIAS_AFFINE,
            gainprm=[kp] + [0.0] * 9,
            biasprm=[0.0, -kp, -SAWYER.servo_kv_over_kp * kp] + [0.0] * 7,
            ctrlrange=list(joint.range),
            ctrllimited=mujoco.mjtLimited.mjLIMITED_TRUE,
        )
    gripper = mujoco.MjSpec.from_file(str(robotiq_2f85_xml()))
    _drop_lights(gripper)
    act = gripper.actuator("fingers_actuator")
    # the stock servo squeezes with at most 5 N on the tendon and drops a 0.35 kg can
    act.gainprm[0] = _2F85_TENDON_RANGE * _2F85_KP / 255.0
    act.biasprm[1] = -_2F85_KP
    act.biasprm[2] = -_2F85_KV
    act.forcerange = [-_2F85_FORCE, _2F85_FORCE]
    base = gripper.body("base")
    base.add_site(
        name="tcp",
        pos=[0.0, 0.0, _2F85_TCP_IN_BASE],
        size=[0.004, 0.0, 0.0],
        group=5,
    )
    flange = spec.body("right_hand").add_frame(quat=list(_FLANGE_QUAT))
    spec.attach(gripper, prefix="gripper/", frame=flange)
    for body in spec.bodies:
        if body.name != "world":
            body.gravcomp = 1.0
    return spec


PANDA = RobotModel(
    name="panda",
    prefix="panda/",
    base_body="link0",
    base_z=0.0,
    arm_joints=tuple(f"joint{i}" for i in range(1, 8)),
    arm_actuators=tuple(f"actuator{i}" for i in range(1, 8)),
    servo_kv_over_kp=0.1,
    finger_joints=("finger_joint1", "finger_joint2"),
    pad_geoms=(),
    pad_inset=0.0,
    open_qpos=(("finger_joint1", 0.04), ("finger_joint2", 0.04)),
    gripper_actuator="actuator8",
    gripper_ctrl_open=255.0,
    gripper_ctrl_closed=0.0,
    tcp_site="tcp",
    hand_body="hand",
    width_offset=0.0,
    home_qpos=(0.0, -0.665128, 0.0, -2.505268, 0.0, 1.840140, 0.785397),
    spec=_panda_spec,
)

SAWYER = RobotModel(
    name="sawyer",
    prefix="sawyer/",
    base_body="base",
    base_z=SAWYER_BASE_Z,
    arm_joints=tuple(f"right_j{i}" for i in range(7)),
    arm_actuators=tuple(f"servo_j{i}" for i in range(7)),
    servo_kv_over_kp=0.1,
    finger_joints=("gripper/left_driver_joint", "gripper/right_driver_joint"),
    pad_geoms=("gripper/left_pad1", "gripper/right_pad1"),
    pad_inset=2 * _2F85_PAD_HALF_THICKNESS,
    open_qpos=(),
    gripper_actuator="gripper/fingers_actuator",
    gripper_ctrl_open=0.0,
    gripper_ctrl_closed=255.0,
    tcp_site="gripper/tcp",
    hand_body="gripper/base",
    width_offset=0.0,
    home_qpos=SAWYER_HOME_QPOS,
    spec=_sawyer_spec,
)

ROBOT_MODELS: dict[str, RobotModel] = {"panda": PANDA, "sawyer": SAWYER}


class UnknownRobotModelError(UnknownNameError):
    """A MuJoCo robot model name not in ROBOT_MODELS (not a --robot name: those are the
    catalogue's, trajgen.robots.UnknownRobotNameError); the message names the valid ones."""


def get_robot_model(name: str) -> RobotModel:
    """The robot model called name; raises UnknownRobotModelError naming the valid ones."""
    try:
        return ROBOT_MODELS[name]
    except KeyError:
        raise UnknownRobotModelError(
            f"unknown robot model {name!r}; robot models: {sorted(ROBOT_MODELS)}"
        ) from None


def mount_robot(spec: mujoco.MjSpec, model: RobotModel) -> None:
    """Attach the robot at the origin (base_z above the table top), facing +y, to spec."""
    c = math.cos(math.pi / 4)
    frame = spec.worldbody.add_frame(pos=[0.0, 0.0, model.base_z], quat=[c, 0.0, 0.0, c])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        spec.attach(model.spec().copy(), prefix=model.prefix, frame=frame)
