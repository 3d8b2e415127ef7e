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

__all__ = ["IKResult", "IKSettings", "IKSolver", "top_down_quat"]

_EYE6 = np.eye(6)


def top_down_quat(yaw: float) -> NDArray[np.float64]:
    """w-x-y-z orientation of the tcp frame pointing down with its x axis at yaw (rad).

    The tcp frame's x axis is the fingers' closing direction, so at yaw 0 the
    fingers close along world x.
    """
    # Rz(yaw) composed with a rotation of pi about x (z down, y flipped)
    return np.array([0.0, math.cos(yaw / 2), math.sin(yaw / 2), 0.0])


@dataclass(frozen=True)
class IKSettings:
    """How the solver iterates. damping: the damped least squares' lambda (its square is
    added to J J^T). pos_tol: m, rot_tol: rad, a solve converges within both.
    max_iter: iterations per solve. posture_gain: the fraction of the way back to the
    posture (when one is given) pulled in the Jacobian's nullspace per iteration."""

    damping: float = 1e-3
    pos_tol: float = 1e-4
    rot_tol: float = 1e-3
    max_iter: int = 60
    posture_gain: float = 0.05


@dataclass(frozen=True)
class IKResult:
    """q: (7,) rad. pos_err: m. rot_err: rad. converged: both below tolerance."""

    q: NDArray[np.float64]
    pos_err: float
    rot_err: float
    iterations: int
    converged: bool


class IKSolver:
    """DLS IK of one site over a set of joints (by qpos/dof address), iterating as settings
    says; posture: joint angles (rad) the nullspace pulls towards (None: no pull).

    Each iteration runs the forward kinematics and the site's Jacobian on the
    private MjData, and solves the damped 6x6 system by one Cholesky
    factorisation that serves both the step and the posture pull's nullspace
    projection; the buffers are allocated once, here. A solve whose step stops
    moving the joints at all (it pushes only into their limits) ends there, with
    the result its remaining iterations would have repeated.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        site_id: int,
        qpos_adr: NDArray[np.int64],
        dof_adr: NDArray[np.int64],
        *,
        settings: IKSettings = IKSettings(),
        posture: NDArray[np.float64] | None = None,
    ) -> None:
        self.model = model
        self.data = mujoco.MjData(model)
        self.site = site_id
        self.qadr = np.asarray(qpos_adr)
        self.dadr = np.asarray(dof_adr)
        jids = [int(np.flatnonzero(model.jnt_qposadr == a)[0]) for a in self.qadr]
        self.lower = model.jnt_range[jids, 0].copy()
        self.upper = model.jnt_range[jids, 1].copy()
        self.settings = settings
        self.posture = posture
        n = len(self.dadr)
        self._jac = np.zeros((6, model.nv))
        # the arm's columns of the Jacobian: a view where the dofs are consecutive
        first = int(self.dadr[0]) if n else 0
        self._cols: slice | NDArray[np.int64] = (
            slice(first, first + n)
            if n and np.array_equal(self.dadr, np.arange(first, first + n))
            else self.dadr
        )
        self._qerr = np.zeros(4)
        self._qcur = np.zeros(4)
        self._qneg = np.zeros(4)
        self._err = np.zeros(6)
        self._jfree = np.zeros((6, n))
        self._chol = np.zeros((6, 6))
        self._x = np.zeros(6)
        self._rhs = np.zeros(6)
        self._damp = np.zeros((6, 6))
        types = model.jnt_type[jids]
        self._n_hinges = int(np.count_nonzero(types == mujoco.mjtJoint.mjJNT_HINGE))
        self._rotations_bounded = bool(
            np.all((types == mujoco.mjtJoint.mjJNT_HINGE) | (types == mujoco.mjtJoint.mjJNT_SLIDE))
        )

    def site_pose(self, q: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Forward kinematics: the site's position (3,) m and w-x-y-z quaternion at q."""
        d = self.data
        d.qpos[self.qadr] = q
        mujoco.mj_kinematics(self.model, d)
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, d.site_xmat[self.site])
        return d.site_xpos[self.site].copy(), quat

    def least_joint_change(
        self, q: NDArray[np.float64], quat: NDArray[np.float64], rot_tol: float
    ) -> float:
        """A lower bound (rad) on the largest joint change from q of any joint angles that
        put the site within rot_tol (rad) of orientation quat (w-x-y-z).

        A hinge turns the site by at most its own change of angle and a slide not at all,
        so the site's turn between two joint vectors is at most the sum of the hinges'
        changes: reaching an orientation d rad away from q's needs a sum of at least
        d - rot_tol, so a largest change of at least that over the number of hinges (less
        1e-9 rad for rounding). 0 where the arm has a joint of another kind.
        """
        if not self._rotations_bounded:
            return 0.0
        _, cur = self.site_pose(q)
        qneg, qerr, vel = np.zeros(4), np.zeros(4), np.zeros(3)
        mujoco.mju_negQuat(qneg, cur)
        mujoco.mju_mulQuat(qerr, np.asarray(quat, dtype=np.float64), qneg)
        mujoco.mju_quat2Vel(vel, qerr, 1.0)
        gap = math.sqrt(vel.dot(vel)) - rot_tol - 1e-9
        if gap <= 0.0:
            return 0.0
        return math.inf if self._n_hinges == 0 else gap / self._n_hinges

    def solve(
        self, pos: NDArray[np.float64], quat: NDArray[np.float64], q0: NDArray[np.float64]
    ) -> IKResult:
        """Joints that put the site at pos (m) with orientation quat (w-x-y-z), from q0."""
        m, d = self.model, self.data
        site, qadr = self.site, self.qadr
        pos = np.asarray(pos, dtype=np.float64)
        quat = np.asarray(quat, dtype=np.float64)
        q = np.clip(np.asarray(q0, dtype=np.float64), self.lower, self.upper)
        jac, err = self._jac, self._err
        jacp, jacr = jac[:3], jac[3:]
        err_p, err_r = err[:3], err[3:]
        site_xpos, site_xmat = d.site_xpos[site], d.site_xmat[site]
        qcur, qneg, qerr = self._qcur, self._qneg, self._qerr
        settings = self.settings
        pos_tol, rot_tol, max_iter = settings.pos_tol, settings.rot_tol, settings.max_iter
        np.multiply(settings.damping**2, _EYE6, out=self._damp)
        pe = re = math.inf
        it = 0
        for it in range(1, max_iter + 1):
            d.qpos[qadr] = q
            mujoco.mj_kinematics(m, d)
            mujoco.mj_comPos(m, d)
            np.subtract(pos, site_xpos, out=err_p)
            mujoco.mju_mat2Quat(qcur, site_xmat)
            mujoco.mju_negQuat(qneg, qcur)
            mujoco.mju_mulQuat(qerr, quat, qneg)
            mujoco.mju_quat2Vel(err_r, qerr, 1.0)
            # as np.linalg.norm computes them (sqrt of the dot product), bit for bit
            pe = math.sqrt(err_p.dot(err_p))
            re = math.sqrt(err_r.dot(err_r))
            if pe < pos_tol and re < rot_tol:
                return IKResult(q, pe, re, it - 1, True)
            mujoco.mj_jacSite(m, d, jacp, jacr, site)
            dq = self._clamped_step(jac[:, self._cols], err, q)
            q_next = np.clip(q + dq, self.lower, self.upper)
            if np.array_equal(q_next, q):
                # a fixed point (the step pushes only into joint limits): every further
                # iteration would repeat this one, so this is where the last one ends
                return IKResult(q_next, pe, re, max_iter, False)
            q = q_next
        return IKResult(q, pe, re, it, pe < pos_tol and re < rot_tol)

    def solve_restarts(
        self,
        pos: NDArray[np.float64],
        quat: NDArray[np.float64],
        q_prev: NDArray[np.float64],
        seeds: NDArray[np.float64],
        *,
        warm: IKResult | None = None,
    ) -> IKResult | None:
        """The converged solution closest to q_prev (largest joint change) over a warm
        start from q_prev and restarts from each row of seeds (S, 7); None if none converge.
        The first of equally close ones wins. warm: solve(pos, quat, q_prev) when the
        caller has it already (not solved again). A start equal to an earlier one (within
        the joint limits, where a solve starts) would repeat its result, so is skipped."""
        best: IKResult | None = None
        best_jump = math.inf
        starts: set[bytes] = set()
        for k, q0 in enumerate((q_prev, *seeds)):
            start = np.clip(np.asarray(q0, dtype=np.float64), self.lower, self.upper).tobytes()
            if start in starts:
                continue
            starts.add(start)
            r = warm if k == 0 and warm is not None else self.solve(pos, quat, q0)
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
        # J: the free joints' columns, A = J J^T + damping^2 I, p: the posture pull on
        # the free joints. The step J^T A^-1 err plus p projected on J's nullspace,
        # p - J^T A^-1 J p, is J^T A^-1 (err - J p) + p: one factorisation, one solve.
        damp = self._damp
        chol, x, rhs = self._chol, self._x, self._rhs
        upper, lower = self.upper, self.lower
        gain = self.settings.posture_gain
        pull = None if self.posture is None else gain * (self.posture - q)
        free: NDArray[np.bool_] | None = None  # None: every joint free
        j = j_full
        dq = np.zeros(len(q))
        for _ in range(len(q)):
            np.matmul(j, j.T, out=chol)
            chol += damp
            mujoco.mju_cholFactor(chol, 0.0)
            if pull is None:
                mujoco.mju_cholSolve(x, chol, err)
                dq = j.T @ x
            else:
                np.subtract(err, j @ pull, out=rhs)
                mujoco.mju_cholSolve(x, chol, rhs)
                dq = j.T @ x
                dq += pull
            nxt = q + dq
            # q is within its limits, so only a step towards a limit can pass it
            over = (nxt > upper) | (nxt < lower)
            if free is not None:
                over &= free
            if not np.count_nonzero(over):
                break
            free = ~over if free is None else free & ~over
            j = np.multiply(j_full, free, out=self._jfree)
            if pull is not None:
                pull = pull * free
        return dq
