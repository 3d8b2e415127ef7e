"""Cameras: exact pinhole intrinsics, camera-to-world extrinsics, headless rendering.

MuJoCo cameras look along their -z with y up; CameraInfo uses the OpenCV frame
(x right, y down, z forward), so world_from_camera = world_from_mujoco_camera @
diag(1, -1, -1). Square pixels: fx = fy = (H / 2) / tan(fovy / 2); pixel
(0, 0) is centred at (0, 0), so cx = (W - 1) / 2, cy = (H - 1) / 2.
"""

from __future__ import annotations

import copy
import math
import os
from concurrent.futures import Future, ThreadPoolExecutor

import mujoco
import numpy as np
from numpy.typing import NDArray

from trajgen.errors import UsageError
from trajgen.sim.gl_info import note_gl_renderer
from trajgen.sim.heap import return_free_memory
from trajgen.sim.lod import without_meshes
from trajgen.sim.scene import HIDDEN_GROUP, BuiltScene, CameraSpec
from trajgen.sim.threads import leave_signals_to_main
from trajgen.sim.types import CameraInfo, Frame

__all__ = ["ROBOT_GROUP", "RenderContext", "RenderError", "Renderers", "camera_info"]

ROBOT_GROUP = 2
_FLIP = np.diag([1.0, -1.0, -1.0])


class RenderError(UsageError, RuntimeError):
    """Headless rendering is unavailable; the message says what to install."""


def camera_info(
    model: mujoco.MjModel, data: mujoco.MjData, cam: CameraSpec, width: int, height: int
) -> CameraInfo:
    """Intrinsics and OpenCV camera-to-world transform of cam rendered at width x height."""
    cid = model.camera(cam.name).id
    fovy = math.radians(float(model.cam_fovy[cid]))
    f = (height / 2.0) / math.tan(fovy / 2.0)
    world = np.eye(4)
    world[:3, :3] = data.cam_xmat[cid].reshape(3, 3) @ _FLIP
    world[:3, 3] = data.cam_xpos[cid]
    return CameraInfo(
        name=cam.name,
        width=width,
        height=height,
        fx=f,
        fy=f,
        cx=(width - 1) / 2.0,
        cy=(height - 1) / 2.0,
        world_from_camera=world,
    )


def _egl_hint() -> str:
    return (
        "headless rendering needs EGL: set MUJOCO_GL=egl before importing mujoco and install "
        "the system packages libegl1 libegl-mesa0 libgl1-mesa-dri libopengl0 (Debian/Ubuntu; "
        "or MUJOCO_GL=osmesa with libosmesa6)"
    )


class RenderContext:
    """One GL context and MuJoCo render context, drawing states of a model in images of
    any size.

    model: the model whose states it draws (mjv_updateScene reads it; a physics model
    shared with the stepping thread is only read). upload: the copy whose meshes,
    offscreen buffer size and multisampling the GL context takes (default: model); it is
    read only while the context is made, so a lighter copy (meshes it never draws left
    out, or decimated) need not outlive this constructor. It must have model's meshes,
    in the same order. maxgeom: geoms its scene holds (the model's own and any a caller
    adds to it before drawing; each takes about 1 kB).

    MuJoCo renders into its own offscreen buffer of the model's offwidth x offheight
    and reads back the lower-left width x height corner, so one context serves every
    size with the pixels a context made for that size gives. The pixel conversions are
    those of mujoco.Renderer (vertical flip, depth from the reversed-Z buffer in
    float64, segment ids to (object id, object type)).
    """

    def __init__(
        self, model: mujoco.MjModel, upload: mujoco.MjModel | None = None, maxgeom: int = 10000
    ) -> None:
        self.model = model
        made = model if upload is None else upload
        self.size = (made.vis.global_.offwidth, made.vis.global_.offheight)
        """px of the offscreen buffer (width, height): the largest image it renders."""
        self.gl = mujoco.GLContext(*self.size)
        self.gl.make_current()
        note_gl_renderer()
        self.mjr = mujoco.MjrContext(made, mujoco.mjtFontScale.mjFONTSCALE_150.value)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN.value, self.mjr)
        self.mjr.readDepthMap = mujoco.mjtDepthMap.mjDEPTH_ZEROFAR
        self.scene = mujoco.MjvScene(model=model, maxgeom=maxgeom)
        self.camera = mujoco.MjvCamera()
        self.camera.type = mujoco.mjtCamera.mjCAMERA_FIXED

    def update(self, data: mujoco.MjData, camera_id: int, option: mujoco.MjvOption) -> None:
        self.camera.fixedcamid = camera_id
        mujoco.mjv_updateScene(
            self.model,
            data,
            option,
            None,
            self.camera,
            mujoco.mjtCatBit.mjCAT_ALL.value,
            self.scene,
        )

    def rgb(self, width: int, height: int) -> NDArray[np.uint8]:
        rect = mujoco.MjrRect(0, 0, width, height)
        self.gl.make_current()
        mujoco.mjr_render(rect, self.scene, self.mjr)
        out = np.empty((height, width, 3), dtype=np.uint8)
        mujoco.mjr_readPixels(out, None, rect, self.mjr)
        return np.flipud(out).copy()

    def ids_and_depth(
        self, width: int, height: int, want_ids: bool, want_depth: bool
    ) -> tuple[NDArray[np.int32] | None, NDArray[np.float32] | None]:
        """One render with segment colours: (H, W, 2) (object id, type) and (H, W) m."""
        segments, depth = self._segments_and_depth(width, height, want_ids, want_depth)
        ids = None if segments is None else self._segment_table(segments)[segments]
        return ids, depth

    def seg_and_depth(
        self, width: int, height: int, geom_seg: NDArray[np.int32], want_seg: bool,
        want_depth: bool,
    ) -> tuple[NDArray[np.int32] | None, NDArray[np.float32] | None]:  # fmt: skip
        """As ids_and_depth, with each pixel's (object id, type) mapped to one label:
        geom_seg[geom id] for a geom (an (ngeom,) table), 0 for anything else."""
        segments, depth = self._segments_and_depth(width, height, want_seg, want_depth)
        if segments is None:
            return None, depth
        table = self._segment_table(segments)
        labels = np.zeros(len(table), dtype=np.int32)
        is_geom = table[:, 1] == int(mujoco.mjtObj.mjOBJ_GEOM)
        labels[is_geom] = geom_seg[table[is_geom, 0]]
        seg: NDArray[np.int32] = labels[segments]
        return seg, depth

    def _segments_and_depth(
        self, width: int, height: int, want_segments: bool, want_depth: bool
    ) -> tuple[NDArray[np.uint32] | None, NDArray[np.float32] | None]:
        """One render with segment colours: each pixel's segment (1 + the scene geom's
        segment number, 0 = none; flipped upright) and (H, W) m of depth."""
        rect = mujoco.MjrRect(0, 0, width, height)
        flags = self.scene.flags.copy()
        self.scene.flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = True
        self.scene.flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = True
        try:
            self.gl.make_current()
            mujoco.mjr_render(rect, self.scene, self.mjr)
            colours = np.empty((height, width, 3), dtype=np.uint8) if want_segments else None
            zbuf = np.empty((height, width), dtype=np.float32) if want_depth else None
            mujoco.mjr_readPixels(colours, zbuf, rect, self.mjr)
        finally:
            np.copyto(self.scene.flags, flags)
        segments = None
        if colours is not None:
            # r | g << 8 | b << 16: the bytes with a zero fourth, read as little-endian
            rgbx = np.zeros((height, width, 4), dtype=np.uint8)
            rgbx[:, :, :3] = colours
            segments = rgbx.view("<u4")[::-1, :, 0]
        depth = None if zbuf is None else self._metres(zbuf[::-1])
        return segments, depth

    def _segment_table(self, segimage: NDArray[np.uint32]) -> NDArray[np.int32]:
        """(ngeom + 1, 2) (object id, object type) of each segment number (row 0 and
        segments of no geom: -1), looked up for the segments in segimage."""
        n = self.scene.ngeom
        lut = np.full((n + 1, 2), -1, dtype=np.int32)
        present = np.flatnonzero(np.bincount(segimage.ravel(), minlength=n + 1)[1:]) + 1
        geoms = self.scene.geoms
        if all(s <= n and geoms[s - 1].segid == s - 1 for s in present):
            # MuJoCo numbers segments by scene order: look up only the segments in view
            for s in present:
                g = geoms[s - 1]
                lut[s] = (g.objid, g.objtype)
        else:
            for g in geoms[:n]:
                if g.segid != -1:
                    lut[g.segid + 1] = (g.objid, g.objtype)
        return lut

    def _metres(self, zbuf: NDArray[np.float32]) -> NDArray[np.float32]:
        extent = self.model.stat.extent
        znear = np.float32(self.model.vis.map.znear * extent)
        zfar = np.float32(self.model.vis.map.zfar * extent)
        z64 = zbuf.astype(np.float64)
        if self.scene.camera[0].orthographic:
            z64 = zfar - z64 * (zfar - znear)
        else:
            c = -(zfar + znear) / (zfar - znear)
            d = -(np.float32(2) * zfar * znear) / (zfar - znear)
            c = np.float32(-0.5) * c - np.float32(0.5)
            d = np.float32(-0.5) * d
            z64 = d / (z64 + c)
        return z64.astype(np.float32)

    def close(self) -> None:
        with self.gl.as_current():
            self.mjr.free()
        self.gl.free()


class Renderers:
    """Offscreen rendering of one built scene on a thread of its own, which owns the GL
    contexts (made on first use, each for every image size); depth and segmentation come
    from one render. submit() hands back the frame to come; with snapshot=True it renders
    a copy of the state while the caller goes on stepping.

    A world holds at most two contexts, one for RGB and one for depth and segmentation,
    each serving every camera; neither way they differ from a context of the full model
    changes a pixel. Until a view with the robot asks for one, a context is made from a
    copy of the model without the robot's meshes (trajgen.sim.lod.without_meshes): a fifth
    of the cost of making it. The first view with the robot replaces it with one that has
    them, which draws the views without the robot too: with multisampling, one with the
    robot's meshes holds about 40 MB and one without them 27 MB, and a context per camera
    would hold both. Depth and segmentation render without multisampling: MuJoCo draws
    segment colours without it, so the images equal those of a multisampled buffer (all
    30 task scenes, 360 images compared), at half the CPU time on a software renderer.
    RGB keeps the model's multisampling. Every context draws the world's own model (only
    read, as the stepping thread reads it): the copies it is made from are dropped once it
    is made, so a world holds one model whatever it renders."""

    def __init__(self, built: BuiltScene) -> None:
        self._built = built
        self._contexts: dict[bool, tuple[RenderContext, bool]] = {}
        """(context, whether it has the robot's meshes) by whether it multisamples."""
        self._thread: ThreadPoolExecutor | None = None
        cams = built.cameras.values()
        self._camera_size = (
            max((c.width for c in cams), default=1),
            max((c.height for c in cams), default=1),
        )

    def _ctx(self, robot: bool, rgb: bool, width: int, height: int) -> RenderContext:
        m = self._built.model
        multisampled = rgb or m.vis.quality.offsamples == 0
        size, with_robot = self._camera_size, robot
        old = self._contexts.get(multisampled)
        if old is not None:
            ctx, had_robot = old
            if ctx.size[0] >= width and ctx.size[1] >= height and (had_robot or not robot):
                return ctx
            # a larger image than any before, or the robot drawn for the first time: a
            # context with a larger buffer, or with the robot's meshes, replaces it
            size, with_robot = ctx.size, had_robot or robot
            ctx.close()
            del self._contexts[multisampled]
        never_drawn = (HIDDEN_GROUP,) if with_robot else (HIDDEN_GROUP, ROBOT_GROUP)
        upload = without_meshes(m, never_drawn)
        upload.vis.quality.offsamples = m.vis.quality.offsamples if multisampled else 0
        # the buffer as large as the images asked of it, not as the model allows
        upload.vis.global_.offwidth = min(max(width, size[0]), m.vis.global_.offwidth)
        upload.vis.global_.offheight = min(max(height, size[1]), m.vis.global_.offheight)
        try:
            # no decorations: the scene holds at most the model's geoms
            ctx = RenderContext(m, upload, maxgeom=2 * m.ngeom + 100)
        except Exception as exc:  # mujoco raises plain Exceptions for GL failures
            gl = os.environ.get("MUJOCO_GL", "<unset>")
            raise RenderError(f"{_egl_hint()} (MUJOCO_GL={gl}: {exc})") from exc
        del upload
        return_free_memory()  # the copy, and what the driver freed making the context
        self._contexts[multisampled] = (ctx, with_robot)
        return ctx

    def close(self) -> None:
        """Free the GL contexts and stop the thread (frames asked for are rendered first)."""
        if self._thread is None:
            return
        self._thread.submit(self._close_contexts).result()
        self._thread.shutdown(wait=True)
        self._thread = None

    def _close_contexts(self) -> None:
        for ctx, _ in self._contexts.values():
            ctx.close()
        self._contexts.clear()

    def submit(
        self,
        data: mujoco.MjData,
        cam: CameraSpec,
        *,
        width: int,
        height: int,
        rgb: bool = True,
        depth: bool = True,
        segmentation: bool = True,
        show_robot: bool | None = None,
        snapshot: bool = False,
    ) -> Future[Frame]:
        """The requested images of data's state through cam (RGB is one render, depth and
        segmentation together another), rendered on the render thread; its result() raises
        what rendering raised. snapshot: render a copy of the state now, so the caller may
        step on (else the caller waits for the frame before it changes data).

        show_robot: None = the camera's default (CameraSpec.show_robot).
        """
        m = self._built.model
        if width > m.vis.global_.offwidth or height > m.vis.global_.offheight:
            raise ValueError(
                f"image size {width}x{height} exceeds the offscreen buffer "
                f"{m.vis.global_.offwidth}x{m.vis.global_.offheight}"
            )
        if self._thread is None:
            self._thread = ThreadPoolExecutor(
                1, thread_name_prefix="trajgen-render", initializer=leave_signals_to_main
            )
        robot = cam.show_robot if show_robot is None else show_robot
        return self._thread.submit(
            self._render,
            copy.copy(data) if snapshot else data,
            cam,
            width,
            height,
            rgb,
            depth,
            segmentation,
            robot,
        )

    def _render(
        self, data: mujoco.MjData, cam: CameraSpec, width: int, height: int, rgb: bool,
        depth: bool, segmentation: bool, robot: bool,
    ) -> Frame:  # fmt: skip
        opt = mujoco.MjvOption()
        opt.geomgroup[ROBOT_GROUP] = 1 if robot else 0
        opt.geomgroup[HIDDEN_GROUP] = 0
        cid = self._built.model.camera(cam.name).id
        img: NDArray[np.uint8] | None = None
        if rgb:
            ctx = self._ctx(robot, True, width, height)
            ctx.update(data, cid, opt)
            img = ctx.rgb(width, height)
        dep: NDArray[np.float32] | None = None
        seg: NDArray[np.int32] | None = None
        if depth or segmentation:
            ctx = self._ctx(robot, False, width, height)
            ctx.update(data, cid, opt)
            seg, dep = ctx.seg_and_depth(width, height, self._built.geom_seg, segmentation, depth)
            if dep is not None:
                m = self._built.model
                far = m.vis.map.zfar * m.stat.extent
                dep[dep >= far * 0.999] = np.nan
        info = camera_info(self._built.model, data, cam, width, height)
        return Frame(
            camera=info,
            rgb=img,
            depth=dep,
            segmentation=seg,
            labels=dict(self._built.labels),
            time=float(data.time),
        )
