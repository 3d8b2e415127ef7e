"""Every robot trajgen can drive, by the name --robot takes: one entry per robot, holding
each fact trajgen states about it once and how to build it.

This is the one table of robots. `trajgen robots` prints it; the wiring layer checks and
builds a robot from its entry; the robots themselves (trajgen.robots.sim_arm, .franky)
read their name, gripper, workspace, start pose and wrist turn from it. A builder lives
in its robot's module and is named here by a "module:attr" string, imported on first
use (as gymnasium's entry points are), so the table imports no robot. A simulated
entry names the MuJoCo model its scene mounts (trajgen.sim.robot_models.ROBOT_MODELS:
the simulator's model, its joints, actuators and mounting, not the robot's facts).
"""

from __future__ import annotations

import importlib
import importlib.util
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, cast

from trajgen.errors import UnknownNameError
from trajgen.robots.base import GripperSpec, Robot, RobotInfo, Runs
from trajgen.trajectory import WorkspaceLimits

if TYPE_CHECKING:
    from trajgen.sim.world import World

__all__ = [
    "FRANKY_INSTALL",
    "ROBOTS",
    "RealBuild",
    "RobotEntry",
    "SimBuild",
    "UnknownRobotNameError",
    "resolve_entry_point",
    "robot_entry",
    "sim_entry",
]

SimMake = Callable[["World", "RobotEntry"], Robot]
"""Makes the Robot that drives the arm mounted in a World, from the arm's entry."""
RealMake = Callable[[str, "RobotEntry"], Robot]
"""Connects to the robot at a host (name or address), from its entry; moves nothing."""


def resolve_entry_point(ref: object) -> object:
    """ref itself, or the attribute a "module:attr" string names (the module imported
    now); ValueError for a string of another form, ImportError / AttributeError when
    the module or attribute does not exist."""
    if not isinstance(ref, str):
        return ref
    module, sep, attr = ref.partition(":")
    if not sep or not module or not attr:
        raise ValueError(f"an entry point is written 'module:attr', got {ref!r}")
    return getattr(importlib.import_module(module), attr)


def _findable(ref: object) -> bool:
    """Whether ref is an object, or a "module:attr" whose module is installed (not
    imported)."""
    if not isinstance(ref, str):
        return True
    try:
        return importlib.util.find_spec(ref.partition(":")[0]) is not None
    except ModuleNotFoundError:  # a parent package is missing
        return False


def _exception_types(refs: tuple[str | type[Exception], ...]) -> tuple[type[Exception], ...]:
    return tuple(cast("type[Exception]", resolve_entry_point(r)) for r in refs)


@dataclass(frozen=True)
class SimBuild:
    """How a simulated robot is built. model: the name of the MuJoCo model its scene
    mounts (a key of trajgen.sim.robot_models.ROBOT_MODELS). make: what drives that model
    in a World, called with the world and the entry (a SimMake, or "module:attr")."""

    model: str
    make: str | SimMake

    def maker(self) -> SimMake:
        """make, imported if named by a string."""
        return cast("SimMake", resolve_entry_point(self.make))


@dataclass(frozen=True)
class RealBuild:
    """How a physical robot is built. make: connects to the one at a host, called with the
    host and the entry (a RealMake, or "module:attr"). setup_errors: what make raises when
    the robot cannot be used (not installed, nothing at the host), reported as one line.
    motion_errors: what its motions raise when the arm stopped short (it recovered), told
    to the model as a refused trajectory is. Each a class or "module:attr"."""

    make: str | RealMake
    setup_errors: tuple[str | type[Exception], ...] = ()
    motion_errors: tuple[str | type[Exception], ...] = ()

    def maker(self) -> RealMake:
        """make, imported if named by a string."""
        return cast("RealMake", resolve_entry_point(self.make))

    def setup_error_types(self) -> tuple[type[Exception], ...]:
        """setup_errors as classes."""
        return _exception_types(self.setup_errors)

    def motion_error_types(self) -> tuple[type[Exception], ...]:
        """motion_errors as classes."""
        return _exception_types(self.motion_errors)


@dataclass(frozen=True)
class RobotEntry:
    """One robot of the catalogue.

    name: the --robot value. arm, gripper: the models, as `trajgen robots` names them.
    hand: the gripper's dimensions (m; the opening is the nominal one, a real hand may
    report its own). limits: the workspace poses are validated against and the prompt
    states; its reach band (m) is where every pose of the box is reachable at every yaw.
    start_pose: [x, y, z, yaw] (m, rad) of the controlled point after home().
    wrist_turn_deg: deg, about how far the gripper turns in one go (the last joint's
    range less the margin kept), for the error that asks for a regrasp. runs: in
    simulation or real. build: how to build it (a SimBuild for a simulated robot, a
    RealBuild for a real one; None: this installation cannot). needs: what must be
    installed or running to use it ("" for nothing beyond trajgen). unsupported_tasks:
    task id -> why its scripted reference does not succeed on this robot
    (benchmarks/arm_references.py measures the others at >= 90%).
    """

    name: str
    arm: str
    gripper: str
    hand: GripperSpec
    limits: WorkspaceLimits
    start_pose: tuple[float, float, float, float]
    wrist_turn_deg: float
    runs: Runs
    build: SimBuild | RealBuild | None
    needs: str = ""
    unsupported_tasks: Mapping[str, str] = field(default_factory=dict, hash=False)

    def __post_init__(self) -> None:
        wanted = {"simulation": SimBuild, "real": RealBuild}[self.runs]
        if self.build is not None and not isinstance(self.build, wanted):
            raise ValueError(
                f"robot {self.name!r} runs in {self.runs}: its build is a "
                f"{wanted.__name__}, not a {type(self.build).__name__}"
            )

    @property
    def max_opening(self) -> float:
        """m between the fingertip pads fully open."""
        return self.hand.max_opening

    @property
    def reach(self) -> tuple[float, float]:
        """m, the band of horizontal distances from the base in which every yaw is
        reachable (limits.reach_min, limits.reach_max)."""
        return (self.limits.reach_min, self.limits.reach_max)

    @property
    def info(self) -> RobotInfo:
        """What the robot is, as the Robot protocol states it."""
        return RobotInfo(self.name, self.arm, self.gripper, self.runs)

    @property
    def model(self) -> str | None:
        """The MuJoCo model a simulated robot's scene mounts; None for a real one."""
        return self.build.model if isinstance(self.build, SimBuild) else None

    @property
    def buildable(self) -> bool:
        """Whether this installation can build it: it has a build whose module is
        installed (nothing is imported)."""
        return self.build is not None and _findable(self.build.make)


FRANKY_INSTALL = "pip install 'trajgen[franky]'"
"""What installs franky-control, the one extra a real Franka needs."""

_START_POSE = (0.0, 0.35, 0.4, 0.0)
"""[x, y, z, yaw] (m, rad): every arm's start pose, 35 cm in front of the base, 40 cm up."""

_FRANKA_HAND = GripperSpec(
    max_opening=0.08, finger_length=0.0445, tip_below_tcp=0.0096, pad_height=0.017
)
"""The Franka Hand's dimensions (the simulated Panda's and a real Franka's)."""
_FRANKA_HAND_NAME = "Franka Hand"

_PANDA_WRIST_TURN_DEG = 330.0
"""deg, the Panda's joint 7 (+-2.8973 rad) less the margin kept, in one go."""

_ROBOTIQ_2F85 = GripperSpec(
    max_opening=0.085, finger_length=0.039, tip_below_tcp=0.014, pad_height=0.0375
)
"""The Menagerie Robotiq 2F-85 at the simulated Sawyer's flange, as benchmarks/arm_model.py
measures it: its rated stroke; the fingers from the inner links' lowest point (0.121 m
below the gripper base) to the controlled point; the fingertips when closed; the two pad
boxes stacked."""

ROBOTS: dict[str, RobotEntry] = {
    "panda": RobotEntry(
        name="panda",
        arm="Franka Emika Panda (MuJoCo Menagerie)",
        gripper=_FRANKA_HAND_NAME,
        hand=_FRANKA_HAND,
        # benchmarks/reach.py --robot panda
        limits=WorkspaceLimits(z_max=0.5, reach_min=0.35, reach_max=0.70),
        start_pose=_START_POSE,
        wrist_turn_deg=_PANDA_WRIST_TURN_DEG,
        runs="simulation",
        build=SimBuild(model="panda", make="trajgen.robots.sim_arm:SimArm"),
    ),
    "franky": RobotEntry(
        name="franky",
        arm="Franka Panda or FR3 (franky-control, tested with franky-sim)",
        gripper=_FRANKA_HAND_NAME,
        hand=_FRANKA_HAND,
        # unlike in simulation, the band is enforced: without the arm's planner in the
        # loop a pose nearer or further is refused before anything moves
        limits=WorkspaceLimits(z_max=0.5, reach_min=0.30, reach_max=0.70),
        start_pose=_START_POSE,
        wrist_turn_deg=_PANDA_WRIST_TURN_DEG,
        runs="real",
        build=RealBuild(
            make="trajgen.robots.franky:connect_franky",
            setup_errors=("trajgen.robots.franky:FrankySetupError",),
            motion_errors=("trajgen.robots.franky:RobotMotionError",),
        ),
        needs=(
            f"{FRANKY_INSTALL} and a robot at --robot-host: the arm's FCI, "
            "or `franky-sim -s mujoco`"
        ),
    ),
    "sawyer": RobotEntry(
        name="sawyer",
        arm="Rethink Sawyer (robosuite's model)",
        gripper="Robotiq 2F-85 (MuJoCo Menagerie)",
        hand=_ROBOTIQ_2F85,
        # benchmarks/reach.py --robot sawyer --z-max 0.5 --r-max 1.1: every bearing and yaw
        # reached from 0.10 m, the nearest distance tried, to 0.825 m over z in [0, 0.5];
        # at z <= 0.3 to 0.85 m
        limits=WorkspaceLimits(z_max=0.5, reach_min=0.10, reach_max=0.825),
        start_pose=_START_POSE,
        wrist_turn_deg=540.0,
        runs="simulation",
        build=SimBuild(model="sawyer", make="trajgen.robots.sim_arm:SimArm"),
        needs="robosuite==1.5.2 installed with --no-deps (its model files only)",
        unsupported_tasks={
            "push_left_bottle_to_orange": (
                "the reference's push, aimed for the Panda's hand (the bottle stops a few cm "
                "short of the orange), drives the bottle on into the orange with the 2F-85, "
                "whose 7.5 cm thick housing pushes the 21 cm bottle higher up and further: "
                "gaps of 0-17 mm at the end (the Panda's 36 mm on seed 3), and on seed 3 "
                "the bottle bumps the orange, which rolls away (0.31 m)"
            ),
            "move_right_fruit_to_bottle": (
                "a tall pear set down upright beside the bottle starts to tilt while the "
                "2F-85 opens (its fingertips draw back towards the palm as they open) and "
                "falls and rolls as the hand rises: 0.077 and 0.053 m from the bottle on "
                "seeds 2 and 3 (the Panda's reference also fails seed 2, 0.071 m)"
            ),
        },
    ),
}
"""Every robot, by its --robot name."""


class UnknownRobotNameError(UnknownNameError):
    """A --robot value not in ROBOTS; the message names the valid ones."""


def robot_entry(name: str) -> RobotEntry:
    """The catalogue entry called name; raises UnknownRobotNameError naming the valid ones."""
    try:
        return ROBOTS[name]
    except KeyError:
        raise UnknownRobotNameError(
            f"unknown robot {name!r}; valid robots: {', '.join(sorted(ROBOTS))}"
        ) from None


def sim_entry(model: str) -> RobotEntry:
    """The first catalogue entry whose scene mounts the MuJoCo model `model` (the robot a
    World built for it is, unless told otherwise); UnknownRobotNameError naming the
    models the catalogue mounts."""
    for entry in ROBOTS.values():
        if entry.model == model:
            return entry
    mounted = sorted({e.model for e in ROBOTS.values() if e.model is not None})
    raise UnknownRobotNameError(
        f"no robot of the catalogue mounts the model {model!r}; models mounted: "
        f"{', '.join(mounted)}"
    )
