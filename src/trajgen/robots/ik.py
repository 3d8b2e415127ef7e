"""Damped-least-squares inverse kinematics for a top-down gripper pose.

Solves the arm joints so that a site reaches a position and orientation, on a
private MjData (the simulation state is never touched). Warm-started from the
previous solution, a nearby waypoint converges in one to three iterations.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

__all__ = ["IKResult", "IKSolver", "top_down_quat"]


def top_down_quat(yaw: float) -> NDArray[np.float64]:
    """w-x-y-z orientation of the tcp frame pointing down with its x axis at yaw (rad).

    The tcp frame's x axis is the fingers' closing direction, so at yaw 0 the
    fingers close along world x.
    """
    # Rz(yaw) composed with a rotation of pi about x (z down, y flipped)
    return np.array([0.0, math.cos(yaw / 2), math.sin(yaw / 2), 0.0])


@dataclass(frozen=True)
class IKResult:
    """q: (7,) rad. pos_err: m. rot_err: rad. converged: both below tolerance."""

    q: NDArray[np.float64]
    pos_err: float
    rot_err: float
    iterations: int
    converged: bool


class IKSolver:
    """DLS IK of one site over a set of joints (by qpos/dof address)."""

    def __init__(
        self,
        model: mujoco.MjModel,
        site_id: int,
        qpos_adr: NDArray[np.int64],
        dof_adr: NDArray[np.int64],
        *,
        damping: float = 1e-3,
        pos_tol: float = 1e-4,
        rot_tol: float = 1e-3,
        max_iter: int = 60,
        posture: NDArray[np.float64] | None = None,
        posture_gain: float = 0.05,
    ) -> None:
        self.model = model
        self.data = mujoco.MjData(model)
        self.site = site_id
        self.qadr = np.asarray(qpos_adr)
        self.dadr = np.asarray(dof_adr)
        jids = [int(np.flatnonzero(model.jnt_qposadr == a)[0]) for a in self.qadr]
        self.lower = model.jnt_range[jids, 0].copy()
        self.upper = model.jnt_range[jids, 1].copy()
        self.damping = damping
        self.pos_tol = pos_tol
        self.rot_tol = rot_tol
        self.max_iter = max_iter
        self.posture = posture
        self.posture_gain = posture_gain
        self._jac = np.zeros((6, model.nv))
        self._qerr = np.zeros(4)
        self._qcur = np.zeros(4)
        self._qneg = np.zeros(4)
        self._rv = np.zeros(3)

    def site_pose(self, q: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Forward kinematics: the site's position (3,) m and w-x-y-z quaternion at q."""
        d = self.data
        d.qpos[self.qadr] = q
        mujoco.mj_kinematics(self.model, d)
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, d.site_xmat[self.site])
        return d.site_xpos[self.site].copy(), quat

    def solve(
        self, pos: NDArray[np.float64], quat: NDArray[np.float64], q0: NDArray[np.float64]
    ) -> IKResult:
        """Joints that put the site at pos (m) with orientation quat (w-x-y-z), from q0."""
        m, d = self.model, self.data
        q = np.clip(np.asarray(q0, dtype=np.float64).copy(), self.lower, self.upper)
        jac = self._jac
        pe = re = math.inf
        it = 0
        for it in range(1, self.max_iter + 1):
            d.qpos[self.qadr] = q
            mujoco.mj_kinematics(m, d)
            mujoco.mj_comPos(m, d)
            err_p = pos - d.site_xpos[self.site]
            mujoco.mju_mat2Quat(self._qcur, d.site_xmat[self.site])
            mujoco.mju_negQuat(self._qneg, self._qcur)
            mujoco.mju_mulQuat(self._qerr, quat, self._qneg)
            mujoco.mju_quat2Vel(self._rv, self._qerr, 1.0)
            pe = float(np.linalg.norm(err_p))
            re = float(np.linalg.norm(self._rv))
            if pe < self.pos_tol and re < self.rot_tol:
                return IKResult(q, pe, re, it - 1, True)
            mujoco.mj_jacSite(m, d, jac[:3], jac[3:], self.site)
            dq = self._clamped_step(jac[:, self.dadr], np.concatenate([err_p, self._rv]), q)
            q = np.clip(q + dq, self.lower, self.upper)
        return IKResult(q, pe, re, it, pe < self.pos_tol and re < self.rot_tol)

    def solve_restarts(
        self,
        pos: NDArray[np.float64],
        quat: NDArray[np.float64],
        q_prev: NDArray[np.float64],
        seeds: NDArray[np.float64],
    ) -> IKResult | None:
        """The converged solution closest to q_prev (largest joint change) over a warm
        start from q_prev and restarts from each row of seeds (S, 7); None if none converge."""
        best: IKResult | None = None
        best_jump = math.inf
        for q0 in (q_prev, *seeds):
            r = self.solve(pos, quat, q0)
            if not r.converged:
                continue
            jump = float(np.abs(r.q - q_prev).max())
            if jump < best_jump:
                best, best_jump = r, jump
        return best

    def _clamped_step(
        self, j_full: NDArray[np.float64], err: NDArray[np.float64], q: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        # A joint the step would push past its limit is frozen and the step re-solved
        # with the others: plain clipping stalls (the error keeps pushing into the
        # limit) where the remaining joints could still reach the target.
        n = len(q)
        eye6 = np.eye(6)
        lam2 = self.damping**2
        free = np.ones(n, dtype=bool)
        dq = np.zeros(n)
        for _ in range(n):
            j = j_full * free
            jjt = j @ j.T + lam2 * eye6
            dq = j.T @ np.linalg.solve(jjt, err)
            if self.posture is not None:
                # nullspace pull towards the preferred posture (keeps the elbow up)
                pinv = j.T @ np.linalg.solve(jjt, eye6)
                pull = (np.eye(n) - pinv @ j) @ (self.posture_gain * (self.posture - q))
                dq += pull * free
            nxt = q + dq
            over = free & (((nxt > self.upper) & (dq > 0)) | ((nxt < self.lower) & (dq < 0)))
            if not over.any():
                break
            free &= ~over
        return dq
