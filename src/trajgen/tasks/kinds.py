"""What the tasks need to know about each object kind, derived from the object library.

A kind's solid (for surface gaps) is sampled from its collision geoms in
trajgen.sim.objects (mesh geoms: their vertices as the simulator loads them,
trajgen.sim.meshes), shifted to the body frame the simulator uses (origin above
the footprint centre at half the kind's standing height). A container's inside
(inside radius at the rim, rim height) is the library entry's container, scaled.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import numpy as np
from numpy.typing import NDArray

from trajgen.sim.meshes import mesh_points
from trajgen.sim.objects import Container, GeomShape, ObjectKind, get_kind
from trajgen.tasks.geometry import Primitive, Shape

__all__ = ["KindInfo", "footprint_radius", "kind_info"]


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
    box = spec.container
    container = None if box is None else Container(box.inner_radius * scale, box.rim_height * scale)
    return KindInfo(kind, Shape(pts - centre), radius, float(centre[2]), container)


def _authoring_points(spec: ObjectKind) -> NDArray[np.float64]:
    parts: list[NDArray[np.float64]] = []
    for g in spec.geoms:
        if not g.collide:
            continue
        if g.shape == "mesh":
            parts.append(mesh_points(spec, g))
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
