"""Oriented 3-D boxes from a mask, a depth image and a calibrated camera.

The yaw convention is defined here once. A gripper pose's yaw is about +z,
anticlockwise positive; at yaw 0 the fingers close along the world x-axis, and
at yaw theta they close along (cos theta, sin theta). A side of a box whose
direction is at angle theta is therefore grasped *across* (one finger at each
end of that side, squeezing along it) by commanding yaw theta. Box3D prints
both sides' angles in that sense; `side_yaw` converts a direction to it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import ArrayLike, NDArray

from trajgen.angles import fold
from trajgen.perception.camera import Camera

__all__ = ["Box3D", "BoxFitParams", "fit_box", "points_to_box", "side_yaw"]


def side_yaw(dx: float, dy: float) -> float:
    """The gripper yaw (rad, in [-pi/2, pi/2)) whose fingers close along the world
    direction (dx, dy); that is the yaw to command to grasp across a side with
    this direction."""
    if dx == 0.0 and dy == 0.0:
        raise ValueError("a side direction must be non-zero")
    return fold(math.atan2(dy, dx))


@dataclass(frozen=True)
class Box3D:
    """An object's box, upright, its footprint a rectangle on the table plane: the
    one box type of perception, the tasks' scripted references and the baselines.

    center: (x, y, z) m, the box centre in the world (z halfway between the
    bottom and the top). width: m, the shorter horizontal side; length: m, the
    longer one (width <= length always). height: m, top_z - bottom_z.
    yaw_width / yaw_length: rad in [-pi/2, pi/2), the direction angle of the
    width side / length side, anticlockwise about +z from world +x: command
    yaw_width to close the fingers across the width.
    n_points: the points the box was fitted to (0 for a box read back from the
    printout). fill: area of the points' convex hull over the rectangle's area
    (about 1 for a box, pi/4 for a disc), None when unknown (the printout does not
    carry it); `round` tells a footprint whose yaw means nothing.
    """

    center: tuple[float, float, float]
    width: float
    length: float
    height: float
    yaw_width: float
    yaw_length: float
    n_points: int = 0
    fill: float | None = None

    @property
    def top_z(self) -> float:
        """m, the box's top."""
        return self.center[2] + self.height / 2

    @property
    def bottom_z(self) -> float:
        """m, the box's bottom (the surface it stands on)."""
        return self.center[2] - self.height / 2

    @property
    def round(self) -> bool:
        """A near-circular footprint (a can, a ball): every yaw grasps it alike
        and its yaw cannot be tracked. False when the fill is unknown."""
        return self.fill is not None and self.fill < 0.86 and self.width > 0.9 * self.length

    def corners(self) -> NDArray[np.float64]:
        """(4, 2) footprint corners (x, y) m, anticlockwise."""
        c = np.asarray(self.center[:2])
        w = np.array([math.cos(self.yaw_width), math.sin(self.yaw_width)]) * self.width / 2
        ln = np.array([math.cos(self.yaw_length), math.sin(self.yaw_length)]) * self.length / 2
        if w[0] * ln[1] - w[1] * ln[0] < 0:
            ln = -ln
        return np.stack([c - w - ln, c + w - ln, c + w + ln, c - w + ln])


@dataclass(frozen=True)
class BoxFitParams:
    """How masks are cleaned and boxes fitted.

    table_z: m, the table top (the bottom of every box seen from above).
    min_pixels: fewer valid pixels than this after cleaning is "not found".
    speck_fraction: connected parts of a mask smaller than this fraction of its
    largest part are specks (stray pixels, bleed) and dropped.
    pixel_pad: fraction of one pixel footprint added to each side length, the
    expected shortfall of the outermost pixel centres from the true edge.
    min_height: m, points lower than the box's bottom + min_height are bleed from
    the surface below and dropped (unless that would leave fewer than min_pixels).
    ring_px: px, the width of the band just outside a mask whose depth tells the
    surface the object stands on (its bottom, see fit_box).
    support_percentile: the percentile of that band's heights taken as the surface:
    low, so a band that also touches a taller neighbour still finds the table.
    """

    table_z: float = 0.0
    min_pixels: int = 3
    speck_fraction: float = 0.05
    pixel_pad: float = 0.5
    min_height: float = 0.002
    ring_px: int = 3
    support_percentile: float = 25.0


DEFAULT_PARAMS = BoxFitParams()


def _clean_mask(
    mask: NDArray[np.bool_], params: BoxFitParams
) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """Rows and columns of the mask's pixels with specks removed."""
    m8 = mask.view(np.uint8) if mask.dtype == np.bool_ else (mask != 0).astype(np.uint8)
    x0, y0, w, h = cv2.boundingRect(m8)
    if w == 0 or h == 0:
        empty = np.empty(0, dtype=np.intp)
        return empty, empty
    crop = np.ascontiguousarray(m8[y0 : y0 + h, x0 : x0 + w])
    n, labels, stats, _ = cv2.connectedComponentsWithStats(crop, connectivity=8)
    if n > 2:
        areas = stats[1:, cv2.CC_STAT_AREA]
        keep = np.zeros(n, dtype=bool)
        keep[1:] = areas >= params.speck_fraction * areas.max()
        rows, cols = np.nonzero(keep[labels])
    else:
        rows, cols = np.nonzero(crop)
    return rows + y0, cols + x0


def points_to_box(
    points: ArrayLike,
    pixel_size: float = 0.0,
    params: BoxFitParams = DEFAULT_PARAMS,
    bottom_z: float | None = None,
) -> Box3D | None:
    """The box of world points (N, 3) m seen from above: the minimum-area
    rectangle of their (x, y), the top at their highest z, the bottom at
    bottom_z (m; default the table, params.table_z). pixel_size: m, one pixel's
    footprint (for the edge padding). None when fewer than params.min_pixels
    finite points remain."""
    p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    return _box_of_finite(p[np.isfinite(p).all(axis=1)], pixel_size, params, bottom_z)


def _box_of_finite(
    p: NDArray[np.float64], pixel_size: float, params: BoxFitParams, bottom_z: float | None
) -> Box3D | None:
    if p.shape[0] < params.min_pixels:
        return None
    floor = params.table_z if bottom_z is None else max(params.table_z, bottom_z)
    above = p[:, 2] >= floor + params.min_height
    n_above = int(np.count_nonzero(above))
    if params.min_pixels <= n_above < p.shape[0]:
        p = p[above]
    # The rectangle of the hull is the rectangle of the points; the hull also gives `fill`.
    hull = cv2.convexHull(p[:, :2].astype(np.float32))
    rect = cv2.minAreaRect(hull)
    hull_area = float(cv2.contourArea(hull))
    corners = cv2.boxPoints(rect).astype(np.float64)
    # Centre from the corners in float64: minAreaRect's own centre is float32.
    centre = corners.mean(axis=0)
    s1 = corners[1] - corners[0]
    s2 = corners[2] - corners[1]
    l1, l2 = math.hypot(s1[0], s1[1]), math.hypot(s2[0], s2[1])
    pad = params.pixel_pad * pixel_size
    if l1 <= l2:
        width, length, short_dir, long_dir = l1, l2, s1, s2
    else:
        width, length, short_dir, long_dir = l2, l1, s2, s1
    if width < 1e-9:
        short_dir = np.array([-long_dir[1], long_dir[0]])
    if length < 1e-9:
        short_dir, long_dir = np.array([1.0, 0.0]), np.array([0.0, 1.0])
    yaw_w = side_yaw(float(short_dir[0]), float(short_dir[1]))
    top = max(float(p[:, 2].max()), params.table_z)
    bottom = min(floor, top)
    return Box3D(
        center=(float(centre[0]), float(centre[1]), (top + bottom) / 2),
        width=width + pad,
        length=length + pad,
        height=top - bottom,
        yaw_width=yaw_w,
        yaw_length=fold(yaw_w + math.pi / 2),
        n_points=int(p.shape[0]),
        fill=hull_area / (l1 * l2) if l1 * l2 > 0 else 1.0,
    )


def fit_box(
    mask: ArrayLike,
    depth: ArrayLike,
    camera: Camera,
    params: BoxFitParams = DEFAULT_PARAMS,
) -> Box3D | None:
    """The box of the object under `mask`.

    mask: (H, W) bool (or 0/non-zero). depth: (H, W) m along the optical axis,
    NaN/<= 0 invalid. Specks are dropped; None (not found) when fewer than
    params.min_pixels pixels with valid depth remain, so an empty or 1-2 pixel
    mask never becomes a box.

    A camera above the table sees an object's top, not its bottom. The top is the
    highest point under the mask; the bottom is the surface the object stands on,
    read from the depth in a band params.ring_px wide just outside the mask (its
    params.support_percentile-th height, never below the table): the table for an
    object on the table, the bottle's shoulder for its cap, the plate for what lies
    on it. So height spans the object (or part) itself.
    """
    m = np.asarray(mask)
    d = np.asarray(depth)
    shape = (camera.height, camera.width)
    if m.shape != shape or d.shape != shape:
        raise ValueError(
            f"mask {m.shape} and depth {d.shape} must both be (height, width) = {shape}"
        )
    if m.dtype != np.bool_:
        m = m != 0
    rows, cols = _clean_mask(np.ascontiguousarray(m), params)
    if rows.size < params.min_pixels:
        return None
    z = d[rows, cols].astype(np.float64)
    ok = np.isfinite(z) & (z > 0)
    if ok.sum() < params.min_pixels:
        return None
    rows, cols, z = rows[ok], cols[ok], z[ok]
    points = camera.deproject_pixels(cols, rows, z)
    support = _support_z(rows, cols, d, camera, params)
    return _box_of_finite(points, camera.ground_sample(float(z.mean())), params, support)


def _support_z(
    rows: NDArray[np.intp],
    cols: NDArray[np.intp],
    depth: NDArray[np.generic],
    camera: Camera,
    params: BoxFitParams,
) -> float | None:
    """m, the height of the surface seen just around the mask's pixels (rows,
    cols); None when the band around it has no valid depth."""
    r = params.ring_px
    h, w = depth.shape
    r0, r1 = max(0, int(rows.min()) - r), min(h, int(rows.max()) + r + 1)
    c0, c1 = max(0, int(cols.min()) - r), min(w, int(cols.max()) + r + 1)
    inside = np.zeros((r1 - r0, c1 - c0), dtype=np.uint8)
    inside[rows - r0, cols - c0] = 1
    grown = cv2.dilate(inside, np.ones((2 * r + 1, 2 * r + 1), dtype=np.uint8))
    ring_r, ring_c = np.nonzero(grown & (1 - inside))
    if ring_r.size == 0:
        return None
    z = depth[ring_r + r0, ring_c + c0].astype(np.float64)
    ok = np.isfinite(z) & (z > 0)
    if not ok.any():
        return None
    heights = camera.deproject_heights(ring_c[ok] + c0, ring_r[ok] + r0, z[ok])
    return _percentile(heights, params.support_percentile)


def _percentile(values: NDArray[np.float64], q: float) -> float:
    """The q-th percentile (0-100) of finite values (N,), N >= 1, as np.percentile's
    default "linear" method gives it, bit for bit: the order statistics either side of
    (N - 1) * q / 100 and numpy's interpolation between them (from the upper one when
    the fraction is at least a half), without np.percentile's general-case overhead."""
    n = values.size
    at = (n - 1) * (q / 100)
    lo = min(max(math.floor(at), 0), n - 1)
    hi = min(lo + 1, n - 1)
    part = np.partition(values, (lo, hi))
    a, b = float(part[lo]), float(part[hi])
    frac = at - lo
    step = b - a
    return b - step * (1 - frac) if frac >= 0.5 else a + step * frac
