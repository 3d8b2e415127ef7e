"""A real Franka arm (Panda or FR3 with the Franka Hand) through franky-control.

The same dense top-down poses as the simulated Panda: each execute() is one Cartesian
waypoint motion through all poses, passing every waypoint at a velocity along the path
(PASS_THROUGH_SPEED, m/s) with every speed clamped to SPEED_MARGIN of the robot's limits
scaled by its dynamics factor. Poses are validated before anything moves, as in
simulation.

Frames: trajgen's world has the base at the origin facing +y (x right, y away from the
robot, z up, the table top at z = 0); franky's base frame faces +x. A point (x, y, z) of
trajgen is (y, -x, z) in franky's frame, and trajgen's yaw (the fingers close along
(cos yaw, sin yaw) at yaw 0: along x) equals the yaw of franky's end-effector x axis,
because the Franka Hand closes along its end-effector y axis. The controlled point is the
simulated Panda's: between the fingertip pads, PANDA_TCP_IN_HAND (m) below the flange.
What the robot states about itself (name, gripper, workspace, start pose, wrist turn) is
its entry "franky" of trajgen.robots.catalog.

franky is imported only when a robot is built: trajgen.robots imports without it.
"""

from __future__ import annotations

import contextlib
import dataclasses
import importlib
import ipaddress
import math
import threading
import time
from collections.abc import Sequence
from types import ModuleType
from typing import Any

import numpy as np
from numpy.typing import NDArray

from trajgen.angles import wrap
from trajgen.errors import ModelCodeError, UsageError
from trajgen.robots.base import (
    ExecutionResult,
    GripperSpec,
    GripperState,
    Pose,
    RobotInfo,
    RobotState,
)
from trajgen.robots.catalog import FRANKY_INSTALL, RobotEntry, robot_entry
from trajgen.sim.robot_models import PANDA, PANDA_TCP_IN_HAND
from trajgen.trajectory import Refusal, TrajectoryError, WorkspaceLimits, validate_trajectory

__all__ = [
    "CONNECT_TIMEOUT",
    "DEFAULT_DYNAMICS_FACTOR",
    "FRANKY_INSTALL",
    "GRASP_FORCE",
    "PASS_THROUGH_SPEED",
    "SPEED_MARGIN",
    "START_JOINTS",
    "FrankyRobot",
    "FrankySetupError",
    "RobotMotionError",
    "connect_franky",
    "from_base",
    "to_base",
]

START_JOINTS = PANDA.home_qpos
"""rad, the 7 joints of the start pose: the controlled point at the entry's start_pose (the
simulated Panda's joints there; the Panda's and FR3's kinematics are the same)."""
DEFAULT_DYNAMICS_FACTOR = 0.25
"""franky's relative dynamics factor: velocity, acceleration and jerk limits scaled to 25%."""
PASS_THROUGH_SPEED = 0.10
"""m/s at which the controlled point passes a waypoint (along the path)."""
PASS_THROUGH_TURN = 0.5
"""rad/s at which the gripper turns about the vertical between waypoints that only turn."""
SPEED_MARGIN = 0.8
"""Every waypoint speed is at most this fraction of the robot's scaled limits (at 100% the
planner fails, e.g. "Motion planner failed with error code -100")."""
CONNECT_TIMEOUT = 10.0
"""s, the longest connect_franky waits: franky blocks forever on a robot another client uses."""
GRASP_FORCE = 40.0
"""N, the squeeze of close_gripper."""
GRIPPER_SPEED = 0.05
"""m/s, finger speed of open and close (the Franka Hand's limit in franky-sim)."""
SETTLE_TIMEOUT = 1.5
"""s of robot time, the longest a finished motion waits for the arm to come to rest."""
_SETTLE_WALL_BOUND = 30.0  # s of wall time, whatever the robot's clock says
_HOLDING_WIDTH = 0.005  # m, as the simulated Panda
_WRIST_LIMIT = 2.8973  # rad, the Panda's joint 7 (the FR3's is wider)
_WRIST_MARGIN = 0.1  # rad, the wrist estimate's allowance
_TCP_IN_FLANGE = PANDA_TCP_IN_HAND  # m
_HAND_YAW = -math.pi / 4  # rad, the Franka Hand on the flange


class FrankySetupError(UsageError, RuntimeError):
    """franky is not installed, or no robot answers at the host; one line naming the fix."""


class RobotMotionError(ModelCodeError, RuntimeError):
    """A motion that started and stopped short; the robot recovered and holds where it is.

    The message (for the model) says why and where the gripper stopped.
    """


def to_base(x: float, y: float, z: float) -> tuple[float, float, float]:
    """trajgen's world point (m) in franky's base frame (m)."""
    return (y, -x, z)


def from_base(bx: float, by: float, bz: float) -> tuple[float, float, float]:
    """franky's base-frame point (m) in trajgen's world (m)."""
    return (-by, bx, bz)


def _import_franky() -> ModuleType:
    try:
        return importlib.import_module("franky")
    except ImportError:
        raise FrankySetupError(
            f"a real Franka needs franky-control, which is not installed: {FRANKY_INSTALL}"
        ) from None


def _is_loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def _connect(
    fr: ModuleType, host: str, timeout: float, dynamics_factor: float, realtime: bool
) -> tuple[Any, Any]:
    """franky's Robot and Gripper at host, or FrankySetupError within timeout s."""
    done = threading.Event()
    abandoned = threading.Event()
    out: dict[str, Any] = {}

    def run() -> None:
        try:
            rt = fr.RealtimeConfig.Enforce if realtime else fr.RealtimeConfig.Ignore
            robot = fr.Robot(host, relative_dynamics_factor=dynamics_factor, realtime_config=rt)
            gripper = fr.Gripper(host)
            if abandoned.is_set():
                return  # too late: let go of the connection at once
            out["robot"], out["gripper"] = robot, gripper
        except Exception as exc:  # franky's errors carry the reason; reported below
            out["error"] = exc
        finally:
            done.set()

    threading.Thread(target=run, name=f"franky-connect-{host}", daemon=True).start()
    if not done.wait(timeout):
        abandoned.set()
        raise FrankySetupError(
            f"no answer from a Franka at {host} within {timeout:g} s: it is unreachable, or "
            "another client is connected (a robot takes one client at a time); start the "
            "robot's FCI in Desk, or for simulation `franky-sim -s mujoco`"
        )
    if "error" in out:
        reason = str(out["error"]).replace("libfranka: ", "").splitlines()[0]
        raise FrankySetupError(
            f"no Franka at {host} ({reason}): start the robot's FCI in Desk, or for "
            "simulation `franky-sim -s mujoco`"
        )
    return out["robot"], out["gripper"]


def connect_franky(
    host: str,
    entry: RobotEntry | None = None,
    *,
    dynamics_factor: float = DEFAULT_DYNAMICS_FACTOR,
    connect_timeout: float = CONNECT_TIMEOUT,
    realtime: bool | None = None,
    limits: WorkspaceLimits | None = None,
) -> FrankyRobot:
    """Connect to the Franka (or franky-sim) at host and return it as a Robot.

    host: the robot's FCI address (franky-sim prints its own, e.g. 127.0.0.1). entry:
    its catalogue entry (default: "franky"). limits: the workspace (default: the entry's;
    unlike in simulation its reach band is enforced: without the arm's planner in the loop
    a pose nearer or further is refused before anything moves). dynamics_factor: franky's
    relative dynamics factor in (0, 1]. connect_timeout: s. realtime: enforce a real-time
    kernel (None: only for hosts that are not loopback, where franky-sim runs). The arm is
    not moved; call home() for the start pose.
    Raises FrankySetupError (one line) without franky installed or without a robot at
    host. Close the robot (or use it as a context manager): the robot takes one client.
    """
    return FrankyRobot(
        host,
        entry,
        dynamics_factor=dynamics_factor,
        connect_timeout=connect_timeout,
        realtime=realtime,
        limits=limits,
    )


def _quat_xyzw(yaw: float) -> list[float]:
    """franky's [x, y, z, w] of the pointing-down end effector whose x axis is at yaw."""
    return [math.cos(yaw / 2), math.sin(yaw / 2), 0.0, 0.0]


class FrankyRobot:
    """The Robot protocol on a Franka through franky-control (see the module docstring).

    host, entry, dynamics_factor, connect_timeout, realtime, limits: as connect_franky.
    pass_through_speed: m/s along the path at each waypoint. speed_margin: the fraction of
    the robot's scaled velocity limits every waypoint speed is clamped to; above 1 the
    robot's planner refuses the motion, which execute() reports (RobotMotionError) after
    recovering.
    """

    def __init__(
        self,
        host: str,
        entry: RobotEntry | None = None,
        *,
        dynamics_factor: float = DEFAULT_DYNAMICS_FACTOR,
        connect_timeout: float = CONNECT_TIMEOUT,
        realtime: bool | None = None,
        limits: WorkspaceLimits | None = None,
        pass_through_speed: float = PASS_THROUGH_SPEED,
        speed_margin: float = SPEED_MARGIN,
    ) -> None:
        if speed_margin <= 0.0:
            raise ValueError(f"speed_margin must be > 0; got {speed_margin}")
        if not 0.0 < dynamics_factor <= 1.0:
            raise ValueError(f"dynamics_factor must be in (0, 1]; got {dynamics_factor}")
        if pass_through_speed <= 0.0:
            raise ValueError(f"pass_through_speed must be > 0 m/s; got {pass_through_speed}")
        self._fr = _import_franky()
        self.host = host
        self.entry = robot_entry("franky") if entry is None else entry
        self.limits = self.entry.limits if limits is None else limits
        self.dynamics_factor = dynamics_factor
        self.pass_through_speed = pass_through_speed
        self.speed_margin = speed_margin
        rt = not _is_loopback(host) if realtime is None else realtime
        self._robot, self._hand = _connect(self._fr, host, connect_timeout, dynamics_factor, rt)
        fr = self._fr
        flange_tcp = fr.Affine(
            [0.0, 0.0, _TCP_IN_FLANGE], [0.0, 0.0, math.sin(_HAND_YAW / 2), math.cos(_HAND_YAW / 2)]
        )
        # the controlled point in the end-effector frame configured on the robot (F_T_EE)
        self._ee_tcp = self._robot.state.F_T_EE.inverse * flange_tcp
        self._gripper = dataclasses.replace(
            self.entry.hand, max_opening=float(self._hand.max_width)
        )
        self._closed = False
        self._yaw_offset = 0.0  # 0 or pi: the half turn the last motion used (two fingers)

    # --- connection ------------------------------------------------------------
    def close(self) -> None:
        """Let go of the robot (it takes one client at a time). Idempotent."""
        if self._robot is not None:
            with contextlib.suppress(self._fr.Exception, RuntimeError):  # a lost connection
                self._robot.stop()
        self._robot = None
        self._hand = None

    def __enter__(self) -> FrankyRobot:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()

    @property
    def franky_robot(self) -> Any:
        """franky's Robot, for what the protocol does not cover (e.g. collision thresholds)."""
        if self._robot is None:
            raise RuntimeError(f"the connection to the Franka at {self.host} is closed")
        return self._robot

    # --- Robot protocol --------------------------------------------------------
    @property
    def info(self) -> RobotInfo:
        """A Franka arm with the Franka Hand, over the network."""
        return self.entry.info

    @property
    def gripper(self) -> GripperSpec:
        """The Franka Hand's dimensions (max opening as the hand reports it)."""
        return self._gripper

    @property
    def start_pose(self) -> Pose:
        """Where home() puts the controlled point."""
        return Pose(*self.entry.start_pose)

    def state(self) -> RobotState:
        """The controlled point, gripper and 7 joints (rad) now."""
        q = self.franky_robot.current_joint_positions
        return RobotState(self.ee_pose(), self.gripper_state(), tuple(float(v) for v in q))

    def _tcp(self) -> tuple[NDArray[np.float64], float]:
        """The controlled point in franky's base frame (m) and the end effector's yaw (rad)."""
        pose = self.franky_robot.current_pose.end_effector_pose * self._ee_tcp
        m = np.asarray(pose.matrix, dtype=np.float64)
        return m[:3, 3].copy(), math.atan2(float(m[1, 0]), float(m[0, 0]))

    def ee_pose(self) -> Pose:
        """The controlled point; yaw in the sense last commanded (mod the gripper's pi symmetry)."""
        p, yaw = self._tcp()
        return Pose(*from_base(*(float(v) for v in p)), wrap(yaw - self._yaw_offset))

    def check(self, poses: object) -> NDArray[np.float64]:
        """Validate poses [x, y, z, yaw] (m, rad), moving nothing; the validated (N, 4) array.

        The box, step and count limits of validate_trajectory, the reach band (enforced
        here) and the wrist's turn (joint 7's limit, estimated from the yaw and the
        direction from the base). Raises TrajectoryError naming the first bad pose.
        """
        return self._plan(poses)[0]

    def _plan(self, poses: object) -> tuple[NDArray[np.float64], NDArray[np.float64], float]:
        """Validated poses, the end effector's unwrapped yaws (rad) and the half turn used."""
        p_now, yaw_now = self._tcp()
        here = from_base(*(float(v) for v in p_now))
        arr = validate_trajectory(poses, self.limits, start=here)
        dist = np.hypot(arr[:, 0], arr[:, 1])
        far = np.flatnonzero(
            (dist < self.limits.reach_min - 1e-9) | (dist > self.limits.reach_max + 1e-9)
        )
        if far.size:
            i = int(far[0])
            x, y, z, yaw = (float(v) for v in arr[i])
            raise TrajectoryError(
                Refusal(
                    f"pose {i} [{x:.3f}, {y:.3f}, {z:.3f}, {yaw:.3f}] is {dist[i]:.3f} m from "
                    "the base horizontally, outside the arm's reach",
                    limit=f": keep between {self.limits.reach_min:.3f} and "
                    f"{self.limits.reach_max:.3f} m (the base is at the origin). The workspace: "
                    f"{self.limits.describe()}",
                ),
                index=i,
            )
        # joint 7 ~ its value now + the change of direction from the base - the change of
        # yaw (joint 1 turns the arm towards the pose, joint 7 turns the hand back)
        q7_now = float(self.franky_robot.current_joint_positions[6])
        az = np.unwrap(np.arctan2(arr[:, 0], arr[:, 1]) * -1.0)  # franky's azimuth
        az_now = math.atan2(float(p_now[1]), float(p_now[0]))
        steps = np.array([wrap(float(d)) for d in np.diff(arr[:, 3])])
        best: tuple[float, float, NDArray[np.float64], NDArray[np.float64]] | None = None
        for offset in (0.0, math.pi):
            first = yaw_now + wrap(float(arr[0, 3]) + offset - yaw_now)
            yaws = first + np.concatenate([[0.0], np.cumsum(steps)])
            q7 = q7_now + (az - az[0] + wrap(float(az[0]) - az_now)) - (yaws - yaw_now)
            cost = abs(float(q7[0]) - q7_now) + (
                0.0 if float(np.abs(q7).max()) <= _WRIST_LIMIT - _WRIST_MARGIN else 10.0
            )
            if best is None or cost < best[0]:
                best = (cost, offset, yaws, q7)
        assert best is not None
        _, offset, yaws, q7 = best
        over = np.flatnonzero(np.abs(q7) > _WRIST_LIMIT - _WRIST_MARGIN)
        if over.size:
            i = int(over[0])
            x, y, z, yaw = (float(v) for v in arr[i])
            raise TrajectoryError(
                Refusal(
                    f"pose {i} [{x:.3f}, {y:.3f}, {z:.3f}, {yaw:.3f}] needs the wrist to turn "
                    "past its joint limit",
                    limit=f": the gripper can turn only about {self.entry.wrist_turn_deg:.0f} "
                    "deg in one go; open, turn back and regrasp",
                ),
                index=i,
            )
        return arr, yaws, offset

    def _waypoints(self, arr: NDArray[np.float64], yaws: NDArray[np.float64]) -> list[Any]:
        """One franky waypoint per pose, passed at a velocity along the path (clamped)."""
        fr = self._fr
        robot = self.franky_robot
        p_now, yaw_now = self._tcp()
        pts = np.array([to_base(*(float(v) for v in row[:3])) for row in arr])
        allp = np.vstack([p_now, pts])
        ally = np.concatenate([[yaw_now], yaws])
        seg = np.linalg.norm(np.diff(allp, axis=0), axis=1)
        turn = np.abs(np.diff(ally))
        factor = float(robot.relative_dynamics_factor.velocity)
        v_max = self.speed_margin * float(robot.translation_velocity_limit.get()) * factor
        w_max = self.speed_margin * float(robot.rotation_velocity_limit.get()) * factor
        v = min(self.pass_through_speed, v_max)
        w = min(PASS_THROUGH_TURN, w_max)
        dt = np.maximum(np.maximum(seg / v, turn / w), 1e-3)  # s per segment
        out = []
        n = len(pts)
        for i in range(n):
            lin = np.zeros(3)
            ang = 0.0
            if i < n - 1:
                span = dt[i] + dt[i + 1]
                lin = (allp[i + 2] - allp[i]) / span
                ang = float(ally[i + 2] - ally[i]) / span
                speed = float(np.linalg.norm(lin))
                if speed > v_max:
                    lin *= v_max / speed
                ang = max(-w_max, min(w_max, ang))
            state = fr.CartesianState(
                fr.RobotPose(fr.Affine(pts[i], _quat_xyzw(float(yaws[i])))),
                fr.RobotVelocity(fr.Twist(lin, np.array([0.0, 0.0, ang]))),
            )
            out.append(fr.CartesianWaypoint(state))
        return out

    def execute(self, poses: Sequence[Sequence[float]] | NDArray[np.float64]) -> ExecutionResult:
        """Follow poses [x, y, z, yaw] (m, rad) in one waypoint motion, then settle.

        Everything is validated first (TrajectoryError, nothing moves). A motion that
        fails on the robot is recovered from and raises RobotMotionError with the reason.
        """
        arr, yaws, offset = self._plan(poses)
        fr = self._fr
        motion = fr.CartesianWaypointMotion(self._waypoints(arr, yaws), ee_frame=self._ee_tcp)
        t0 = self._robot_time()
        self._move(motion, "following the trajectory")
        self._yaw_offset = offset
        target = np.array(to_base(*(float(v) for v in arr[-1, :3])))
        target_yaw = float(yaws[-1])

        def error() -> NDArray[np.float64]:
            # m, and the yaw at 0.1 m/rad: settled within 1 mm and 0.01 rad
            p, yaw = self._tcp()
            return np.append(p - target, 0.1 * wrap(yaw - target_yaw))

        settled = self._settle(error, 1e-3)
        final = self.ee_pose()
        err = float(np.linalg.norm(np.array(final.to_list()[:3]) - arr[-1, :3]))
        return ExecutionResult(len(arr), self._robot_time() - t0, final, err, settled)

    def _move(self, motion: Any, doing: str) -> None:
        robot = self.franky_robot
        try:
            robot.move(motion)
        except (self._fr.Exception, RuntimeError) as exc:  # the planner raises RuntimeError
            reason = str(exc).replace("libfranka: ", "").splitlines()[0]
            recovered = robot.recover_from_errors()
            p = self.ee_pose()
            raise RobotMotionError(
                f"the arm stopped while {doing}: {reason}; "
                f"{'it recovered and' if recovered else 'it could not recover and'} holds at "
                f"[{p.x:.3f}, {p.y:.3f}, {p.z:.3f}, {p.yaw:.3f}]"
            ) from None

    def _robot_time(self) -> float:
        """s on the robot's clock (franky-sim's runs slower than the wall's when loaded)."""
        return float(self.franky_robot.state.time.to_sec())

    def _settle(self, error: Any, tol: float) -> bool:
        """Wait (at most SETTLE_TIMEOUT of robot time) until every value of error() is
        within tol and still: changed by less than tol / 10 over 20 ms of robot time (the
        reported joint velocities are not used: franky-sim reports joint 7 moving at rest).
        """
        t_end = self._robot_time() + SETTLE_TIMEOUT
        wall_end = time.monotonic() + _SETTLE_WALL_BOUND
        prev = np.asarray(error(), dtype=np.float64)
        t_prev = self._robot_time()
        while t_prev < t_end:
            while self._robot_time() < t_prev + 0.02:
                if time.monotonic() > wall_end:  # the robot's clock stopped
                    return False
                time.sleep(0.002)
            t_prev = self._robot_time()
            now = np.asarray(error(), dtype=np.float64)
            if float(np.abs(now - prev).max()) < tol / 10 and float(np.abs(now).max()) < tol:
                return True
            prev = now
        return False

    def home(self) -> None:
        """Move in joint space to START_JOINTS (the start pose), then settle."""
        target = np.array(START_JOINTS)
        self._move(self._fr.JointMotion(list(START_JOINTS)), "moving to the start pose")
        robot = self.franky_robot
        self._settle(lambda: np.asarray(robot.current_joint_positions) - target, 2e-3)
        self._yaw_offset = 0.0

    def _hand_call(self, what: str, call: Any) -> GripperState:
        hand = self._hand
        if hand is None:
            raise RuntimeError(f"the connection to the Franka at {self.host} is closed")
        try:
            call(hand)
        except (self._fr.Exception, RuntimeError) as exc:  # the planner raises RuntimeError
            reason = str(exc).replace("libfranka: ", "").splitlines()[0]
            raise RobotMotionError(f"the gripper failed to {what}: {reason}") from None
        return self.gripper_state()

    def open_gripper(self) -> GripperState:
        """Open the fingers to the hand's full width."""
        self._closed = False
        return self._hand_call("open", lambda h: h.move(float(h.max_width), GRIPPER_SPEED))

    def close_gripper(self) -> GripperState:
        """Close until the fingers meet resistance, then keep squeezing at GRASP_FORCE."""
        self._closed = True
        # a grasp of width 0 that counts any stop up to the hand's full width: it closes
        # until contact and keeps the force on (a move() would close to a width and stop)
        return self._hand_call(
            "close",
            lambda h: h.grasp(
                0.0, GRIPPER_SPEED, GRASP_FORCE, epsilon_inner=0.005, epsilon_outer=0.1
            ),
        )

    def gripper_state(self) -> GripperState:
        """Commanded state and the width between the fingers now (m)."""
        hand = self._hand
        if hand is None:
            raise RuntimeError(f"the connection to the Franka at {self.host} is closed")
        width = float(hand.width)
        return GripperState(self._closed, width, self._closed and width > _HOLDING_WIDTH)
