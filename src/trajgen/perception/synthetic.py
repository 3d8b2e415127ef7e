"""Exact depth and segmentation images of analytic shapes on a table.

A ray caster for oriented cuboids and upright cylinders standing on the plane
z = 0, used to test and benchmark the perception pipeline against shapes whose
true poses are known to machine precision, without a simulator. The images
follow the simulator's conventions (trajgen.sim.types.Frame): float32 depth in
m along the optical axis, NaN where nothing is hit; int32 segmentation, 0 = the
table/background; a pixel shows the surface its centre's ray hits first.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from trajgen.perception.camera import Camera, look_at
from trajgen.sim.types import CameraInfo, Frame, SegmentLabel

__all__ = ["Cuboid", "Cylinder", "render", "top_down_camera"]


@dataclass(frozen=True)
class Cuboid:
    """An oriented box. x, y: m, footprint centre. yaw: rad, anticlockwise about
    +z, the direction of the `length` side. length, width, height: m. z0: m, the
    bottom (0 = standing on the table)."""

    label: SegmentLabel
    x: float
    y: float
    yaw: float
    length: float
    width: float
    height: float
    z0: float = 0.0


@dataclass(frozen=True)
class Cylinder:
    """An upright cylinder. x, y: m, axis. radius, height: m. z0: m, the bottom."""

    label: SegmentLabel
    x: float
    y: float
    radius: float
    height: float
    z0: float = 0.0


Shape = Cuboid | Cylinder


def top_down_camera(
    width: int = 640,
    height: int = 480,
    fovy_deg: float = 45.0,
    eye: Sequence[float] = (0.0, 0.5, 1.0),
    target: Sequence[float] | None = None,
) -> CameraInfo:
    """A camera above the table looking at `target` (straight down by
    default), world +x to the image's right, +y to its top."""
    fy = (height / 2) / math.tan(math.radians(fovy_deg) / 2)
    tgt = (eye[0], eye[1], 0.0) if target is None else target
    return CameraInfo(
        name="synthetic",
        width=width,
        height=height,
        fx=fy,
        fy=fy,
        cx=(width - 1) / 2,
        cy=(height - 1) / 2,
        world_from_camera=look_at(eye, tgt, up=(0.0, 1.0, 0.0)),
    )


def _slab(
    o: NDArray[np.float64], d: NDArray[np.float64], lo: float, hi: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    with np.errstate(divide="ignore", invalid="ignore"):
        t1 = (lo - o) / d
        t2 = (hi - o) / d
    inside = (o >= lo) & (o <= hi)
    near = np.where(d == 0, np.where(inside, -np.inf, np.inf), np.minimum(t1, t2))
    far = np.where(d == 0, np.where(inside, np.inf, -np.inf), np.maximum(t1, t2))
    return near, far


def _hit(shape: Shape, o: NDArray[np.float64], d: NDArray[np.float64]) -> NDArray[np.float64]:
    """Ray parameter of the first hit per ray (inf = miss); rays o + t d."""
    rel = o - np.array([shape.x, shape.y, 0.0])
    z_near, z_far = _slab(rel[2] * np.ones(d.shape[0]), d[:, 2], shape.z0, shape.z0 + shape.height)
    if isinstance(shape, Cuboid):
        c, s = math.cos(shape.yaw), math.sin(shape.yaw)
        ox, oy = c * rel[0] + s * rel[1], -s * rel[0] + c * rel[1]
        dx, dy = c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]
        x_near, x_far = _slab(ox * np.ones_like(dx), dx, -shape.length / 2, shape.length / 2)
        y_near, y_far = _slab(oy * np.ones_like(dy), dy, -shape.width / 2, shape.width / 2)
        near = np.maximum(np.maximum(x_near, y_near), z_near)
        far = np.minimum(np.minimum(x_far, y_far), z_far)
    else:
        a = d[:, 0] ** 2 + d[:, 1] ** 2
        b = 2 * (rel[0] * d[:, 0] + rel[1] * d[:, 1])
        cc = rel[0] ** 2 + rel[1] ** 2 - shape.radius**2
        disc = b * b - 4 * a * cc
        with np.errstate(divide="ignore", invalid="ignore"):
            root = np.sqrt(np.where(disc >= 0, disc, np.nan))
            r_near = (-b - root) / (2 * a)
            r_far = (-b + root) / (2 * a)
        r_near = np.where(np.isfinite(r_near), r_near, np.inf)
        r_far = np.where(np.isfinite(r_far), r_far, -np.inf)
        near = np.maximum(r_near, z_near)
        far = np.minimum(r_far, z_far)
    return np.where((far >= near) & (near > 0), near, np.inf)


def render(
    info: CameraInfo,
    shapes: Sequence[Shape],
    *,
    table_half_size: float = 1.0,
    time: float = 0.0,
) -> Frame:
    """Depth and segmentation of `shapes` on a table (z = 0, |x|, |y - 0.5| <=
    table_half_size) as seen by `info`; seg ids and labels come from each
    shape's label. rgb is None."""
    cam = Camera.from_info(info)
    v, u = np.indices((info.height, info.width))
    rays_c = np.stack(
        [(u.ravel() - info.cx) / info.fx, (v.ravel() - info.cy) / info.fy, np.ones(u.size)],
        axis=1,
    )
    d = rays_c @ cam.world_from_camera[:3, :3].T
    o = cam.position
    best = np.full(u.size, np.inf)
    seg = np.zeros(u.size, dtype=np.int32)
    with np.errstate(divide="ignore", invalid="ignore"):
        t_table = -o[2] / d[:, 2]
    p_table = o + t_table[:, None] * d
    on_table = (
        (t_table > 0)
        & (np.abs(p_table[:, 0]) <= table_half_size)
        & (np.abs(p_table[:, 1] - 0.5) <= table_half_size)
    )
    best = np.where(on_table, t_table, best)
    for shape in shapes:
        t = _hit(shape, o, d)
        closer = t < best
        best = np.where(closer, t, best)
        seg = np.where(closer, shape.label.seg_id, seg).astype(np.int32)
    # The rays' camera-z component is 1, so the ray parameter is the optical-axis depth.
    depth = np.where(np.isfinite(best), best, np.nan).astype(np.float32)
    labels = {s.label.seg_id: s.label for s in shapes}
    return Frame(
        camera=info,
        rgb=None,
        depth=depth.reshape(info.height, info.width),
        segmentation=seg.reshape(info.height, info.width),
        labels=labels,
        time=time,
    )
