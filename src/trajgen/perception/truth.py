"""Ground-truth boxes: an object's (or part's) box from the simulator's state.

The perception mode "ground-truth" measures what detect_object prints from the
scene's geometry instead of the camera's depth (the paper ran its
Code-as-Policies comparison so, for both methods). The box has the same fields
and conventions as a camera box (trajgen.perception.box.Box3D); its bottom is the
object's own lowest point (a camera sees only the surface around it).
"""

from __future__ import annotations

import math

import cv2
import mujoco
import numpy as np
from numpy.typing import NDArray

from trajgen.angles import fold
from trajgen.perception.box import Box3D, side_yaw
from trajgen.sim import SceneObject, World

__all__ = ["geom_points", "object_geoms", "points_box", "true_box"]

_UNIT_CORNERS = np.array(
    [[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=np.float64
)


def object_geoms(world: World, obj: SceneObject, part: str | None = None) -> list[int]:
    """The geoms of an object (or one part of it): its colliding ones, or all when none
    collide."""
    seg = world.built.geom_seg
    if part is None:
        chosen = list(obj.geom_ids)
    else:
        chosen = [g for g in obj.geom_ids if int(seg[g]) == obj.part_seg_ids[part]]
    colliding = [g for g in chosen if g in set(obj.collision_geom_ids)]
    return colliding or chosen


def geom_points(world: World, geom: int) -> NDArray[np.float64]:
    """(N, 3) world points, m, that bound one geom now: a mesh's vertices, else its
    box's 8 corners."""
    m, d = world.model, world.data
    mesh = int(m.geom_dataid[geom])
    if int(m.geom_type[geom]) == int(mujoco.mjtGeom.mjGEOM_MESH) and mesh >= 0:
        start, count = int(m.mesh_vertadr[mesh]), int(m.mesh_vertnum[mesh])
        local = np.asarray(m.mesh_vert[start : start + count], dtype=np.float64)
    else:
        aabb = m.geom_aabb[geom]
        local = aabb[:3] + _UNIT_CORNERS * aabb[3:]
    rot = d.geom_xmat[geom].reshape(3, 3)
    out: NDArray[np.float64] = local @ rot.T + d.geom_xpos[geom]
    return out


def points_box(pts: NDArray[np.float64]) -> Box3D:
    """The upright box of world points (N, 3) m: the minimum-area rectangle of their
    (x, y) and their z extent."""
    hull = cv2.convexHull(pts[:, :2].astype(np.float32))
    rect = cv2.minAreaRect(hull)
    quad = cv2.boxPoints(rect).astype(np.float64)
    e1, e2 = quad[1] - quad[0], quad[2] - quad[1]
    l1, l2 = float(np.hypot(*e1)), float(np.hypot(*e2))
    width, length, wdir = (l1, l2, e1) if l1 <= l2 else (l2, l1, e2)
    yaw_w = side_yaw(float(wdir[0]), float(wdir[1])) if width > 1e-9 else 0.0
    cx, cy = quad.mean(axis=0)
    lo, hi = float(pts[:, 2].min()), float(pts[:, 2].max())
    area = l1 * l2
    return Box3D(
        center=(float(cx), float(cy), (lo + hi) / 2),
        width=width,
        length=length,
        height=hi - lo,
        yaw_width=yaw_w,
        yaw_length=fold(yaw_w + math.pi / 2),
        n_points=int(pts.shape[0]),
        fill=float(cv2.contourArea(hull)) / area if area > 0 else 1.0,
    )


def true_box(world: World, object_name: str, part: str | None = None) -> Box3D:
    """The box of a scene object (or its part) in the simulator's current state.
    KeyError names the valid objects / parts."""
    obj = world.built.object(object_name)
    if part is not None and part not in obj.part_seg_ids:
        raise KeyError(
            f"object {object_name!r} has no part {part!r}; parts: {sorted(obj.part_seg_ids)}"
        )
    geoms = object_geoms(world, obj, part)
    if not geoms:
        raise ValueError(f"object {object_name!r} has no geometry to measure")
    return points_box(np.concatenate([geom_points(world, g) for g in geoms]))
