"""What the tasks need to know about each object kind, derived from the object library.

A kind's solid (for surface gaps) is sampled from its collision geoms in
trajgen.sim.objects (mesh geoms from their vertex files), shifted to the body
frame the simulator uses (origin above the footprint centre at half the
kind's standing height). The
container measures (inside radius at the rim, rim height) are the geometry of
the library's bowl and cup walls.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from functools import cache

import numpy as np
from numpy.typing import NDArray

from trajgen.sim.assets import myosuite_object_dir
from trajgen.sim.objects import GeomShape, ObjectKind, get_kind
from trajgen.tasks.geometry import Primitive, Shape, quat_to_matrix

__all__ = ["CONTAINERS", "Container", "KindInfo", "footprint_radius", "kind_info"]


@dataclass(frozen=True)
class Container:
    """An open container's inside, in its authoring frame (origin at the footprint
    centre on the table). inner_radius: m, inside the wall at the rim.
    rim_height: m, the top of the wall above the table."""

    inner_radius: float
    rim_height: float


CONTAINERS: dict[str, Container] = {
    # bowl: rim ring at radius 0.0765 m, 6 mm thick, top at 0.06 m
    "bowl": Container(inner_radius=0.0735, rim_height=0.06),
    # cup: wall ring at radius 0.034 m flaring 6 mm outwards, 4 mm thick, top at 0.095 m
    "cup": Container(inner_radius=0.035, rim_height=0.095),
}


@dataclass(frozen=True)
class KindInfo:
    """A kind at a given scale.

    shape: the collision surface in the body frame. footprint_radius: m, the
    radius of the circle (about the footprint centre) around the footprint.
    centre_height: m, the body origin's height above the table when standing
    (half the kind's standing height). container: the inside, for bowl and cup.
    """

    kind: str
    shape: Shape
    footprint_radius: float
    centre_height: float
    container: Container | None = None


def kind_info(kind: str, scale: float = 1.0) -> KindInfo:
    """The tasks' view of a kind; raises the library's error naming the valid kinds."""
    return _kind_info(kind, float(scale))


def footprint_radius(kind: str, scale: float = 1.0, *, lying: bool = False) -> float:
    """m, radius of the circle around a kind's footprint (for keeping objects apart);
    lying: the kind laid on its side (its standing height becomes a length)."""
    info = kind_info(kind, scale)
    if lying:
        return max(info.footprint_radius, info.centre_height)
    return info.footprint_radius


@cache
def _kind_info(kind: str, scale: float) -> KindInfo:
    spec = get_kind(kind)
    pts = _authoring_points(spec) * scale
    centre = np.array([0.0, 0.0, spec.height * scale / 2])
    radius = float(np.hypot(pts[:, 0], pts[:, 1]).max())
    box = CONTAINERS.get(kind)
    container = None if box is None else Container(box.inner_radius * scale, box.rim_height * scale)
    return KindInfo(kind, Shape(pts - centre), radius, float(centre[2]), container)


def _authoring_points(spec: ObjectKind) -> NDArray[np.float64]:
    parts: list[NDArray[np.float64]] = []
    for g in spec.geoms:
        if not g.collide:
            continue
        if g.shape == "mesh":
            parts.append(_mesh_points(spec, g))
        else:
            parts.append(_primitive(g).sample())
    if not parts:
        raise ValueError(f"object kind {spec.kind!r} has no collision geoms")
    return np.concatenate(parts)


def _primitive(g: GeomShape) -> Primitive:
    a, b, c = g.size
    if g.shape == "sphere":
        size = (a, a, a)
    elif g.shape in ("cylinder", "capsule"):
        size = (a, b, 0.0)
    else:
        size = (a, b, c)
    if g.shape == "mesh":
        raise ValueError("a mesh geom has no primitive sampler")
    return Primitive(g.shape, size, g.pos, g.quat)


def _mesh_points(spec: ObjectKind, g: GeomShape) -> NDArray[np.float64]:
    path = myosuite_object_dir(spec.mesh_dir) / f"{g.mesh}.stl"
    verts = _read_stl(path.read_bytes()) * np.asarray(g.size)
    rot = quat_to_matrix(np.asarray(g.quat))
    return np.asarray(verts @ rot.T + np.asarray(g.pos))


def _read_stl(data: bytes) -> NDArray[np.float64]:
    """Unique vertices (V, 3) of a binary STL file."""
    (n,) = struct.unpack_from("<I", data, 80)
    if len(data) < 84 + 50 * n:
        raise ValueError("not a binary STL file (too short for its triangle count)")
    rec = np.dtype([("normal", "<f4", 3), ("v", "<f4", (3, 3)), ("attr", "<u2")])
    tris = np.frombuffer(data, dtype=rec, count=n, offset=84)
    return np.unique(tris["v"].reshape(-1, 3).astype(np.float64), axis=0)
