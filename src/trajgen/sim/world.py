"""The simulated tabletop world: physics, per-step callbacks, cameras, recording.

Timing: the physics step is 2 ms (PHYSICS_TIMESTEP); a control tick is
CONTROL_TICK_STEPS physics steps (10 ms), at which ground truth is recorded.
A robot controller is a per-step callback, so anything that steps the world
keeps the robot under control.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence
from concurrent.futures import Future
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
from numpy.typing import NDArray

from trajgen.sim.cameras import Renderers, camera_info
from trajgen.sim.cloth import ClothGrasp
from trajgen.sim.contacts import ContactProbe
from trajgen.sim.mechanisms import Mechanism
from trajgen.sim.recording import FrameStream, Recorder, Recording
from trajgen.sim.robot_models import pad_gap
from trajgen.sim.scene import TABLE, BuiltScene, CameraSpec, SceneError, TableSpec, build_scene
from trajgen.sim.snapshots import StatePool
from trajgen.sim.stepping import STEPS
from trajgen.sim.types import CameraInfo, Frame, SceneSpec
from trajgen.sim.video import Panel, VideoWriter

__all__ = ["CONTROL_TICK_STEPS", "ObjectPose", "StepCallback", "World"]

CONTROL_TICK_STEPS = 5
"""Physics steps per control tick (10 ms at the 2 ms step)."""

_built_order = itertools.count()

StepCallback = Callable[["World"], None]
"""Called before every physics step with the world (set ctrl, switch equality locks...)."""


@dataclass(frozen=True)
class ObjectPose:
    """Ground-truth pose of an object's body origin (its bounding-box centre at rest).

    pos: (3,) m. quat: (4,) w-x-y-z. yaw: rad, heading of the body x axis about +z.
    """

    pos: NDArray[np.float64]
    quat: NDArray[np.float64]
    yaw: float


def _yaw_of(mat: NDArray[np.float64]) -> float:
    return math.atan2(float(mat[1, 0]), float(mat[0, 0]))


class World:
    """A built scene with its state. Build once; reset() restores the initial state."""

    def __init__(
        self, scene: SceneSpec, *, robot: str | None = "panda", table: TableSpec = TABLE
    ) -> None:
        """robot=None: a world without the arm (objects, physics, cameras, signals), for
        tests that need no robot; its robot queries raise SceneError."""
        self._stepping = STEPS.held(next(_built_order))
        self.built: BuiltScene = build_scene(scene, robot=robot, table=table)
        self.model: mujoco.MjModel = self.built.model
        self.data: mujoco.MjData = mujoco.MjData(self.model)
        self.cameras = self.built.cameras
        self.table = self.built.table
        self.labels = self.built.labels
        m, rm = self.model, self.built.mounted
        arm = () if rm is None else tuple(rm.prefix + j for j in rm.arm_joints)
        fingers = () if rm is None else tuple(rm.prefix + j for j in rm.finger_joints)
        acts = () if rm is None else tuple(rm.prefix + a for a in rm.arm_actuators)
        self.arm_qpos_adr = np.array([m.jnt_qposadr[m.joint(j).id] for j in arm], dtype=np.int64)
        self.arm_dof_adr = np.array([m.jnt_dofadr[m.joint(j).id] for j in arm], dtype=np.int64)
        self.arm_act = np.array([m.actuator(a).id for a in acts], dtype=np.int64)
        self.finger_qpos_adr = np.array(
            [m.jnt_qposadr[m.joint(j).id] for j in fingers], dtype=np.int64
        )
        self.pad_geom_ids = (
            np.zeros(0, dtype=np.int64)
            if rm is None
            else np.array([m.geom(rm.prefix + g).id for g in rm.pad_geoms], dtype=np.int64)
        )
        """The two pad geoms the gripper width is measured between (empty: from finger joints)."""
        self.gripper_act = -1 if rm is None else int(m.actuator(rm.prefix + rm.gripper_actuator).id)
        self.tcp_site = -1 if rm is None else int(m.site(rm.prefix + rm.tcp_site).id)
        hand = -1 if rm is None else int(m.body(rm.prefix + rm.hand_body).id)
        self._callbacks: list[StepCallback] = []
        self._reset_callbacks: list[StepCallback] = []
        self._renderers: Renderers | None = None
        self._states = StatePool(self.model)
        self._recorder: Recorder | None = None
        self.contact_probe = ContactProbe(self.built)
        self._step_count = 0
        # (signal name, qpos address, body id) of every link joint
        self._links: list[tuple[str, int, int]] = []
        for obj in self.built.objects:
            for link in obj.kind.links:
                if link.joint is not None:
                    name = f"{obj.name}/{link.name}"
                    self._links.append(
                        (name, int(m.jnt_qposadr[m.joint(name).id]), int(m.body(name).id))
                    )
        self._set_initial_state()
        self.mechanisms: tuple[Mechanism, ...] = tuple(
            [
                o.kind.mechanism.attach(self, o)
                for o in self.built.objects
                if o.kind.mechanism is not None
            ]
            + [
                ClothGrasp(self, o, o.kind.cloth, hand)
                for o in self.built.objects
                if o.kind.cloth is not None
            ]
        )
        self.has_signals = bool(self._links or self.mechanisms)
        """Whether signals() reports anything (links or mechanisms)."""
        self._initial = self._snapshot()

    # --- state -----------------------------------------------------------------
    def _set_initial_state(self) -> None:
        m, d, rm = self.model, self.data, self.built.mounted
        mujoco.mj_resetData(m, d)
        if rm is None:
            mujoco.mj_forward(m, d)
            return
        d.qpos[self.arm_qpos_adr] = rm.home_qpos
        d.ctrl[self.arm_act] = rm.home_qpos
        for joint, value in rm.open_qpos:
            d.qpos[m.jnt_qposadr[m.joint(rm.prefix + joint).id]] = value
        d.ctrl[self.gripper_act] = rm.gripper_ctrl_open
        mujoco.mj_forward(m, d)

    def _snapshot(self) -> NDArray[np.float64]:
        spec = mujoco.mjtState.mjSTATE_INTEGRATION
        state = np.empty(mujoco.mj_stateSize(self.model, spec))
        mujoco.mj_getState(self.model, self.data, state, spec)
        return state

    def reset(self) -> None:
        """Restore the initial state (robot at home, gripper open, objects as placed).

        Keeps step callbacks; calls reset callbacks; stops recording.
        """
        mujoco.mj_resetData(self.model, self.data)
        mujoco.mj_setState(
            self.model, self.data, self._initial, mujoco.mjtState.mjSTATE_INTEGRATION
        )
        mujoco.mj_forward(self.model, self.data)
        self._recorder = None
        self._step_count = 0
        for mech in self.mechanisms:
            mech.reset(self)
        for cb in self._reset_callbacks:
            cb(self)

    @property
    def time(self) -> float:
        """s of simulated time since the initial state."""
        return float(self.data.time)

    @property
    def object_names(self) -> tuple[str, ...]:
        """Scene object names, in SceneSpec order."""
        return tuple(o.name for o in self.built.objects)

    def object_pose(self, name: str) -> ObjectPose:
        """Ground-truth pose of an object; KeyError names the valid objects."""
        bid = self.built.object(name).body_id
        return ObjectPose(
            pos=self.data.xpos[bid].copy(),
            quat=self.data.xquat[bid].copy(),
            yaw=_yaw_of(self.data.xmat[bid].reshape(3, 3)),
        )

    def set_object_pose(
        self, name: str, pos: Sequence[float], quat: Sequence[float] = (1.0, 0.0, 0.0, 0.0)
    ) -> None:
        """Place a free object (m, w-x-y-z) at rest; call before recording/stepping."""
        obj = self.built.object(name)
        if obj.qpos_adr < 0:
            raise ValueError(f"object {name!r} is fixed; only free objects can be moved")
        self.data.qpos[obj.qpos_adr : obj.qpos_adr + 3] = pos
        self.data.qpos[obj.qpos_adr + 3 : obj.qpos_adr + 7] = quat
        self.data.qvel[obj.qvel_adr : obj.qvel_adr + 6] = 0.0
        mujoco.mj_forward(self.model, self.data)

    def mark_initial_state(self) -> None:
        """Make the current state the one reset() restores."""
        self._initial = self._snapshot()

    def tcp_pose(self) -> NDArray[np.float64]:
        """(4,) [x, y, z, yaw] of the controlled point (m, rad), yaw in [-pi, pi]."""
        if self.tcp_site < 0:
            raise SceneError("this world was built without a robot (robot=None): it has no tool")
        d = self.data
        mat = d.site_xmat[self.tcp_site].reshape(3, 3)
        return np.array([*d.site_xpos[self.tcp_site], _yaw_of(mat)])

    def gripper_width(self) -> float:
        """m between the fingertip pads."""
        d, rm = self.data, self.built.robot
        if self.pad_geom_ids.size:
            return pad_gap(d.geom_xpos[self.pad_geom_ids], d.site_xmat[self.tcp_site], rm.pad_inset)
        return float(d.qpos[self.finger_qpos_adr].sum() + rm.width_offset)

    def gripper_commanded_closed(self) -> bool:
        """Whether the finger actuator is commanded towards closed."""
        return self.built.robot.closed_command(float(self.data.ctrl[self.gripper_act]))

    def state_sample(self) -> dict[str, NDArray[np.generic]]:
        """One row of ground truth (the fields of Trace at the current time)."""
        d = self.data
        ids = [o.body_id for o in self.built.objects]
        flags = self.contact_probe.now(d)
        return {
            "time": np.asarray(d.time),
            "pos": d.xpos[ids].copy(),
            "quat": d.xquat[ids].copy(),
            "tcp": self.tcp_pose(),
            "gripper_width": np.asarray(self.gripper_width()),
            "gripper_closed": np.asarray(self.gripper_commanded_closed()),
            "touching_table": flags.table[0],
            "touching_robot": flags.robot[0],
            "touching": flags.pair[0],
            "lowest_z": flags.lowest_z[0],
        }

    def signals(self) -> dict[str, NDArray[np.float64]]:
        """Link joint positions ("<object>/<link>": rad or m; "<object>/<link>/pos": (3,) m)
        and every mechanism's signals, now."""
        d = self.data
        out: dict[str, NDArray[np.float64]] = {}
        for name, adr, body in self._links:
            out[name] = np.asarray(float(d.qpos[adr]))
            out[f"{name}/pos"] = d.xpos[body].copy()
        for mech in self.mechanisms:
            out.update(mech.signals(self))
        return out

    # --- stepping --------------------------------------------------------------
    def add_step_callback(self, fn: StepCallback) -> None:
        """Call fn(world) before every physics step from now on."""
        self._callbacks.append(fn)

    def remove_step_callback(self, fn: StepCallback) -> None:
        """Stop calling fn."""
        self._callbacks.remove(fn)

    def add_reset_callback(self, fn: StepCallback) -> None:
        """Call fn(world) after every reset() (to reset a callback's own state)."""
        self._reset_callbacks.append(fn)

    def step(self, n: int = 1) -> None:
        """Advance n physics steps, running callbacks and recording at control ticks.
        Through the process's step gate (trajgen.sim.stepping): when more worlds step at
        once than there are CPUs, the one built first goes first."""
        m, d = self.model, self.data
        cbs = self._callbacks
        mechs = self.mechanisms
        with self._stepping:
            for _ in range(n):
                for mech in mechs:
                    mech.step(self)
                for cb in cbs:
                    cb(self)
                mujoco.mj_step(m, d)
                self._step_count += 1
                if self._recorder is not None and self._step_count % CONTROL_TICK_STEPS == 0:
                    self._recorder.sample()

    def step_for(self, seconds: float) -> None:
        """Advance by seconds of simulated time (rounded to whole steps)."""
        self.step(max(0, round(seconds / self.model.opt.timestep)))

    # --- cameras and recording -------------------------------------------------
    def camera_info(
        self, camera: str, width: int | None = None, height: int | None = None
    ) -> CameraInfo:
        """Intrinsics/extrinsics of a camera at an image size (default: the camera's own)."""
        cam = self._camera(camera)
        return camera_info(self.model, self.data, cam, width or cam.width, height or cam.height)

    def _camera(self, camera: str) -> CameraSpec:
        try:
            return self.cameras[camera]
        except KeyError:
            raise KeyError(f"unknown camera {camera!r}; cameras: {sorted(self.cameras)}") from None

    def render(
        self,
        camera: str,
        *,
        width: int | None = None,
        height: int | None = None,
        rgb: bool = True,
        depth: bool = True,
        segmentation: bool = True,
        show_robot: bool | None = None,
        data: mujoco.MjData | None = None,
    ) -> Frame:
        """Render the current state through a camera (RGB one render, depth and
        segmentation together another); width, height: px (default: the camera's).
        data: another state of this world's model to render instead (kinematics computed)."""
        cam = self._camera(camera)
        return (
            self._renderer()
            .submit(
                self.data if data is None else data,
                cam,
                width=width or cam.width,
                height=height or cam.height,
                rgb=rgb,
                depth=depth,
                segmentation=segmentation,
                show_robot=show_robot,
            )
            .result()
        )

    def render_later(
        self,
        camera: str,
        *,
        width: int | None = None,
        height: int | None = None,
        rgb: bool = True,
        depth: bool = True,
        segmentation: bool = True,
        show_robot: bool | None = None,
    ) -> Future[Frame]:
        """As render(), of the state now, rendered on the render thread while the world
        steps on; the frame comes with the future's result()."""
        cam = self._camera(camera)
        state = self._states.take(self.data)
        frame = self._renderer().submit(
            state,
            cam,
            width=width or cam.width,
            height=height or cam.height,
            rgb=rgb,
            depth=depth,
            segmentation=segmentation,
            show_robot=show_robot,
        )
        frame.add_done_callback(lambda _f: self._states.give(state))
        return frame

    def _renderer(self) -> Renderers:
        if self._renderers is None:
            self._renderers = Renderers(self.built)
        return self._renderers

    def start_recording(
        self, streams: Sequence[FrameStream] = (), video: VideoWriter | None = None
    ) -> None:
        """Record ground truth at every control tick (and frames of streams) from now on;
        hand video the state at each of its frame times."""
        self._recorder = Recorder(self, streams, video)
        self._recorder.sample()

    def recording(self) -> Recording:
        """What has been recorded since start_recording (raises if not recording)."""
        if self._recorder is None:
            raise RuntimeError("not recording; call start_recording() first")
        return self._recorder.recording()

    def stop_recording(self) -> Recording:
        """Stop recording and return what was recorded."""
        rec = self.recording()
        self._recorder = None
        return rec

    def video_writer(
        self,
        main: Panel,
        path: str | Path,
        *,
        fps: float,
        height: int,
        side: Panel | None = None,
        deferred: bool = False,
    ) -> VideoWriter:
        """A writer streaming frames to path; pass it to start_recording. main: the
        panel on the left; side: a second panel on the right; height: px of both;
        deferred: render only at close() (see VideoWriter). Cameras are named as in
        self.cameras (KeyError names them)."""
        views = [(self._camera(p.camera), p) for p in (main, side) if p is not None]
        return VideoWriter(self.built, path, views, fps=fps, height=height, deferred=deferred)

    def close(self) -> None:
        """Free rendering contexts, and let go of the callbacks and the recording, whose
        owners (an environment, a robot) refer back to this world: without the cycle its
        buffers go when the last reference does, not at the collector's next full pass."""
        if self._renderers is not None:
            self._renderers.close()
            self._renderers = None
        self._callbacks.clear()
        self._reset_callbacks.clear()
        self._recorder = None
        self._states.clear()
