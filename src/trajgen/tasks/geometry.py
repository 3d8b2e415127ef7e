"""Solid outlines of objects for the success checks: sampled surfaces, tilt, gaps.

A Shape is an object's surface as points in its body frame (the frame the
trace's pos/quat give), sampled from the object library's primitives (boxes,
cylinders, spheres, capsules, ellipsoids) or taken from mesh vertices.
Distances between objects ("within 5 cm of") are gaps between their surfaces,
measured on points sampled every few mm.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "Primitive",
    "Shape",
    "axis_tilt",
    "quat_to_matrix",
    "surface_gap",
    "yaw_of_axis",
]

_SPACING = 0.004  # m between sampled surface points; gaps are exact to about half of this


@dataclass(frozen=True)
class Shape:
    """A solid in an object's body frame, as points on its surface.

    points: (P, 3) m, in the body frame (the frame of the trace's pos/quat).
    Build one from primitives with `Shape.union` or from mesh vertices directly.
    """

    points: NDArray[np.float64]

    @staticmethod
    def union(parts: Sequence[Primitive], offset: Sequence[float] = (0.0, 0.0, 0.0)) -> Shape:
        """The surface points of several primitives, shifted by offset (3,) m."""
        pts = np.concatenate([p.sample() for p in parts]) + np.asarray(offset, dtype=np.float64)
        return Shape(pts)

    def shifted(self, offset: Sequence[float]) -> Shape:
        return Shape(self.points + np.asarray(offset, dtype=np.float64))

    def world_points(
        self, pos: NDArray[np.float64], quat: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """(P, 3) m, the surface placed at body position pos (3,) and quat (4,) w-x-y-z."""
        return self.points @ quat_to_matrix(quat).T + pos


@dataclass(frozen=True)
class Primitive:
    """One simple solid: form "box" (half sizes), "cylinder" (radius, half
    height; axis along its z), "sphere" (radius), "capsule" (radius, half
    length of the cylinder part) or "ellipsoid" (semi-axes); placed at pos (3,)
    m with quat (4,) w-x-y-z in the body frame."""

    form: Literal["box", "cylinder", "sphere", "capsule", "ellipsoid"]
    size: tuple[float, float, float]
    pos: tuple[float, float, float] = (0.0, 0.0, 0.0)
    quat: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)

    def sample(self) -> NDArray[np.float64]:
        """(P, 3) m, surface points in the body frame, about 4 mm apart."""
        a, b, c = self.size
        if self.form == "sphere":
            pts = _sphere(a)
        elif self.form == "ellipsoid":
            pts = _sphere(1.0) * np.array([a, b, c])
        elif self.form == "cylinder":
            pts = _cylinder(a, b)
        elif self.form == "capsule":
            caps = _sphere(a)
            pts = np.concatenate(
                [_cylinder(a, b), caps + np.array([0.0, 0.0, b]), caps - np.array([0.0, 0.0, b])]
            )
        else:
            pts = _box(a, b, c)
        return np.asarray(pts @ quat_to_matrix(np.asarray(self.quat)).T + self.pos)


def quat_to_matrix(quat: NDArray[np.float64]) -> NDArray[np.float64]:
    """(3, 3) rotation matrix of a w-x-y-z quaternion (normalised here)."""
    w, x, y, z = np.asarray(quat, dtype=np.float64) / np.linalg.norm(quat)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def axis_tilt(quat: NDArray[np.float64]) -> float:
    """rad in [0, pi]: angle between the body z-axis and world +z (0 = upright)."""
    zz = float(quat_to_matrix(quat)[2, 2])
    return math.acos(max(-1.0, min(1.0, zz)))


def yaw_of_axis(quat: NDArray[np.float64]) -> float:
    """rad in (-pi, pi]: heading of the body z-axis projected onto the table
    (anticlockwise from world +x); meaningful when the object lies on its side."""
    r = quat_to_matrix(quat)
    return math.atan2(float(r[1, 2]), float(r[0, 2]))


def surface_gap(
    a: Shape,
    pos_a: NDArray[np.float64],
    quat_a: NDArray[np.float64],
    b: Shape,
    pos_b: NDArray[np.float64],
    quat_b: NDArray[np.float64],
) -> float:
    """m >= 0: the smallest distance between points of the two sampled surfaces
    (about 0 when touching; exact to about half the sampling spacing of 4 mm)."""
    return math.sqrt(_closest_d2(a.world_points(pos_a, quat_a), b.world_points(pos_b, quat_b)))


_PAIRS_PER_BLOCK = 1 << 18
"""Point pairs whose squared distances are held at once (2 MB of float64)."""
_BOUND_SLACK = 1e-9
"""Relative margin by which a point's lower bound must exceed the best squared distance
found before the point is left out: far above the rounding of either (a few ulps)."""


def _closest_d2(pa: NDArray[np.float64], pb: NDArray[np.float64]) -> float:
    """m^2, the least squared distance between a point of pa (P, 3) and one of pb (Q, 3),
    each pair's as (dx^2 + dy^2) + dz^2 in float64 (so the result is the brute-force
    minimum, bit for bit). Points that cannot be in the closest pair are left out first:
    a pair's distance is at least a point's distance to the other set's bounding box, so
    a point whose bound exceeds the squared distance of a pair already measured is
    dropped."""
    if len(pa) == 0 or len(pb) == 0:
        return math.inf
    if len(pa) > len(pb):
        pa, pb = pb, pa
    probe = pa[:: max(1, len(pa) // 16)]
    best = _brute_d2(probe, pb)
    for _ in range(2):
        pb = pb[_box_d2(pb, pa) <= best * (1 + _BOUND_SLACK)]
        pa = pa[_box_d2(pa, pb) <= best * (1 + _BOUND_SLACK)]
    return min(best, _brute_d2(pa, pb))


def _box_d2(points: NDArray[np.float64], others: NDArray[np.float64]) -> NDArray[np.float64]:
    """(N,) m^2, each point's squared distance to the bounding box of others (M, 3);
    +inf for every point when others is empty."""
    if len(others) == 0:
        return np.full(len(points), math.inf)
    lo, hi = others.min(axis=0), others.max(axis=0)
    out = np.maximum(np.maximum(lo - points, points - hi), 0.0)
    d2: NDArray[np.float64] = (out * out).sum(axis=1)
    return d2


def _brute_d2(pa: NDArray[np.float64], pb: NDArray[np.float64]) -> float:
    """m^2, the least squared distance over all pairs, (dx^2 + dy^2) + dz^2 each."""
    if len(pa) == 0 or len(pb) == 0:
        return math.inf
    ax, ay, az = (np.ascontiguousarray(pa[:, k, None]) for k in range(3))
    bx, by, bz = (np.ascontiguousarray(pb[None, :, k]) for k in range(3))
    best = math.inf
    step = max(1, _PAIRS_PER_BLOCK // len(pb))
    for k in range(0, len(pa), step):
        rows = slice(k, k + step)
        d = ax[rows] - bx
        d2 = d * d
        d = ay[rows] - by
        d2 += d * d
        d = az[rows] - bz
        d2 += d * d
        best = min(best, float(d2.min()))
    return best


def _count(length: float) -> int:
    return max(2, math.ceil(length / _SPACING) + 1)


def _box(hx: float, hy: float, hz: float) -> NDArray[np.float64]:
    xs = np.linspace(-hx, hx, _count(2 * hx))
    ys = np.linspace(-hy, hy, _count(2 * hy))
    zs = np.linspace(-hz, hz, _count(2 * hz))
    faces = []
    for fixed, (u, v) in ((0, (ys, zs)), (1, (xs, zs)), (2, (xs, ys))):
        uu, vv = (g.ravel() for g in np.meshgrid(u, v))
        half = (hx, hy, hz)[fixed]
        for sign in (-1.0, 1.0):
            cols = [uu, vv]
            cols.insert(fixed, np.full_like(uu, sign * half))
            faces.append(np.stack(cols, axis=1))
    return np.unique(np.concatenate(faces), axis=0)


def _cylinder(r: float, hz: float) -> NDArray[np.float64]:
    n_around = _count(2 * math.pi * r)
    ang = np.linspace(0.0, 2 * math.pi, n_around, endpoint=False)
    zs = np.linspace(-hz, hz, _count(2 * hz))
    aa, zz = (g.ravel() for g in np.meshgrid(ang, zs))
    side = np.stack([r * np.cos(aa), r * np.sin(aa), zz], axis=1)
    caps = []
    for rr in np.linspace(0.0, r, _count(r))[:-1]:
        k = max(1, _count(2 * math.pi * rr) - 1)
        a = np.linspace(0.0, 2 * math.pi, k, endpoint=False)
        for z in (-hz, hz):
            caps.append(np.stack([rr * np.cos(a), rr * np.sin(a), np.full_like(a, z)], axis=1))
    return np.concatenate([side, *caps])


def _sphere(r: float) -> NDArray[np.float64]:
    n = max(20, math.ceil(4 * math.pi * r * r / _SPACING**2))
    i = np.arange(n) + 0.5
    phi = np.arccos(1 - 2 * i / n)
    theta = math.pi * (1 + 5**0.5) * i
    return r * np.stack(
        [np.cos(theta) * np.sin(phi), np.sin(theta) * np.sin(phi), np.cos(phi)], axis=1
    )
