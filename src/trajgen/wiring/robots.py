"""Robots built from their catalogue entry (trajgen.robots.catalog) by their --robot name,
and the facts the prompt states about a robot, read through the Robot protocol.

Adding a robot is one catalogue entry: a simulated one names the MuJoCo model its scene
mounts and what drives it in a World, a real one what connects to it at a host.
"""

from __future__ import annotations

import threading
from typing import Protocol, runtime_checkable

from trajgen.cpus import usable_cpus
from trajgen.errors import UsageError
from trajgen.prompts import RobotFacts
from trajgen.robots import Robot
from trajgen.robots.catalog import ROBOTS, RealBuild, RobotEntry, SimBuild, robot_entry
from trajgen.sim import SceneSpec, World

__all__ = [
    "POINTS_PER_TRAJECTORY",
    "POINT_SPACING_M",
    "RobotSetupError",
    "build_real_robot",
    "build_sim_robot",
    "check_robot",
    "close_robot",
    "real_build",
    "robot_facts",
]

POINTS_PER_TRAJECTORY = 100
"""Poses of one trajectory at the default speed (code output; the paper's 100)."""
POINT_SPACING_M = 0.01
"""m between consecutive poses at the default speed (numbers output; the paper's 0.01)."""


_builds = threading.BoundedSemaphore(usable_cpus())
"""Worlds this process compiles at once: one per CPU it may use. A compile's transient
memory is a few times what the built world keeps, and builds beyond the CPUs only share
them, so episodes starting together build in turn (16 at once on 2 CPUs: a peak of 1.7 GB
-> 0.8 GB, and 18 s -> 7 s)."""


class RobotSetupError(UsageError, ValueError):
    """A robot that cannot be used as asked (unknown, not buildable here, no host given);
    the message says what would be valid or what to install or start."""


def _build(entry: RobotEntry) -> SimBuild | RealBuild:
    if entry.build is None or not entry.buildable:
        needs = f" (it needs {entry.needs})" if entry.needs else ""
        buildable = sorted(n for n, e in ROBOTS.items() if e.buildable)
        raise RobotSetupError(
            f"robot {entry.name!r} is in the catalogue but this installation cannot build "
            f"it{needs}; buildable robots: {', '.join(buildable)}"
        )
    return entry.build


def check_robot(name: str, host: str | None) -> RobotEntry:
    """The catalogue entry of --robot name, refused before anything runs when it is
    unknown, cannot be built here, or is a real robot without --robot-host (a simulated
    one given a host is refused too)."""
    try:
        entry = robot_entry(name)
    except KeyError as exc:
        raise RobotSetupError(str(exc)) from None
    _build(entry)
    if entry.runs == "real" and not host:
        raise RobotSetupError(
            f"robot {name!r} is a real robot: give --robot-host HOST (the address of its "
            f"controller{'; it needs ' + entry.needs if entry.needs else ''})"
        )
    if entry.runs == "simulation" and host:
        raise RobotSetupError(
            f"robot {name!r} runs in simulation and takes no --robot-host; real robots: "
            f"{', '.join(sorted(n for n, e in ROBOTS.items() if e.runs == 'real')) or 'none'}"
        )
    return entry


def build_sim_robot(name: str, scene: SceneSpec) -> tuple[World, Robot]:
    """The world of scene with robot `name` mounted, and the Robot driving it."""
    entry = check_robot(name, None)
    build = _build(entry)
    if not isinstance(build, SimBuild):
        raise RobotSetupError(f"robot {name!r} is a real robot, not a simulated one")
    with _builds:
        world = World(scene, robot=build.model)
    try:
        return world, build.maker()(world, entry)
    except BaseException:
        world.close()
        raise


def real_build(name: str, host: str) -> RealBuild:
    """How the real robot `name` at host is built; RobotSetupError when it cannot be."""
    build = _build(check_robot(name, host))
    if not isinstance(build, RealBuild):
        raise RobotSetupError(f"robot {name!r} runs in simulation, not on hardware")
    return build


def build_real_robot(name: str, host: str) -> Robot:
    """The real robot `name` connected at host (not moved yet); RobotSetupError (one
    line) when it cannot be. The caller closes it (close_robot)."""
    build = real_build(name, host)
    try:
        return build.maker()(host, robot_entry(name))
    except build.setup_error_types() as exc:
        raise RobotSetupError(str(exc).splitlines()[0]) from None


@runtime_checkable
class _Closable(Protocol):
    def close(self) -> None: ...


def close_robot(robot: Robot) -> None:
    """Let go of a real robot's connection, when it has one to let go of."""
    if isinstance(robot, _Closable):
        robot.close()


def robot_facts(robot: Robot) -> RobotFacts:
    """What the prompt tells the model about this robot, from the robot itself: its
    gripper, its start pose (where it is now, for a session's later commands) and its
    workspace."""
    g = robot.gripper
    now = robot.ee_pose()
    return RobotFacts(
        finger_length_m=g.finger_length,
        max_opening_m=g.max_opening,
        start_pose=(round(now.x, 3), round(now.y, 3), round(now.z, 3), round(now.yaw, 3)),
        workspace=robot.limits,
        points_per_trajectory=POINTS_PER_TRAJECTORY,
        point_spacing_m=POINT_SPACING_M,
    )
