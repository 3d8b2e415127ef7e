"""Reach near the base: IK restarts where the warm start fails, and the joint-jump guard."""

import math

import numpy as np
import pytest

from trajgen.robots import MAX_JOINT_JUMP, SimPanda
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
