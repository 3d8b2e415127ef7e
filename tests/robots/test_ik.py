import math

import mujoco
import numpy as np
import pytest

from trajgen.robots import IKSolver, top_down_quat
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
