"""The robot's previous IK solver, the baseline of tests/robots/test_ik.py and
benchmarks/ik.py."""

from __future__ import annotations

import math

import mujoco
import numpy as np

from trajgen.robots import IKResult, IKSolver

__all__ = ["PreviousIKSolver"]


class PreviousIKSolver(IKSolver):
    """The solver as it was before its step was reworked (two np.linalg.solve per inner
    step, the explicit pseudo-inverse, no fixed-point exit), kept verbatim as the baseline
    the tests compare results with and benchmarks/ik.py compares speed with."""

    def solve(self, pos: np.ndarray, quat: np.ndarray, q0: np.ndarray) -> IKResult:
        m, d = self.model, self.data
        q = np.clip(np.asarray(q0, dtype=np.float64).copy(), self.lower, self.upper)
        jac = np.zeros((6, m.nv))
        qcur, qneg, qerr, rv = np.zeros(4), np.zeros(4), np.zeros(4), np.zeros(3)
        pe = re = math.inf
        it = 0
        for it in range(1, self.settings.max_iter + 1):
            d.qpos[self.qadr] = q
            mujoco.mj_kinematics(m, d)
            mujoco.mj_comPos(m, d)
            err_p = pos - d.site_xpos[self.site]
            mujoco.mju_mat2Quat(qcur, d.site_xmat[self.site])
            mujoco.mju_negQuat(qneg, qcur)
            mujoco.mju_mulQuat(qerr, quat, qneg)
            mujoco.mju_quat2Vel(rv, qerr, 1.0)
            pe = float(np.linalg.norm(err_p))
            re = float(np.linalg.norm(rv))
            if pe < self.settings.pos_tol and re < self.settings.rot_tol:
                return IKResult(q, pe, re, it - 1, True)
            mujoco.mj_jacSite(m, d, jac[:3], jac[3:], self.site)
            dq = self._previous_step(jac[:, self.dadr], np.concatenate([err_p, rv]), q)
            q = np.clip(q + dq, self.lower, self.upper)
        return IKResult(q, pe, re, it, pe < self.settings.pos_tol and re < self.settings.rot_tol)

    def _previous_step(self, j_full: np.ndarray, err: np.ndarray, q: np.ndarray) -> np.ndarray:
        n = len(q)
        eye6 = np.eye(6)
        lam2 = self.settings.damping**2
        free = np.ones(n, dtype=bool)
        dq = np.zeros(n)
        for _ in range(n):
            j = j_full * free
            jjt = j @ j.T + lam2 * eye6
            dq = j.T @ np.linalg.solve(jjt, err)
            if self.posture is not None:
                pinv = j.T @ np.linalg.solve(jjt, eye6)
                pull = (np.eye(n) - pinv @ j) @ (self.settings.posture_gain * (self.posture - q))
                dq += pull * free
            nxt = q + dq
            over = free & (((nxt > self.upper) & (dq > 0)) | ((nxt < self.lower) & (dq < 0)))
            if not over.any():
                break
            free &= ~over
        return dq
