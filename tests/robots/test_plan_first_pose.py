"""The first pose's two yaws (yaw and yaw + pi): the one that cannot beat the other is not
solved, and plans are the previous planner's."""

import math
from collections.abc import Iterator

import mujoco
import numpy as np
import pytest

from fakes.previous_plan import PreviousPlanArm
from trajgen.robots import IKResult, SimArm
from trajgen.robots.ik import top_down_quat
from trajgen.sim import SceneSpec, World
from trajgen.trajectory import TrajectoryError, WorkspaceLimits

# wide enough that any first pose is tried: the IK, not the workspace, refuses it
WIDE = WorkspaceLimits(
    x_min=-1.5, x_max=1.5, y_min=-1.5, y_max=1.5, z_min=-0.5, z_max=1.5, max_step=10.0
)


@pytest.fixture(scope="module")
def world() -> World:
    return World(SceneSpec(()))


@pytest.fixture(scope="module")
def arms(world: World) -> tuple[SimArm, PreviousPlanArm]:
    return SimArm(world, limits=WIDE), PreviousPlanArm(world, limits=WIDE)


class Counted:
    """Counts an arm's IK solves and their iterations while in a with block."""

    def __init__(self, arm: SimArm) -> None:
        self.arm, self.solves, self.iterations = arm, 0, 0

    def __enter__(self) -> "Counted":
        solve = type(self.arm.ik).solve
        ik = self.arm.ik

        def counting(pos: np.ndarray, quat: np.ndarray, q0: np.ndarray) -> IKResult:
            r = solve(ik, pos, quat, q0)
            self.solves += 1
            self.iterations += r.iterations
            return r

        ik.solve = counting  # type: ignore[method-assign]
        return self

    def __exit__(self, *exc: object) -> None:
        del self.arm.ik.solve


def yaw_of(quat: np.ndarray) -> float:
    mat = np.zeros(9)
    mujoco.mju_quat2Mat(mat, quat)
    return math.atan2(mat[3], mat[0])


def test_least_joint_change_bounds_every_solution(arms: tuple[SimArm, PreviousPlanArm]) -> None:
    ik = arms[0].ik
    rng = np.random.default_rng(2)
    tight = 0
    for _ in range(300):
        qa = rng.uniform(ik.lower, ik.upper)
        qb = np.clip(qa + rng.normal(0.0, rng.choice([0.05, 0.5, 2.0]), 7), ik.lower, ik.upper)
        _, quat = ik.site_pose(qb)
        for tol in (0.0, 0.01):
            floor = ik.least_joint_change(qa, quat, tol)
            change = float(np.abs(qb - qa).max())
            assert floor <= change, (qa, qb, floor, change)
            tight += floor > 0.1 * change
    assert tight > 150, tight  # not a bound that is trivially 0


def test_from_home_the_other_yaw_cannot_be_within_the_jump_limit(
    arms: tuple[SimArm, PreviousPlanArm],
) -> None:
    arm = arms[0]
    yaw = float(arm.entry.start_pose[3])
    floor = arm.ik.least_joint_change(arm._home_q, top_down_quat(yaw + math.pi), 0.01)
    assert floor > 0.4


def line(a: list[float], b: list[float], n: int) -> list[list[float]]:
    return [[s + (e - s) * (i + 1) / n for s, e in zip(a, b, strict=True)] for i in range(n)]


@pytest.mark.parametrize("flip", [0.0, math.pi])
def test_a_first_pose_near_the_wrist_takes_one_solve(
    arms: tuple[SimArm, PreviousPlanArm], flip: float
) -> None:
    # from home, a short move at the start yaw (or the same grasp at yaw + pi): the yaw
    # the wrist is at converges from the warm start; the other is past the wrist's limit,
    # where the previous planner ran every restart to its last iteration
    arm, previous = arms
    arm._q_to = previous._q_to = arm._home_q.copy()
    start = list(arm.entry.start_pose)
    end = [start[0] + 0.05, start[1], start[2] - 0.05, math.remainder(start[3] + flip, 2 * math.pi)]
    poses = line(start, end, 10)
    with Counted(arm) as new, Counted(previous) as old:
        _, qs = arm.plan(poses)
        _, qs_old = previous.plan(poses)
    assert np.array_equal(qs, qs_old) and arm._plan_offset == previous._plan_offset
    assert new.solves == len(poses), new.solves
    assert new.iterations <= 5 * len(poses), new.iterations
    assert old.solves > len(poses) + 20 and old.iterations > 1000, (old.solves, old.iterations)


def sequences(
    arm: SimArm, rng: np.random.Generator, n: int
) -> Iterator[tuple[np.ndarray, np.ndarray]]:
    """(q_now, poses): the arm at home, at a top-down solution or anywhere in its limits;
    a first pose near the tool (or anywhere, some beyond reach) at a yaw near the tool's,
    near it + pi, near it + pi/2 or anywhere; then a random walk, now and then a jump."""
    ik, home = arm.ik, arm._home_q
    for _ in range(n):
        kind = rng.choice(3, p=[0.2, 0.7, 0.1])
        if kind == 0:
            q_now = home.copy()
        elif kind == 1:
            target = rng.uniform([-0.5, 0.1, 0.0], [0.5, 0.8, 0.6])
            q_now = ik.solve(target, top_down_quat(rng.uniform(-math.pi, math.pi)), home).q
        else:
            q_now = rng.uniform(ik.lower, ik.upper)
        pos, quat = ik.site_pose(q_now)
        yaw = yaw_of(quat)
        if rng.random() < 0.8:
            p0 = pos + rng.normal(0.0, 0.03, 3)
        else:
            p0 = rng.uniform([-0.9, -0.3, -0.1], [0.9, 1.0, 0.9])
        yaws = [yaw, yaw + math.pi, rng.uniform(-math.pi, math.pi), yaw + math.pi / 2]
        poses = [[*p0, yaws[rng.choice(4, p=[0.4, 0.3, 0.2, 0.1])] + rng.normal(0.0, 0.2)]]
        for _ in range(int(rng.integers(0, 30))):
            big = rng.random() < 0.1
            x, y, z, w = poses[-1]
            dx, dy, dz = rng.normal(0.0, 0.05 if big else 0.005, 3)
            poses.append([x + dx, y + dy, z + dz, w + rng.normal(0.0, 0.5 if big else 0.02)])
        arr = np.array(poses)
        arr[:, 3] = np.remainder(arr[:, 3] + math.pi, 2 * math.pi) - math.pi
        yield q_now, np.clip(arr, [-1.5, -1.5, -0.5, -math.pi], [1.5, 1.5, 1.5, math.pi])


def outcome(arm: SimArm, q_now: np.ndarray, poses: np.ndarray) -> tuple[object, ...]:
    arm._q_to = q_now.copy()
    try:
        _, qs = arm.plan(poses)
    except TrajectoryError as e:
        return ("refused", e.index, str(e))
    return ("planned", arm._plan_offset, qs)


def test_plans_are_the_previous_planners(arms: tuple[SimArm, PreviousPlanArm]) -> None:
    arm, previous = arms
    rng = np.random.default_rng(10)
    planned = refused_first = refused_later = fewer = 0
    for q_now, poses in sequences(arm, rng, 40):
        with Counted(arm) as new, Counted(previous) as old:
            a = outcome(arm, q_now, poses)
            b = outcome(previous, q_now, poses)
        assert a[:2] == b[:2], (q_now, poses, a[:2], b[:2])
        if a[0] == "planned":
            assert np.array_equal(a[2], b[2]), (q_now, poses)  # type: ignore[arg-type]
            planned += 1
        else:
            assert a[2] == b[2]
            refused_first += a[1] == 0
            refused_later += a[1] != 0
        assert new.solves <= old.solves
        fewer += new.solves + 20 < old.solves  # a yaw's restarts not run
    # the set covers plans, refusals at the first pose and later, and skipped solves
    assert planned >= 10 and refused_first >= 10 and refused_later >= 5, (
        planned,
        refused_first,
        refused_later,
    )
    assert fewer >= 10, fewer
