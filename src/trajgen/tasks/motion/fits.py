"""Geometric measures of drawn and waved paths: circle and star fits, reversals, sweeps.

Paths are (T, 2) or (T, 3) arrays of points in m (world frame). The star fit
places a five-pointed star template (position, scale, rotation) on the path
by grid search and coordinate refinement, so a circle or a pentagon, which
pass a Chamfer threshold alone, still fail the vertex-coverage test.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "CircleFit",
    "StarFit",
    "chamfer",
    "fit_circle",
    "fit_star",
    "path_length",
    "reversals",
    "star_outline",
    "swept_angle",
    "width_of",
]

STAR_INNER_RATIO = math.sin(math.radians(18)) / math.sin(math.radians(54))
"""Inner / outer radius of a regular five-pointed star (pentagram outline), ~0.382."""


@dataclass(frozen=True)
class CircleFit:
    """centre: (x, y) m. radius: m. rms: m, RMS distance of the points from the circle."""

    centre: tuple[float, float]
    radius: float
    rms: float


@dataclass(frozen=True)
class StarFit:
    """The best-placed star template.

    centre: (x, y) m. outer_radius: m, centre to a point. rotation: rad of the first
    point from +x. chamfer: m, mean of the two mean nearest distances (path to
    template, template to path). worst_template_gap: m, the largest distance from a
    template point (corners included) to the path.
    """

    centre: tuple[float, float]
    outer_radius: float
    rotation: float
    chamfer: float
    worst_template_gap: float


def fit_circle(points: NDArray[np.float64]) -> CircleFit:
    """Least-squares (Kasa) circle through (T, 2) points; needs at least 3."""
    p = np.asarray(points, dtype=np.float64)[:, :2]
    if len(p) < 3:
        raise ValueError(f"a circle fit needs at least 3 points, got {len(p)}")
    a = np.column_stack([2 * p[:, 0], 2 * p[:, 1], np.ones(len(p))])
    b = (p**2).sum(axis=1)
    (cx, cy, c), *_ = np.linalg.lstsq(a, b, rcond=None)
    r = math.sqrt(max(0.0, float(c) + cx * cx + cy * cy))
    d = np.hypot(p[:, 0] - cx, p[:, 1] - cy) - r
    return CircleFit((float(cx), float(cy)), r, float(np.sqrt((d**2).mean())))


def swept_angle(points: NDArray[np.float64], centre: tuple[float, float]) -> float:
    """rad, the absolute net angle the points turn about centre (unwrapped)."""
    p = np.asarray(points, dtype=np.float64)
    if len(p) < 2:
        return 0.0
    ang = np.unwrap(np.arctan2(p[:, 1] - centre[1], p[:, 0] - centre[0]))
    return float(abs(ang[-1] - ang[0]))


def path_length(points: NDArray[np.float64]) -> float:
    """m, the summed length of the segments between consecutive points."""
    p = np.asarray(points, dtype=np.float64)
    return float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum()) if len(p) > 1 else 0.0


def reversals(values: NDArray[np.float64], hysteresis: float, first: float | None = None) -> int:
    """How many times a 1-D signal turns back by at least `hysteresis` from its
    running extreme (the first departure from the start is not a reversal; a turn
    smaller than `hysteresis` is noise). first: the least first departure from the
    start that sets the direction (default `hysteresis`; half of it for a motion that
    starts from the middle of its swing, as a shake about where it was held does)."""
    v = np.asarray(values, dtype=np.float64)
    if len(v) < 2:
        return 0
    depart = hysteresis if first is None else first
    count = 0
    direction = 0  # +1 rising, -1 falling, 0 not yet moved by `depart`
    extreme = float(v[0])
    for x in (float(y) for y in v[1:]):
        if direction == 0:
            if abs(x - extreme) >= depart:
                direction, extreme = (1 if x > extreme else -1), x
        elif (x - extreme) * direction > 0:
            extreme = x
        elif abs(x - extreme) >= hysteresis:
            count += 1
            direction, extreme = -direction, x
    return count


def width_of(points: NDArray[np.float64]) -> float:
    """m, the largest distance between any two of the (T, 2) points."""
    p = np.asarray(points, dtype=np.float64)[:, :2]
    if len(p) < 2:
        return 0.0
    if len(p) > 400:
        p = p[np.linspace(0, len(p) - 1, 400).astype(int)]
    d = p[:, None, :] - p[None, :, :]
    return float(np.sqrt((d**2).sum(axis=2)).max())


def star_outline(
    centre: tuple[float, float],
    outer_radius: float,
    rotation: float,
    per_edge: int = 12,
    pentagram: bool = False,
) -> NDArray[np.float64]:
    """(10 * per_edge, 2) m: points along a five-pointed star's outline, corners included
    (every per_edge-th point is a corner, points first); with pentagram, along the five
    lines joining every second point instead (the star drawn in one stroke)."""
    if pentagram:
        k5 = np.arange(6) * 2
        ang5 = rotation + k5 * 2 * math.pi / 5
        pts = np.column_stack(
            [centre[0] + outer_radius * np.cos(ang5), centre[1] + outer_radius * np.sin(ang5)]
        )
        t5 = np.arange(2 * per_edge)[:, None] / (2 * per_edge)
        return np.concatenate([pts[i] + t5 * (pts[i + 1] - pts[i]) for i in range(5)])
    k = np.arange(10)
    ang = rotation + k * math.pi / 5
    rad = np.where(k % 2 == 0, outer_radius, outer_radius * STAR_INNER_RATIO)
    corners = np.column_stack([centre[0] + rad * np.cos(ang), centre[1] + rad * np.sin(ang)])
    t = np.arange(per_edge)[:, None] / per_edge
    edges = [corners[i] + t * (corners[(i + 1) % 10] - corners[i]) for i in range(10)]
    return np.concatenate(edges)


def chamfer(a: NDArray[np.float64], b: NDArray[np.float64]) -> tuple[float, float]:
    """(symmetric Chamfer distance, largest distance from a point of b to a), m, between
    the points a (N, k) and b (M, k)."""
    return _chamfer([a[:, c, None] for c in range(a.shape[1])], b)


def _chamfer(a_columns: list[NDArray[np.float64]], b: NDArray[np.float64]) -> tuple[float, float]:
    """chamfer, with a given as its columns (each (N, 1)). Squared distances are summed
    column by column, in order, and the square root taken of the nearest only: the
    distances of the sum over the differences' squares, bit for bit (a square root is
    monotonic, so the nearest root is the root of the nearest)."""
    d = a_columns[0] - b[None, :, 0]
    d2 = d * d
    for c in range(1, b.shape[1]):
        d = a_columns[c] - b[None, :, c]
        d2 += d * d
    a_to_b = np.sqrt(d2.min(axis=1))
    b_to_a = np.sqrt(d2.min(axis=0))
    return float((a_to_b.mean() + b_to_a.mean()) / 2), float(b_to_a.max())


def fit_star(points: NDArray[np.float64]) -> StarFit:
    """The star placement minimising the Chamfer distance to (T, 2) points, over both
    templates (the outline and the pentagram); the better fit is returned."""
    a = _fit_star(points, pentagram=False)
    b = _fit_star(points, pentagram=True)
    return a if a.chamfer <= b.chamfer else b


def _fit_star(points: NDArray[np.float64], pentagram: bool) -> StarFit:
    p = np.asarray(points, dtype=np.float64)[:, :2]
    if len(p) < 10:
        raise ValueError(f"a star fit needs at least 10 points, got {len(p)}")
    if len(p) > 300:
        p = p[np.linspace(0, len(p) - 1, 300).astype(int)]
    lo, hi = p.min(axis=0), p.max(axis=0)
    c0 = (lo + hi) / 2
    r0 = max(1e-3, float(np.hypot(*(hi - lo))) / 2 / 1.0)

    columns = [np.ascontiguousarray(p[:, c, None]) for c in range(2)]

    def cost(x: NDArray[np.float64]) -> float:
        tpl = star_outline((x[0], x[1]), x[2], x[3], per_edge=6, pentagram=pentagram)
        return _chamfer(columns, tpl)[0]

    best = np.array([c0[0], c0[1], r0, 0.0])
    best_c = math.inf
    for rot in np.linspace(0.0, 2 * math.pi / 5, 24, endpoint=False):
        for scale in (0.8, 0.9, 1.0, 1.1):
            x = np.array([c0[0], c0[1], r0 * scale, rot])
            c = cost(x)
            if c < best_c:
                best, best_c = x, c
    steps = np.array([0.005, 0.005, 0.005, 0.05])
    for _ in range(60):
        improved = False
        for k in range(4):
            for sign in (1.0, -1.0):
                x = best.copy()
                x[k] += sign * steps[k]
                c = cost(x)
                if c < best_c:
                    best, best_c, improved = x, c, True
        if not improved:
            steps /= 2
            if steps[0] < 1e-4:
                break
    tpl = star_outline((best[0], best[1]), best[2], best[3], pentagram=pentagram)
    ch, worst = chamfer(p, tpl)
    return StarFit((float(best[0]), float(best[1])), float(best[2]), float(best[3]), ch, worst)
