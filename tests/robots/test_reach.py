"""Reach near the base: IK restarts where the warm start fails, and the joint-jump guard."""

import dataclasses
import math

import numpy as np
import pytest

from trajgen.robots import MAX_JOINT_JUMP, SimPanda
from trajgen.robots.catalog import robot_entry
from trajgen.robots.ik import top_down_quat
from trajgen.robots.panda import IK_POS_TOL, IK_ROT_TOL
from trajgen.sim import SceneSpec, World
from trajgen.trajectory import TrajectoryError


@pytest.fixture(scope="module")
def robot() -> SimPanda:
    return SimPanda(World(SceneSpec(())))


def line(a: list[float], b: list[float], n: int) -> list[list[float]]:
    return [[s + (e - s) * (i + 1) / n for s, e in zip(a, b, strict=True)] for i in range(n)]


def test_circle_through_y_025_in_front_of_the_base_is_planned_without_jumps(
    robot: SimPanda,
) -> None:
    home = robot.ee_pose().to_list()
    circle = [
        [0.05 * math.cos(a), 0.3 + 0.05 * math.sin(a), 0.015, 0.0]
        for a in np.linspace(0.0, 2 * math.pi, 120)
    ]
    above = [0.05, 0.3, 0.1, 0.0]
    poses = line(home, above, 50) + line(above, circle[0], 20) + circle
    _, qs = robot.plan(poses)
    assert float(np.abs(np.diff(qs, axis=0)).max()) <= MAX_JOINT_JUMP
    # every solution reaches its pose
    for pose, q in zip(poses, qs, strict=True):
        pos, _ = robot.ik.site_pose(q)
        assert np.linalg.norm(pos - np.array(pose[:3])) < 1e-3


def test_a_path_that_needs_another_arm_configuration_is_refused_by_name(
    robot: SimPanda,
) -> None:
    # straight down from the start pose to 20 cm in front of the base: the arm's
    # planar configurations run out of elbow at mid-height
    home = robot.ee_pose().to_list()
    with pytest.raises(TrajectoryError, match=r"another configuration|out of the arm's reach") as e:
        robot.plan(line(home, [0.0, 0.2, 0.05, 0.0], 60))
    assert e.value.index is not None and e.value.index > 0


def test_a_pose_reached_within_the_robots_tolerance_is_not_called_a_wrist_limit() -> None:
    # a solver held to a tolerance it can never meet (0 m) still ends well within the
    # robot's (IK_POS_TOL): the robot accepts such a solution instead of blaming the wrist.
    # (The case arises at the edge of reach, where the solver stops short of its own
    # tolerance; where exactly depends on the CPU's floating point, so it is made here.)
    strict = SimPanda(World(SceneSpec(())))
    strict.ik.settings = dataclasses.replace(strict.ik.settings, pos_tol=0.0)
    home = strict.ee_pose().to_list()
    target = [-0.129, 0.502, 0.45, 0.0]
    alone = strict.ik.solve(np.array(target[:3]), top_down_quat(0.0), strict._q_to)
    assert not alone.converged and alone.pos_err < IK_POS_TOL
    _, qs = strict.plan(line(home, target, 40))
    pos, _ = strict.ik.site_pose(qs[-1])
    assert np.linalg.norm(pos - np.array(target[:3])) < IK_POS_TOL


def _reaches(robot: SimPanda, pos: np.ndarray, yaw: float) -> bool:
    """Whether the IK reaches pos at yaw (or yaw + pi) from one of the robot's seeds."""
    for y in (yaw, yaw + math.pi):
        for q0 in robot._seeds:
            r = robot.ik.solve(pos, top_down_quat(y), q0)
            if r.pos_err < IK_POS_TOL and r.rot_err < IK_ROT_TOL:
                return True
    return False


@pytest.mark.slow
def test_the_stated_workspace_is_reachable_everywhere_in_it_at_every_yaw(
    robot: SimPanda,
) -> None:
    lim = robot.limits
    assert lim == robot_entry("panda").limits and math.isfinite(lim.reach_max)
    rng = np.random.default_rng(3)
    tried = 0
    while tried < 80:
        x, y = rng.uniform(lim.x_min, lim.x_max), rng.uniform(lim.y_min, lim.y_max)
        if not lim.reach_min <= math.hypot(x, y) <= lim.reach_max:
            continue
        z, yaw = rng.uniform(lim.z_min, lim.z_max), rng.uniform(lim.yaw_min, lim.yaw_max)
        assert _reaches(robot, np.array([x, y, z]), yaw), (x, y, z, yaw)
        tried += 1
    assert "every yaw is reachable" in lim.describe()
