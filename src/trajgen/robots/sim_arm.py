"""A simulated arm on any mounted RobotModel: IK, joint position control, a squeezing gripper.

Control: each pose is solved by IK (warm-started from the previous pose) and
the arm's joint-position targets move linearly to it over CONTROL_PERIOD
(50 ms), interpolated every physics step with a velocity feed-forward
(ctrl = q_ref + (kv/kp) * dq_ref, the servos' damping-to-stiffness ratio). So 100 poses take 5 s:
a 30 cm move in 100 poses runs at 6 cm/s; fewer poses move faster. After the
last pose the target is held until the arm settles (joint speeds below
0.01 rad/s and the controlled point within 1 mm), at most SETTLE_TIMEOUT.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from trajgen.angles import wrap
from trajgen.robots.base import (
    ExecutionResult,
    GripperSpec,
    GripperState,
    Pose,
    RobotInfo,
    RobotState,
)
from trajgen.robots.catalog import RobotEntry, sim_entry
from trajgen.robots.ik import IKResult, IKSolver, top_down_quat
from trajgen.sim.world import CONTROL_TICK_STEPS, World
from trajgen.trajectory import Refusal, TrajectoryError, WorkspaceLimits, validate_trajectory

__all__ = [
    "CONTROL_PERIOD",
    "GRIPPER_RAMP",
    "IK_POS_TOL",
    "IK_ROT_TOL",
    "MAX_JOINT_JUMP",
    "MAX_JOINT_SPEED",
    "SETTLE_TIMEOUT",
    "SimArm",
]

CONTROL_PERIOD = 0.05
"""s per pose of a trajectory (100 poses = 5 s)."""
SETTLE_TIMEOUT = 1.0
"""s, the longest the last pose is held waiting for the arm to settle."""
GRIPPER_RAMP = 0.5
"""s over which the finger command moves from open to closed (or back)."""
GRIPPER_TIMEOUT = 1.0
"""s, the longest a gripper command waits (after its ramp) for the fingers to stop."""
IK_POS_TOL = 1e-3
"""m: a pose the IK cannot reach this closely is unreachable."""
IK_ROT_TOL = 1e-2
"""rad: the orientation tolerance of the same test."""
_HOLDING_WIDTH = 0.005  # m
MAX_JOINT_JUMP = 0.5
"""rad, the largest change of any arm joint between the IK solutions of consecutive
poses; a larger one means the arm would swing into another configuration between them."""
MAX_JOINT_SPEED = 2.0
"""rad/s, the fastest any arm joint is driven (the Panda's limits are 2.1-2.6 rad/s): a
pose whose joint change needs longer than CONTROL_PERIOD at this speed gets longer."""
_N_SEEDS = 24  # IK restarts where the warm start fails or jumps


class SimArm:
    """The Robot protocol on the arm a World mounts. Installs its controller as a step
    callback.

    entry: the catalogue entry of the robot, whose model the world mounts (default: the
    first entry that mounts it, trajgen.robots.catalog.sim_entry); its facts (name,
    gripper, workspace, start pose, wrist turn) are what this robot states. limits: the
    workspace poses are validated against (default: the entry's measured one).
    """

    def __init__(
        self,
        world: World,
        entry: RobotEntry | None = None,
        *,
        limits: WorkspaceLimits | None = None,
        control_period: float = CONTROL_PERIOD,
        settle_timeout: float = SETTLE_TIMEOUT,
    ) -> None:
        rm = world.built.robot
        self.entry = sim_entry(rm.name) if entry is None else entry
        if self.entry.model != rm.name:
            raise ValueError(
                f"robot {self.entry.name!r} mounts the model {self.entry.model!r}, but the "
                f"world mounts {rm.name!r}"
            )
        self.world = world
        self.limits = self.entry.limits if limits is None else limits
        self.control_period = control_period
        self.settle_timeout = settle_timeout
        self._rm = rm
        self._home_q = np.array(rm.home_qpos, dtype=np.float64)
        self.ik = IKSolver(
            world.model, world.tcp_site, world.arm_qpos_adr, world.arm_dof_adr, posture=self._home_q
        )
        self._start = np.array(self.entry.start_pose, dtype=np.float64)
        self._feedforward = rm.servo_kv_over_kp
        self._dt = float(world.model.opt.timestep)
        # fixed restart seeds (not from the episode's generator: planning is deterministic)
        seed_rng = np.random.default_rng(0)
        self._seeds = np.vstack(
            [
                self._home_q,
                seed_rng.uniform(self.ik.lower, self.ik.upper, (_N_SEEDS, len(self._home_q))),
            ]
        )
        self._reset_controller()
        world.add_step_callback(self._control)
        world.add_reset_callback(lambda _w: self._reset_controller())

    # --- controller (runs before every physics step) ---------------------------
    def _reset_controller(self) -> None:
        d = self.world.data
        q = d.qpos[self.world.arm_qpos_adr].copy()
        self._q_from = q
        self._q_to = q.copy()
        self._t0 = float(d.time)
        self._t1 = float(d.time)
        self._span = 0.0
        self._q_diff = np.zeros_like(q)
        self._q_feed = np.zeros_like(q)
        g = float(d.ctrl[self.world.gripper_act])
        self._g_from = g
        self._g_to = g
        self._g_t0 = float(d.time)
        self._yaw_offset = 0.0
        self._last_cmd_yaw = float(self._start[3])
        self._commanded = self._start.copy()

    def _control(self, world: World) -> None:
        d = world.data
        t = float(d.time)
        if t < self._t1:
            a = (t - self._t0) / self._span
            d.ctrl[world.arm_act] = self._q_from + a * self._q_diff + self._q_feed
        else:
            d.ctrl[world.arm_act] = self._q_to
        if self._g_to != self._g_from:
            a = min(1.0, (t - self._g_t0) / GRIPPER_RAMP)
            d.ctrl[world.gripper_act] = self._g_from + a * (self._g_to - self._g_from)
        else:
            d.ctrl[world.gripper_act] = self._g_to

    def _move_joints(self, q: NDArray[np.float64], duration: float) -> None:
        t = float(self.world.data.time)
        self._q_from = self._q_to.copy()
        self._q_to = q.copy()
        self._t0 = t
        self._t1 = t + duration
        # what _control interpolates with, the same at every step of the move
        self._span = self._t1 - self._t0
        self._q_diff = self._q_to - self._q_from
        self._q_feed = self._feedforward * (self._q_diff / self._span)
        self.world.step(max(1, round(duration / self._dt)))

    # --- Robot protocol --------------------------------------------------------
    @property
    def info(self) -> RobotInfo:
        """Which arm and gripper this is, in simulation."""
        return self.entry.info

    @property
    def gripper(self) -> GripperSpec:
        """The gripper's dimensions."""
        return self.entry.hand

    @property
    def start_pose(self) -> Pose:
        """Where home() puts the controlled point."""
        return Pose(*self.entry.start_pose)

    def state(self) -> RobotState:
        """The controlled point, gripper and arm joints (rad) now."""
        q = self.world.data.qpos[self.world.arm_qpos_adr]
        return RobotState(self.ee_pose(), self.gripper_state(), tuple(float(v) for v in q))

    def check(self, poses: object) -> NDArray[np.float64]:
        """Validate and solve IK for poses, moving nothing; the validated (N, 4) poses."""
        return self.plan(poses)[0]

    def plan(self, poses: object) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Validate poses and solve IK for all of them, moving nothing.

        Returns the validated (N, 4) poses and (N, n_joints) joint targets. Raises
        TrajectoryError naming the first pose that is invalid or unreachable.
        """
        start = self.world.tcp_pose()
        arr = validate_trajectory(poses, self.limits, start=[float(v) for v in start[:3]])
        q_now = self._q_to.copy()
        # the two-finger gripper is symmetric: yaw and yaw + pi are the same grasp;
        # start from whichever keeps the wrist closer to where it is
        solved = self._solve_first(arr[0], q_now)
        best: tuple[float, float, NDArray[np.float64]] | None = None
        errs = (math.inf, math.inf)
        for offset, r in solved:
            if r is None:
                continue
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
                    # the wrist ran out of turn and would have to unwind
                    raise self._wrist_limit(i, arr[i])
                raise self._jump(i, arr[i], jump)
            qs[i] = r.q
        self._plan_offset = offset
        return arr, qs

    def _solve_first(
        self, pose: NDArray[np.float64], q_now: NDArray[np.float64]
    ) -> tuple[tuple[float, IKResult | None], tuple[float, IKResult | None]]:
        """The first pose solved (_solve_next from q_now) at its yaw and at yaw + pi, as
        (offset rad, result); None for an offset skipped because no solution there could
        change the arm's joints as little as the other offset's solution does.

        The offset whose orientation is nearer the wrist's now is solved first; the
        other's least possible joint change (IKSolver.least_joint_change) then decides
        whether it could beat that (or tie with it) at all.
        """
        offsets = (0.0, math.pi)
        tol = max(IK_ROT_TOL, self.ik.settings.rot_tol)
        floors = [
            self.ik.least_joint_change(q_now, top_down_quat(pose[3] + o), tol) for o in offsets
        ]
        results: list[IKResult | None] = [None, None]
        for k in sorted(range(2), key=lambda k: floors[k]):
            done = [r for r in results if r is not None and r.converged]
            if any(float(np.abs(r.q - q_now).max()) < floors[k] for r in done):
                continue
            results[k] = self._solve_next(pose[:3], pose[3] + offsets[k], q_now)
        return (offsets[0], results[0]), (offsets[1], results[1])

    def _solve_next(
        self, pos: NDArray[np.float64], yaw: float, q_prev: NDArray[np.float64]
    ) -> IKResult:
        """Warm-started IK; where that fails or swings a joint by more than
        MAX_JOINT_JUMP, restarts from the fixed seeds and keeps the closest solution."""
        quat = top_down_quat(yaw)
        r = self.ik.solve(pos, quat, q_prev)
        ok = r.pos_err < IK_POS_TOL and r.rot_err < IK_ROT_TOL
        if ok and float(np.abs(r.q - q_prev).max()) <= MAX_JOINT_JUMP:
            # reached within the robot's tolerance, though maybe not the solver's tighter one
            return IKResult(r.q, r.pos_err, r.rot_err, r.iterations, True)
        alt = self.ik.solve_restarts(pos, quat, q_prev, self._seeds, warm=r)
        if alt is not None and (
            not ok or np.abs(alt.q - q_prev).max() < np.abs(r.q - q_prev).max()
        ):
            return alt
        return IKResult(r.q, r.pos_err, r.rot_err, r.iterations, ok)

    def _jump(self, i: int, pose: NDArray[np.float64], jump: float) -> TrajectoryError:
        x, y, z, yaw = (float(v) for v in pose)
        return TrajectoryError(
            Refusal(
                f"pose {i} [{x:.3f}, {y:.3f}, {z:.3f}, {yaw:.3f}] is reachable only with the arm "
                f"in another configuration than {f'at pose {i - 1}' if i else 'now'}",
                limit=f" (a joint would swing {math.degrees(jump):.0f} deg between them); reach "
                "it along another path, e.g. from higher up or from further from the base",
                vague="; reach it along another path",
            ),
            index=i,
        )

    def _unreachable(
        self, i: int, pose: NDArray[np.float64], pos_err: float, rot_err: float
    ) -> TrajectoryError:
        x, y, z, yaw = (float(v) for v in pose)
        if pos_err < IK_POS_TOL:
            # the position is reached; only the yaw is not
            return self._wrist_limit(i, pose, rot_err)
        return TrajectoryError(
            Refusal(
                f"pose {i} [{x:.3f}, {y:.3f}, {z:.3f}, {yaw:.3f}] is out of the arm's reach with "
                f"the gripper pointing down (closest {pos_err * 1000:.0f} mm away)",
                limit=f"; the base is at the origin. The workspace: {self.limits.describe()}",
            ),
            index=i,
        )

    def _wrist_limit(
        self, i: int, pose: NDArray[np.float64], rot_err: float | None = None
    ) -> TrajectoryError:
        x, y, z, yaw = (float(v) for v in pose)
        off = "" if rot_err is None else f" (yaw off by {math.degrees(rot_err):.0f} deg)"
        return TrajectoryError(
            Refusal(
                f"pose {i} [{x:.3f}, {y:.3f}, {z:.3f}, {yaw:.3f}] needs the wrist to turn past "
                f"its joint limit{off}",
                limit=f": the gripper can turn only about {self.entry.wrist_turn_deg:.0f} deg "
                "in one go; open, turn back and regrasp",
            ),
            index=i,
        )

    def execute(self, poses: Sequence[Sequence[float]] | NDArray[np.float64]) -> ExecutionResult:
        """Follow poses [x, y, z, yaw] (m, rad), CONTROL_PERIOD each, then settle.

        Everything is validated and solved before the arm moves; TrajectoryError
        names the first bad pose.
        """
        arr, qs = self.plan(poses)
        w = self.world
        t_start = w.time
        prev = self._q_to.copy()
        for q, pose in zip(qs, arr, strict=True):
            # a large joint change takes longer than one period (MAX_JOINT_SPEED)
            step = float(np.abs(q - prev).max())
            self._commanded = pose[:4].copy()
            self._move_joints(q, max(self.control_period, step / MAX_JOINT_SPEED))
            prev = q
        settled = self._settle(arr[-1, :3])
        self._yaw_offset = self._plan_offset
        self._last_cmd_yaw = float(arr[-1, 3])
        final = self.ee_pose()
        err = float(np.linalg.norm(np.array(final.to_list()[:3]) - arr[-1, :3]))
        return ExecutionResult(len(arr), w.time - t_start, final, err, settled)

    def _settle(self, target: NDArray[np.float64] | None) -> bool:
        w = self.world
        t_end = w.time + self.settle_timeout
        while w.time < t_end - 1e-9:
            w.step(CONTROL_TICK_STEPS)
            slow = float(np.abs(w.data.qvel[w.arm_dof_adr]).max()) < 0.01
            near = target is None or float(np.linalg.norm(w.tcp_pose()[:3] - target)) < 1e-3
            if slow and near:
                return True
        return False

    def _gripper_to(self, ctrl: float) -> GripperState:
        w = self.world
        self._g_from = float(w.data.ctrl[w.gripper_act])
        self._g_to = ctrl
        self._g_t0 = w.time
        w.step_for(GRIPPER_RAMP)
        t_end = w.time + GRIPPER_TIMEOUT
        prev = w.gripper_width()
        while w.time < t_end - 1e-9:
            w.step(CONTROL_TICK_STEPS)
            width = w.gripper_width()
            if abs(width - prev) < 2e-5:
                break
            prev = width
        return self.gripper_state()

    def hold(self) -> None:
        """Stop following the current motion: the arm's target becomes the joints it has
        now, so it stays where it is (the gripper keeps its command)."""
        d = self.world.data
        q = d.qpos[self.world.arm_qpos_adr].copy()
        self._q_from = q
        self._q_to = q.copy()
        self._t0 = self._t1 = float(d.time)
        self._commanded = np.array(self.ee_pose().to_list(), dtype=np.float64)

    def open_gripper(self) -> GripperState:
        """Open the fingers fully (ramped over GRIPPER_RAMP)."""
        return self._gripper_to(self._rm.gripper_ctrl_open)

    def close_gripper(self) -> GripperState:
        """Close (ramped over GRIPPER_RAMP) until the fingers stop; the squeeze is kept."""
        return self._gripper_to(self._rm.gripper_ctrl_closed)

    def commanded_pose(self) -> NDArray[np.float64]:
        """(4,) [x, y, z, yaw] (m, rad) the arm is being driven to now: the trajectory's
        pose being followed, the start pose after home() or a reset, the pose held after
        hold()."""
        return self._commanded.copy()

    def gripper_state(self) -> GripperState:
        """Commanded state and width now."""
        w = self.world
        closed = w.gripper_commanded_closed()
        width = w.gripper_width()
        return GripperState(closed, width, closed and width > _HOLDING_WIDTH)

    def ee_pose(self) -> Pose:
        """The controlled point; yaw reported in the sense last commanded (mod the
        gripper's pi symmetry)."""
        x, y, z, yaw = (float(v) for v in self.world.tcp_pose())
        yaw = wrap(yaw - self._yaw_offset)
        # report +pi rather than -pi when the command was near +pi
        if yaw < -math.pi + 1e-6 and self._last_cmd_yaw > 0:
            yaw = math.pi
        return Pose(x, y, z, yaw)

    def home(self) -> None:
        """Move in joint space to the start pose (at most 1 rad/s per joint), then settle."""
        q_now = self._q_to.copy()
        dist = float(np.abs(self._home_q - q_now).max())
        self._commanded = self._start.copy()
        self._move_joints(self._home_q, max(0.5, dist / 1.0))
        self._settle(self._start[:3])
        self._yaw_offset = 0.0
        self._last_cmd_yaw = float(self._start[3])
