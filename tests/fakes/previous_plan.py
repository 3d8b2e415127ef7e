"""The simulated arm's previous planning, the baseline of tests/robots/test_plan_first_pose.py
and benchmarks/ik.py."""

from __future__ import annotations

import math

import numpy as np

from trajgen.angles import wrap
from trajgen.robots import IKResult, IKSolver, SimArm
from trajgen.robots.ik import top_down_quat
from trajgen.robots.sim_arm import IK_POS_TOL, IK_ROT_TOL, MAX_JOINT_JUMP
from trajgen.trajectory import validate_trajectory

__all__ = ["PreviousPlanArm", "previous_restarts"]


def previous_restarts(
    ik: IKSolver, pos: np.ndarray, quat: np.ndarray, q_prev: np.ndarray, seeds: np.ndarray
) -> IKResult | None:
    """IKSolver.solve_restarts as it was: every start solved, the warm one again."""
    best: IKResult | None = None
    best_jump = math.inf
    for q0 in (q_prev, *seeds):
        r = ik.solve(pos, quat, q0)
        if not r.converged:
            continue
        jump = float(np.abs(r.q - q_prev).max())
        if jump < best_jump:
            best, best_jump = r, jump
    return best


class PreviousPlanArm(SimArm):
    """SimArm with plan and _solve_next as they were before the first pose's second yaw
    was skipped where it cannot win (both yaws solved in turn, every restart run), kept
    verbatim as the baseline the tests compare plans with and benchmarks/ik.py compares
    speed with."""

    def plan(self, poses: object) -> tuple[np.ndarray, np.ndarray]:
        start = self.world.tcp_pose()
        arr = validate_trajectory(poses, self.limits, start=[float(v) for v in start[:3]])
        q_now = self._q_to.copy()
        best: tuple[float, float, np.ndarray] | None = None
        errs = (math.inf, math.inf)
        for offset in (0.0, math.pi):
            r = self._solve_next(arr[0, :3], arr[0, 3] + offset, q_now)
            if r.converged:
                cost = float(np.abs(r.q - q_now).max())
                if best is None or cost < best[0]:
                    best = (cost, offset, r.q)
            else:
                errs = (r.pos_err, r.rot_err)
        if best is None:
            raise self._unreachable(0, arr[0], *errs)
        cost, offset, q = best
        if cost > MAX_JOINT_JUMP:
            raise self._jump(0, arr[0], cost)
        qs = np.empty((len(arr), len(q)))
        qs[0] = q
        yaw = arr[0, 3] + offset
        for i in range(1, len(arr)):
            yaw += wrap(arr[i, 3] - arr[i - 1, 3])
            r = self._solve_next(arr[i, :3], yaw, qs[i - 1])
            if not r.converged:
                raise self._unreachable(i, arr[i], r.pos_err, r.rot_err)
            jump = float(np.abs(r.q - qs[i - 1]).max())
            if jump > MAX_JOINT_JUMP:
                if int(np.argmax(np.abs(r.q - qs[i - 1]))) == len(r.q) - 1:
                    raise self._wrist_limit(i, arr[i])
                raise self._jump(i, arr[i], jump)
            qs[i] = r.q
        self._plan_offset = offset
        return arr, qs

    def _solve_next(self, pos: np.ndarray, yaw: float, q_prev: np.ndarray) -> IKResult:
        quat = top_down_quat(yaw)
        r = self.ik.solve(pos, quat, q_prev)
        ok = r.pos_err < IK_POS_TOL and r.rot_err < IK_ROT_TOL
        if ok and float(np.abs(r.q - q_prev).max()) <= MAX_JOINT_JUMP:
            return IKResult(r.q, r.pos_err, r.rot_err, r.iterations, True)
        alt = previous_restarts(self.ik, pos, quat, q_prev, self._seeds)
        if alt is not None and (
            not ok or np.abs(alt.q - q_prev).max() < np.abs(r.q - q_prev).max()
        ):
            return alt
        return IKResult(r.q, r.pos_err, r.rot_err, r.iterations, ok)
