import math

import mujoco
import numpy as np
import pytest

from fakes.previous_ik import PreviousIKSolver
from trajgen.robots import IKResult, IKSolver, top_down_quat
from trajgen.sim import SceneSpec, World


@pytest.fixture(scope="module")
def world() -> World:
    return World(SceneSpec(()))


@pytest.fixture(scope="module")
def ik(world: World) -> IKSolver:
    return IKSolver(
        world.model,
        world.tcp_site,
        world.arm_qpos_adr,
        world.arm_dof_adr,
        posture=np.array(world.built.robot.home_qpos),
    )


def rot_err(q_a: np.ndarray, q_b: np.ndarray) -> float:
    return 2.0 * math.acos(min(1.0, abs(float(np.dot(q_a, q_b)))))


def test_random_reachable_top_down_targets(ik: IKSolver, world: World) -> None:
    rng = np.random.default_rng(7)
    home = np.array(world.built.robot.home_qpos)
    worst_p = worst_r = 0.0
    for _ in range(60):
        target = rng.uniform([-0.4, 0.25, 0.02], [0.4, 0.7, 0.45])
        yaw = rng.uniform(-math.pi / 2, math.pi / 2)
        quat = top_down_quat(yaw)
        res = ik.solve(target, quat, home)
        pos, q = ik.site_pose(res.q)
        assert res.converged, (target, yaw, res)
        assert np.all(res.q >= ik.lower - 1e-9) and np.all(res.q <= ik.upper + 1e-9)
        worst_p = max(worst_p, float(np.linalg.norm(pos - target)))
        worst_r = max(worst_r, rot_err(q, quat))
    assert worst_p < 1e-3 and worst_r < 0.01


def test_warm_started_waypoints_take_few_iterations(ik: IKSolver, world: World) -> None:
    q = np.array(world.built.robot.home_qpos)
    iters = []
    for t in np.linspace(0, 1, 100):
        a = 2 * math.pi * t
        target = np.array([0.3 * math.cos(a), 0.5 + 0.15 * math.sin(a), 0.1])
        res = ik.solve(target, top_down_quat(0.0), q)
        assert res.converged
        iters.append(res.iterations)
        q = res.q
    assert max(iters[1:]) <= 6


def test_yaw_convention_fingers_along_x_at_yaw_zero(ik: IKSolver, world: World) -> None:
    m = world.model
    left = m.body("panda/left_finger").id
    right = m.body("panda/right_finger").id
    home = np.array(world.built.robot.home_qpos)
    for yaw in (0.0, math.pi / 4, math.pi / 2, -1.0):
        res = ik.solve(np.array([0.1, 0.5, 0.2]), top_down_quat(yaw), home)
        ik.site_pose(res.q)
        d = ik.data
        d.qpos[world.finger_qpos_adr] = 0.04

        mujoco.mj_kinematics(m, d)
        between = d.xpos[left] - d.xpos[right]
        angle = math.atan2(between[1], between[0])
        # the fingers' axis is at yaw (mod pi: the gripper is symmetric)
        diff = (angle - yaw + math.pi / 2) % math.pi - math.pi / 2
        assert abs(diff) < 1e-3, (yaw, angle)
        assert abs(between[2]) < 1e-4
        # the tcp frame points down and its yaw reads back
        mat = d.site_xmat[world.tcp_site].reshape(3, 3)
        assert mat[:, 2] == pytest.approx([0.0, 0.0, -1.0], abs=1e-3)
        assert math.atan2(mat[1, 0], mat[0, 0]) == pytest.approx(yaw, abs=1e-3)
        # the controlled point is midway between the fingertip pads
        mid = (d.xpos[left] + d.xpos[right]) / 2
        assert np.linalg.norm(mid[:2] - d.site_xpos[world.tcp_site][:2]) < 1e-4


def solvers(world: World) -> tuple[IKSolver, IKSolver]:
    args = (world.model, world.tcp_site, world.arm_qpos_adr, world.arm_dof_adr)
    posture = np.array(world.built.robot.home_qpos)
    return (
        PreviousIKSolver(*args, posture=posture),
        IKSolver(*args, posture=posture),
    )


def restart_seeds(ik: IKSolver, home: np.ndarray) -> np.ndarray:
    # the simulated Panda's restart seeds: home and 24 uniform draws from generator 0
    rng = np.random.default_rng(0)
    return np.vstack([home, rng.uniform(ik.lower, ik.upper, (24, 7))])


def fixed_cases(world: World) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """(target, quat, start): random top-down targets from home and from the restart seeds,
    some of them out of reach, and a warm-started circle."""
    home = np.array(world.built.robot.home_qpos)
    ref, _ = solvers(world)
    seeds = restart_seeds(ref, home)
    rng = np.random.default_rng(11)
    cases = []
    for k in range(12):
        target = rng.uniform([-0.8, -0.2, 0.0], [0.8, 0.9, 0.6])  # some beyond reach
        quat = top_down_quat(rng.uniform(-math.pi, math.pi))
        cases += [(target, quat, s) for s in seeds[k % 3 :: 3]]
    q = home
    for t in np.linspace(0, 1, 40):
        a = 2 * math.pi * t
        target = np.array([0.3 * math.cos(a), 0.5 + 0.15 * math.sin(a), 0.1])
        cases.append((target, top_down_quat(a / 2), q))
        q = ref.solve(target, top_down_quat(a / 2), q).q
    return cases


def test_matches_the_reference_solver(world: World) -> None:
    ref, new = solvers(world)
    converged = stuck = 0
    worst_other = 0.0
    for target, quat, q0 in fixed_cases(world):
        a, b = ref.solve(target, quat, q0), new.solve(target, quat, q0)
        assert (b.converged, b.iterations) == (a.converged, a.iterations), (target, q0)
        diff = float(np.abs(a.q - b.q).max())
        if a.converged:
            converged += 1
            assert diff < 1e-9, (target, q0, diff)
            assert abs(a.pos_err - b.pos_err) < 1e-9 and abs(a.rot_err - b.rot_err) < 1e-9
        else:
            # far from any solution, where the damped step is ill-conditioned, rounding
            # differences grow over 60 iterations; these results are discarded by callers
            worst_other = max(worst_other, diff)
            stuck += bool(np.all(a.q == b.q))
    # the set exercises both outcomes, and the fixed-point exit returns identical joints
    assert converged >= 40 and stuck >= 5, (converged, stuck)
    assert worst_other < 1e-6


def noise_bound(
    ref: IKSolver, target: np.ndarray, quat: np.ndarray, starts: np.ndarray, a: IKResult
) -> float:
    """1e-9 rad or, where the reference's own result moves more under a rounding-sized
    change (its start moved by 1e-13 rad: ill-conditioned steps on the way), 10x that."""
    for q0 in starts:
        if np.array_equal(ref.solve(target, quat, q0).q, a.q):
            moved = float(np.abs(ref.solve(target, quat, q0 + 1e-13).q - a.q).max())
            return max(1e-9, 10 * moved)
    raise AssertionError("the reference's choice comes from none of the starts")


def test_restarts_choose_the_same_solution(world: World) -> None:
    ref, new = solvers(world)
    home = np.array(world.built.robot.home_qpos)
    seeds = restart_seeds(new, home)
    rng = np.random.default_rng(5)
    found = 0
    for _ in range(8):
        target = rng.uniform([-0.6, 0.0, 0.0], [0.6, 0.8, 0.5])
        quat = top_down_quat(rng.uniform(-math.pi, math.pi))
        q_prev = seeds[int(rng.integers(len(seeds)))]
        a = ref.solve_restarts(target, quat, q_prev, seeds)
        b = new.solve_restarts(target, quat, q_prev, seeds)
        assert (a is None) == (b is None), target
        if a is not None and b is not None:
            found += 1
            assert a.iterations == b.iterations
            starts = np.vstack([q_prev, seeds])
            assert np.abs(a.q - b.q).max() < noise_bound(ref, target, quat, starts, a)
    assert found >= 3


def test_fixed_point_exit_reports_every_iteration(ik: IKSolver, world: World) -> None:
    # far beyond reach from a joint-limit seed: the step only pushes into the limits
    seeds = restart_seeds(ik, np.array(world.built.robot.home_qpos))
    ref, _ = solvers(world)
    target, quat = np.array([0.0, 1.6, 0.3]), top_down_quat(0.0)
    exits = 0
    for q0 in seeds:
        a, b = ref.solve(target, quat, q0), ik.solve(target, quat, q0)
        assert not b.converged and b.iterations == ik.settings.max_iter
        assert np.array_equal(a.q, b.q) or np.abs(a.q - b.q).max() < 1e-6
        exits += bool(np.array_equal(a.q, b.q))
    assert exits >= 1


@pytest.mark.slow
@pytest.mark.parametrize("task_id", ["pick_rightmost_can", "move_can_to_bottom"])
def test_reference_episode_verdict_unchanged(task_id: str, monkeypatch: pytest.MonkeyPatch) -> None:
    from trajgen.agent import EpisodeConfig, SilentObserver
    from trajgen.robots import sim_arm
    from trajgen.wiring import RunOptions, run_episode

    def verdict() -> tuple[bool, str, dict[str, float]]:
        rec = run_episode(
            task_id,
            trial=0,
            seed=0,
            config=EpisodeConfig(video=False, max_attempts=1),
            run=RunOptions(SilentObserver()),
        )
        gt = rec.attempts[-1].ground_truth
        assert gt is not None, rec.end_reason
        return gt.success, gt.reason, gt.measured

    now = verdict()
    monkeypatch.setattr(sim_arm, "IKSolver", PreviousIKSolver)
    before = verdict()
    assert now[0] and before[0], (now[1], before[1])
    assert now[2].keys() == before[2].keys()
    # joints equal to rounding noise; contacts carry that on, by an amount that differs
    # between CPUs (a released can lands 1-2 mm apart): the measured values agree to
    # well within every criterion's margin, and the reason texts, printed from them to
    # the millimetre, are not compared
    for k, v in now[2].items():
        assert v == pytest.approx(before[2][k], abs=5e-3), k
