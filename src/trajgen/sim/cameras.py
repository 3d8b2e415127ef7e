"""Cameras: exact pinhole intrinsics, camera-to-world extrinsics, headless rendering.

MuJoCo cameras look along their -z with y up; CameraInfo uses the OpenCV frame
(x right, y down, z forward), so world_from_camera = world_from_mujoco_camera @
diag(1, -1, -1). Square pixels: fx = fy = (H / 2) / tan(fovy / 2); pixel
(0, 0) is centred at (0, 0), so cx = (W - 1) / 2, cy = (H - 1) / 2.
"""

from __future__ import annotations

import math
import os

import mujoco
import numpy as np
from numpy.typing import NDArray

from trajgen.sim.scene import HIDDEN_GROUP, BuiltScene, CameraSpec
from trajgen.sim.types import CameraInfo, Frame

__all__ = ["ROBOT_GROUP", "RenderError", "Renderers", "camera_info"]

ROBOT_GROUP = 2
_FLIP = np.diag([1.0, -1.0, -1.0])


class RenderError(RuntimeError):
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


class Renderers:
    """Offscreen renderers of one built scene, one per image size (created on first use)."""

    def __init__(self, built: BuiltScene) -> None:
        self._built = built
        self._by_size: dict[tuple[int, int], mujoco.Renderer] = {}
        # lookup from MuJoCo segmentation (objid, objtype) to our seg ids; index 0 = none
        self._geom_lut = np.concatenate([[0], built.geom_seg]).astype(np.int32)

    def _renderer(self, width: int, height: int) -> mujoco.Renderer:
        key = (width, height)
        r = self._by_size.get(key)
        if r is None:
            m = self._built.model
            if width > m.vis.global_.offwidth or height > m.vis.global_.offheight:
                raise ValueError(
                    f"image size {width}x{height} exceeds the offscreen buffer "
                    f"{m.vis.global_.offwidth}x{m.vis.global_.offheight}"
                )
            try:
                r = mujoco.Renderer(m, height=height, width=width)
            except Exception as exc:  # mujoco raises plain Exceptions for GL failures
                gl = os.environ.get("MUJOCO_GL", "<unset>")
                raise RenderError(f"{_egl_hint()} (MUJOCO_GL={gl}: {exc})") from exc
            self._by_size[key] = r
        return r

    def render(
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
    ) -> Frame:
        """Render the requested images of data's state through cam.

        show_robot: None = the camera's default (CameraSpec.show_robot).
        """
        r = self._renderer(width, height)
        opt = mujoco.MjvOption()
        robot = cam.show_robot if show_robot is None else show_robot
        opt.geomgroup[ROBOT_GROUP] = 1 if robot else 0
        opt.geomgroup[HIDDEN_GROUP] = 0
        r.update_scene(data, camera=cam.name, scene_option=opt)
        img: NDArray[np.uint8] | None = None
        dep: NDArray[np.float32] | None = None
        seg: NDArray[np.int32] | None = None
        if rgb:
            img = np.array(r.render(), dtype=np.uint8)
        if depth:
            r.enable_depth_rendering()
            try:
                raw = np.array(r.render(), dtype=np.float32)
            finally:
                r.disable_depth_rendering()
            m = self._built.model
            far = m.vis.map.zfar * m.stat.extent
            raw[raw >= far * 0.999] = np.nan
            dep = raw
        if segmentation:
            r.enable_segmentation_rendering()
            try:
                ids = r.render()
            finally:
                r.disable_segmentation_rendering()
            objid = ids[..., 0]
            is_geom = ids[..., 1] == int(mujoco.mjtObj.mjOBJ_GEOM)
            seg = np.where(is_geom, self._geom_lut[objid + 1], 0).astype(np.int32)
        info = camera_info(self._built.model, data, cam, width, height)
        return Frame(
            camera=info,
            rgb=img,
            depth=dep,
            segmentation=seg,
            labels=dict(self._built.labels),
            time=float(data.time),
        )

    def close(self) -> None:
        """Free the GL contexts."""
        for r in self._by_size.values():
            r.close()
        self._by_size.clear()
