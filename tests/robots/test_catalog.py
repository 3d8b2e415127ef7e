"""The robot catalogue: one entry per robot holds its facts and names how it is built; the
builders resolve, the robots state what their entry says, and a bad entry is refused."""

from __future__ import annotations

import dataclasses
import inspect
import math

import pytest

from trajgen.robots import ROBOTS, Robot, SimArm, robot_entry
from trajgen.robots.catalog import (
    RealBuild,
    SimBuild,
    UnknownRobotNameError,
    resolve_entry_point,
    sim_entry,
)
from trajgen.sim import ROBOT_MODELS, SceneSpec
from trajgen.trajectory import TrajectoryError, WorkspaceLimits
from trajgen.wiring import RobotSetupError, build_sim_robot, check_robot


@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_every_entry_resolves_to_what_builds_it(name: str) -> None:
    entry = ROBOTS[name]
    assert entry.name == name and entry.buildable
    assert entry.reach == (entry.limits.reach_min, entry.limits.reach_max)
    assert entry.max_opening == entry.hand.max_opening
    build = entry.build
    if isinstance(build, SimBuild):
        assert entry.runs == "simulation" and entry.model in ROBOT_MODELS
        assert list(inspect.signature(build.maker()).parameters)[:2] == ["world", "entry"]
    else:
        assert isinstance(build, RealBuild) and entry.runs == "real" and entry.model is None
        assert list(inspect.signature(build.maker()).parameters)[:2] == ["host", "entry"]
        errors = build.setup_error_types() + build.motion_error_types()
        assert errors and all(issubclass(e, Exception) for e in errors)


def test_a_robot_states_the_facts_of_the_entry_it_was_built_from(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    panda = robot_entry("panda")
    other = dataclasses.replace(
        panda,
        name="narrow_panda",
        hand=dataclasses.replace(panda.hand, max_opening=0.05),
        limits=WorkspaceLimits(z_max=0.4, reach_min=0.4, reach_max=0.6),
        wrist_turn_deg=100.0,
    )
    monkeypatch.setitem(ROBOTS, other.name, other)
    world, robot = build_sim_robot(other.name, SceneSpec(()))
    try:
        assert isinstance(robot, SimArm) and isinstance(robot, Robot)
        assert robot.info.name == "narrow_panda" and robot.info.arm == panda.arm
        assert robot.gripper.max_opening == 0.05 and robot.limits == other.limits
        assert robot.start_pose.to_list() == list(panda.start_pose)
        # a world built for the Panda's model is the Panda unless told otherwise
        assert SimArm(world).entry == panda
        x, y, z, _ = robot.start_pose.to_list()
        turning = [[x, y, z, math.remainder(0.05 * k, math.tau)] for k in range(1, 200)]
        with pytest.raises(TrajectoryError, match="turn only about 100 deg in one go"):
            robot.check(turning)  # 570 deg: past the Panda's wrist
    finally:
        world.close()


def test_an_entry_point_is_module_colon_attr() -> None:
    assert resolve_entry_point("trajgen.robots.sim_arm:SimArm") is SimArm
    assert resolve_entry_point(SimArm) is SimArm
    with pytest.raises(ValueError, match=r"'module:attr', got 'trajgen\.robots\.SimArm'"):
        resolve_entry_point("trajgen.robots.SimArm")


def test_a_build_that_does_not_match_where_the_robot_runs_is_refused() -> None:
    panda = robot_entry("panda")
    with pytest.raises(ValueError, match="runs in simulation: its build is a SimBuild"):
        dataclasses.replace(panda, build=RealBuild(make="trajgen.robots.franky:connect_franky"))


def test_an_entry_whose_builder_is_not_installed_is_refused_naming_what_it_needs(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    missing = dataclasses.replace(
        robot_entry("franky"),
        name="far_arm",
        build=RealBuild(make="no_such_package.arm:connect"),
        needs="pip install far-arm",
    )
    monkeypatch.setitem(ROBOTS, "far_arm", missing)
    assert not missing.buildable
    with pytest.raises(RobotSetupError) as e:
        check_robot("far_arm", "h")
    assert str(e.value) == (
        "robot 'far_arm' is in the catalogue but this installation cannot build it (it "
        "needs pip install far-arm); buildable robots: franky, panda, sawyer"
    )


def test_unknown_names_and_models_are_refused_naming_the_valid_ones() -> None:
    with pytest.raises(UnknownRobotNameError, match="valid robots: franky, panda, sawyer"):
        robot_entry("nao")
    assert sim_entry("sawyer") is ROBOTS["sawyer"]
    with pytest.raises(UnknownRobotNameError, match="models mounted: panda, sawyer"):
        sim_entry("ur5e")
