"""What the model saw and planned, as geometry of the rendered scene.

An OverlayTimeline collects, keyed by simulated time, what the episode did: the boxes
detect_object printed, the poses of each executed trajectory, the gripper (sampled
while the world steps) and, at the end, both verdicts. draw() turns the state at one
time (an OverlayFrame) into MuJoCo user geoms of an mjvScene - wireframe boxes with
labels, polylines, a marker, a caption strip - so the same picture appears in the video,
the live viewer and stills. Simulated time restarts at a re-plan's reset; each attempt
is one epoch of the timeline, and a follower moves to the next epoch when time goes
back.
"""

from __future__ import annotations

import itertools
import math
import textwrap
import threading
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import cv2
import mujoco
import numpy as np
from numpy.typing import NDArray

from trajgen.errors import InvalidValueError
from trajgen.sim.types import CameraInfo
from trajgen.text import shown

__all__ = [
    "OVERLAYS",
    "BoxMark",
    "OverlayFrame",
    "OverlayTimeline",
    "Painter",
    "Text",
    "draw",
    "draw_texts",
    "fade",
    "parse_overlays",
    "simplified",
    "step_colour",
]

OVERLAYS = ("boxes", "path", "gripper", "caption")
"""The overlays that can be switched on and off, in drawing order."""

MAX_PATH_POINTS = 300
"""Executed-path points drawn at most (older samples are thinned evenly)."""
PATH_TOLERANCE = 0.001
"""m a drawn path may depart from the points it was sampled at (simplified()): a third of
a pixel in the 480x360 video, while each segment drawn costs a draw call."""
SIMPLIFY_PASSES = 12
"""Passes of simplified() (each drops at most every other point)."""
_BOX_COLOURS = ((0.1, 0.9, 1.0), (1.0, 0.55, 0.1), (0.7, 1.0, 0.2), (1.0, 0.3, 0.7),
                (0.6, 0.5, 1.0), (1.0, 1.0, 0.3))  # fmt: skip
EXECUTED_RGBA = (1.0, 0.15, 0.85, 1.0)
"""Colour of the executed gripper path (magenta)."""
OPEN_RGBA = (0.1, 0.9, 0.2, 0.9)
CLOSED_RGBA = (0.95, 0.1, 0.1, 0.9)
CAPTION_CHARS = 48
"""Characters per caption line (fits a 480 px wide view)."""
_CAPTION_LINE = 0.075
"""Caption line height as a fraction of the image height."""


def parse_overlays(text: str) -> tuple[str, ...]:
    """ "boxes,path" -> ("boxes", "path"); "all" -> every overlay; "none" or "" -> ()."""
    words = [w.strip() for w in text.split(",") if w.strip()]
    if words in ([], ["none"]):
        return ()
    if words == ["all"]:
        return OVERLAYS
    bad = [w for w in words if w not in OVERLAYS]
    if bad:
        raise InvalidValueError(
            f"unknown overlay {', '.join(bad)}; valid: a comma list of {', '.join(OVERLAYS)}, "
            "or all, or none"
        )
    return tuple(o for o in OVERLAYS if o in words)


def caption_lines(text: str, width: int = CAPTION_CHARS) -> list[str]:
    """text as caption lines: ASCII only (MuJoCo's font has no other characters), control
    characters as visible escapes (trajgen.text.shown), wrapped at width characters."""
    ascii_text = shown(text.replace("\u00b7", "|")).encode("ascii", "replace").decode()
    return textwrap.wrap(ascii_text, width) or [""]


def step_colour(fraction: float) -> tuple[float, float, float, float]:
    """RGBA of a planned pose at fraction (0 = first pose, 1 = last): blue to yellow."""
    f = min(1.0, max(0.0, fraction))
    return (0.15 + 0.85 * f, 0.35 + 0.55 * f, 1.0 - 0.9 * f, 1.0)


@dataclass(frozen=True)
class BoxMark:
    """A detected box as printed: label, centre (m), width <= length and height (m),
    yaw_length (rad) the direction of the length side."""

    label: str
    center: tuple[float, float, float]
    width: float
    length: float
    height: float
    yaw_length: float


@dataclass(frozen=True)
class OverlayFrame:
    """The overlays at one time. planned: (N, 3) m, the current trajectory's poses;
    executed: (M, 3) m, the gripper's path this attempt; gripper: its position (m), or
    None before the first sample; caption: lines of text."""

    boxes: tuple[BoxMark, ...] = ()
    planned: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 3)))
    planned_done: int = 0
    executed: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 3)))
    gripper: tuple[float, float, float] | None = None
    gripper_closed: bool = False
    gripper_width: float = 0.0
    caption: tuple[str, ...] = ()


@dataclass(frozen=True)
class Text:
    """A label to draw on the image: text at the pixel of pos (m, world), or a caption
    line (pos None)."""

    text: str
    pos: tuple[float, float, float] | None = None


@dataclass
class _Plan:
    t: float
    poses: NDArray[np.float64]
    block: int
    trajectory: int


@dataclass
class _Epoch:
    boxes: list[tuple[float, tuple[BoxMark, ...]]] = field(default_factory=list)
    plans: list[_Plan] = field(default_factory=list)
    times: list[float] = field(default_factory=list)
    points: list[tuple[float, float, float]] = field(default_factory=list)
    widths: list[float] = field(default_factory=list)
    closed: list[bool] = field(default_factory=list)
    verdicts: tuple[float, tuple[str, ...]] | None = None


def _last_at(times: Sequence[float], t: float) -> int:
    """Index of the last time <= t, or -1."""
    idx = -1
    for i, when in enumerate(times):
        if when <= t + 1e-9:
            idx = i
        else:
            break
    return idx


class OverlayTimeline:
    """The overlay events of one episode (thread-safe: the world writes, renderers read).

    title: the caption's first line (the instruction). overlays: those drawn
    (names of OVERLAYS).
    """

    def __init__(self, title: str, overlays: Sequence[str] = OVERLAYS) -> None:
        self.title = title
        self.overlays = tuple(overlays)
        self._lock = threading.Lock()
        self._epochs: list[_Epoch] = [_Epoch()]

    @property
    def epoch(self) -> int:
        """Index of the attempt being recorded."""
        return len(self._epochs) - 1

    def new_epoch(self) -> None:
        """A re-plan reset the world: simulated time starts again."""
        with self._lock:
            self._epochs.append(_Epoch())

    def boxes(self, t: float, marks: Sequence[BoxMark]) -> None:
        """At t (s) these are all the boxes detected so far this attempt."""
        with self._lock:
            self._epochs[-1].boxes.append((t, tuple(marks)))

    def plan(self, t: float, poses: NDArray[np.float64], block: int, trajectory: int) -> None:
        """At t (s) the robot starts following poses ((N, >=3) m) of code block `block`,
        its `trajectory`-th executed trajectory (both counted from 1)."""
        xyz = np.asarray(poses, dtype=np.float64)[:, :3].copy()
        with self._lock:
            self._epochs[-1].plans.append(_Plan(t, xyz, block, trajectory))

    def sample(self, t: float, xyz: Sequence[float], width: float, closed: bool) -> None:
        """The gripper at t (s): position (m), opening (m), commanded closed."""
        with self._lock:
            e = self._epochs[-1]
            e.times.append(t)
            e.points.append((float(xyz[0]), float(xyz[1]), float(xyz[2])))
            e.widths.append(width)
            e.closed.append(closed)

    def verdicts(self, t: float, lines: Sequence[str]) -> None:
        """From t (s) on, the caption shows these lines (the episode's verdicts)."""
        with self._lock:
            self._epochs[-1].verdicts = (t, tuple(lines))

    def frame(self, epoch: int, t: float) -> OverlayFrame:
        """The overlays at simulated time t (s) of attempt `epoch`."""
        with self._lock:
            e = self._epochs[min(epoch, len(self._epochs) - 1)]
            ib = _last_at([b[0] for b in e.boxes], t)
            ip = _last_at([p.t for p in e.plans], t)
            n = int(np.searchsorted(np.asarray(e.times), t + 1e-9, side="right"))
            points = np.asarray(e.points[:n], dtype=np.float64).reshape(-1, 3)
            closed = e.closed[n - 1] if n else False
            width = e.widths[n - 1] if n else 0.0
            plan = e.plans[ip] if ip >= 0 else None
            verdicts = e.verdicts if e.verdicts is not None and e.verdicts[0] <= t else None
        boxes = e.boxes[ib][1] if ib >= 0 else ()
        gripper = (
            (float(points[-1, 0]), float(points[-1, 1]), float(points[-1, 2]))
            if len(points)
            else None
        )
        done = 0
        title = self.title if epoch == 0 else f"{self.title} (attempt {epoch + 1})"
        caption = [title]
        if plan is not None:
            if len(points):
                since = points[np.asarray(e.times[:n]) >= plan.t - 1e-9]
                if len(since):
                    d = np.linalg.norm(plan.poses[None, :, :] - since[-1][None, None, :], axis=2)
                    done = int(np.argmin(d[0])) + 1
            caption.append(
                f"block {plan.block} | trajectory {plan.trajectory} | pose {done}/{len(plan.poses)}"
            )
        if verdicts is not None:
            caption = [title, *verdicts[1]]
        if len(points) > MAX_PATH_POINTS:
            keep = np.linspace(0, len(points) - 1, MAX_PATH_POINTS).round().astype(int)
            points = points[keep]
        return OverlayFrame(
            boxes=boxes,
            planned=plan.poses if plan is not None else np.zeros((0, 3)),
            planned_done=done,
            executed=points,
            gripper=gripper,
            gripper_closed=closed,
            gripper_width=width,
            caption=tuple(line for text in caption for line in caption_lines(text)),
        )

    def follower(self) -> Callable[[float], OverlayFrame]:
        """frame(t) for a renderer that sees times in order from now on: it starts at the
        current attempt and moves to the next one whenever time goes back."""
        state = {"epoch": self.epoch, "last": -math.inf}

        def at(t: float) -> OverlayFrame:
            if t < state["last"] - 1e-9:
                state["epoch"] += 1
            state["last"] = t
            return self.frame(int(state["epoch"]), t)

        return at

    def decorator(
        self, *, caption: bool = True, aspect: float = 4 / 3,
        faded: frozenset[int] = frozenset(), alpha: float = 0.35,
    ) -> Callable[[mujoco.MjvScene, float], None]:  # fmt: skip
        """A VideoWriter decorate hook drawing this timeline's overlays. caption: the
        caption strip too (for the main view); aspect: the view's width / height;
        faded: model geom ids drawn translucent (alpha), e.g. the robot's, so that it
        does not hide the table."""
        at = self.follower()
        shown = self._shown(caption)

        def decorate(scene: mujoco.MjvScene, t: float) -> None:
            if faded:
                fade(scene, faded, alpha)
            draw(scene, at(t), shown, aspect)

        return decorate

    def _shown(self, caption: bool) -> tuple[str, ...]:
        return self.overlays if caption else tuple(o for o in self.overlays if o != "caption")

    def painter(
        self, *, caption: bool = True, aspect: float = 4 / 3,
        faded: frozenset[int] = frozenset(), alpha: float = 0.35,
    ) -> Painter:  # fmt: skip
        """This timeline's overlays for one view of the video: geoms through decorate
        (as decorator() draws them, without text) and their labels and caption drawn on
        the rendered image through annotate (arguments as for decorator())."""
        shown = self._shown(caption)
        return Painter(self.follower(), shown, aspect, faded, alpha)


class Painter:
    """Overlays of one view: decorate(scene, t) adds their geoms before the view is
    rendered, annotate(image, camera, t) draws their text on the rendered image. Text
    drawn with OpenCV costs a small part of MuJoCo's labels on a software renderer
    (about 0.5 ms a label and 3.5 ms for a three-line caption, per frame)."""

    def __init__(
        self, at: Callable[[float], OverlayFrame], shown: tuple[str, ...], aspect: float,
        faded: frozenset[int], alpha: float,
    ) -> None:  # fmt: skip
        self._at = at
        self._shown = shown
        self._aspect = aspect
        self._faded = faded
        self._alpha = alpha
        self._texts: list[Text] = []

    def decorate(self, scene: mujoco.MjvScene, t: float) -> None:
        """Add the overlays' geoms at simulated time t (s) to scene."""
        if self._faded:
            fade(scene, self._faded, self._alpha)
        self._texts = []
        draw(scene, self._at(t), self._shown, self._aspect, self._texts)

    def annotate(self, image: NDArray[np.uint8], camera: CameraInfo, t: float) -> None:
        """Draw the text of the overlays last decorated (at t) on image, in place."""
        draw_texts(image, camera, self._texts)


# --- drawing ---------------------------------------------------------------------------
def _room(scene: mujoco.MjvScene, n: int) -> bool:
    return bool(scene.ngeom + n <= scene.maxgeom)


_ORIGIN = np.zeros(3)
_IDENTITY = np.eye(3).ravel()


def _line(
    scene: mujoco.MjvScene, a: NDArray[np.float64], b: NDArray[np.float64],
    rgba: Sequence[float] | NDArray[np.float32], width: float,
) -> None:  # fmt: skip
    g = scene.geoms[scene.ngeom]
    mujoco.mjv_initGeom(
        g,
        mujoco.mjtGeom.mjGEOM_LINE,
        _ORIGIN,
        _ORIGIN,
        _IDENTITY,
        np.asarray(rgba, dtype=np.float32),
    )
    mujoco.mjv_connector(g, mujoco.mjtGeom.mjGEOM_LINE, width, a, b)
    scene.ngeom += 1


def _marker(
    scene: mujoco.MjvScene, pos: Sequence[float], size: float, rgba: Sequence[float],
    label: str = "", kind: int = mujoco.mjtGeom.mjGEOM_SPHERE,
    mat: NDArray[np.float64] | None = None, sizes: Sequence[float] | None = None,
) -> None:  # fmt: skip
    g = scene.geoms[scene.ngeom]
    mujoco.mjv_initGeom(
        g,
        kind,
        np.asarray(sizes if sizes is not None else (size, size, size), dtype=np.float64),
        np.asarray(pos, dtype=np.float64),
        (np.eye(3) if mat is None else mat).ravel(),
        np.asarray(rgba, dtype=np.float32),
    )
    if label:
        g.label = label[:98]
    scene.ngeom += 1


def _box(
    scene: mujoco.MjvScene, box: BoxMark, rgb: Sequence[float], texts: list[Text] | None
) -> None:
    if not _room(scene, 13):
        return
    c, s = math.cos(box.yaw_length), math.sin(box.yaw_length)
    axis_l = np.array([c, s, 0.0]) * box.length / 2
    axis_w = np.array([-s, c, 0.0]) * box.width / 2
    up = np.array([0.0, 0.0, box.height / 2])
    centre = np.asarray(box.center, dtype=np.float64)
    corners = {
        (i, j, k): centre + i * axis_l + j * axis_w + k * up
        for i in (-1, 1) for j in (-1, 1) for k in (-1, 1)
    }  # fmt: skip
    rgba = (*rgb, 1.0)
    for (i, j, k), p in corners.items():
        for q in ((-i, j, k), (i, -j, k), (i, j, -k)):
            if q > (i, j, k):
                _line(scene, p, corners[q], rgba, 3.0)
    top = corners[(1, 1, 1)]
    _marker(scene, top, 0.004, rgba, box.label if texts is None else "")
    if texts is not None:
        label = caption_lines(box.label, width=10_000)[0]  # a model's query: shown as text
        texts.append(Text(label, (float(top[0]), float(top[1]), float(top[2]))))


def _caption(scene: mujoco.MjvScene, lines: Sequence[str], aspect: float) -> None:
    """The lines at the top left of the view (aspect: its width / height), on a dark
    strip just beyond the near plane."""
    if not lines or not _room(scene, len(lines) + 1):
        return
    cam = scene.camera[0]
    fwd = np.asarray(cam.forward, dtype=np.float64)
    up = np.asarray(cam.up, dtype=np.float64)
    right = np.cross(fwd, up)
    near = float(cam.frustum_near)
    d = near * 1.05
    s = d / near
    # a mono image is drawn from midway between the two eyes of the stereo pair
    eye = (np.asarray(cam.pos, dtype=np.float64) + np.asarray(scene.camera[1].pos)) / 2
    origin = eye + fwd * d
    top = float(cam.frustum_top) * s
    half_h = (float(cam.frustum_top) - float(cam.frustum_bottom)) * s
    half_w = (float(cam.frustum_top) - float(cam.frustum_bottom)) / 2 * aspect
    left = (float(cam.frustum_center) - half_w) * s
    full_w = 2 * half_w * s
    line_h = _CAPTION_LINE * half_h
    strip_h = line_h * (len(lines) + 0.4)
    mat = np.column_stack([right, up, -fwd])
    centre = origin + up * (top - strip_h / 2) + right * (left + full_w / 2)
    _marker(
        scene,
        centre,
        0.0,
        (0.0, 0.0, 0.0, 0.55),
        kind=mujoco.mjtGeom.mjGEOM_BOX,
        mat=mat,
        sizes=(full_w / 2, strip_h / 2, 1e-6),
    )
    for i, text in enumerate(lines):
        pos = origin + up * (top - line_h * (i + 0.85)) + right * (left + 0.012 * full_w)
        _marker(scene, pos, 0.0, (0.0, 0.0, 0.0, 0.0), text)


def simplified(points: NDArray[np.float64], tolerance: float) -> NDArray[np.intp]:
    """Indices of the points of a polyline ((N, 3) m) kept when it is drawn: interior
    points that lie within tolerance (m) of the chord between their neighbours are
    dropped, every other one per pass (so no two neighbours go at once), over at most
    SIMPLIFY_PASSES passes; the first and last points stay."""
    idx = np.arange(len(points))
    for k in range(SIMPLIFY_PASSES):
        if len(idx) <= 2:
            break
        a, b, c = points[idx[:-2]], points[idx[1:-1]], points[idx[2:]]
        chord = c - a
        length = np.linalg.norm(chord, axis=1)
        off = np.linalg.norm(np.cross(b - a, chord), axis=1) / np.maximum(length, 1e-12)
        off = np.where(length > 1e-12, off, np.linalg.norm(b - a, axis=1))
        drop = off < tolerance
        drop[(k % 2) :: 2] = False
        if not drop.any():
            if k % 2:
                break
            continue
        keep = np.ones(len(idx), dtype=bool)
        keep[1:-1][drop] = False
        idx = idx[keep]
    return idx


def fade(scene: mujoco.MjvScene, geom_ids: frozenset[int], alpha: float) -> None:
    """Make the scene's geoms of these model geom ids translucent (alpha in [0, 1])."""
    geom = int(mujoco.mjtObj.mjOBJ_GEOM)
    for i in range(scene.ngeom):
        g = scene.geoms[i]
        if g.objtype == geom and g.objid in geom_ids:
            g.rgba[3] = min(float(g.rgba[3]), alpha)


def draw(
    scene: mujoco.MjvScene, frame: OverlayFrame, overlays: Sequence[str] = OVERLAYS,
    aspect: float = 4 / 3, texts: list[Text] | None = None,
) -> None:  # fmt: skip
    """Add frame's overlays (names of OVERLAYS) to scene as user geoms; stops quietly
    when the scene has no room left. aspect: the image's width / height (for the caption).
    texts: when given, the labels and the caption are appended to it for draw_texts
    instead of being drawn by MuJoCo."""
    if "boxes" in overlays:
        for i, box in enumerate(frame.boxes):
            _box(scene, box, _BOX_COLOURS[i % len(_BOX_COLOURS)], texts)
    if "path" in overlays:
        poses = frame.planned
        n = len(poses)
        keep = simplified(poses, PATH_TOLERANCE)
        for i, j in itertools.pairwise(keep):
            if not _room(scene, 1):
                break
            _line(scene, poses[i], poses[j], step_colour(int(i) / max(1, n - 2)), 4.0)
        ex = frame.executed
        keep = simplified(ex, PATH_TOLERANCE)
        executed_rgba = np.asarray(EXECUTED_RGBA, dtype=np.float32)
        for i, j in itertools.pairwise(keep):
            if not _room(scene, 1):
                break
            _line(scene, ex[i], ex[j], executed_rgba, 2.5)
    if "gripper" in overlays and frame.gripper is not None and _room(scene, 1):
        word = "closed" if frame.gripper_closed else f"open {100 * frame.gripper_width:.0f} cm"
        label = f"gripper {word}"
        _marker(
            scene,
            frame.gripper,
            0.012,
            CLOSED_RGBA if frame.gripper_closed else OPEN_RGBA,
            label if texts is None else "",
        )
        if texts is not None:
            texts.append(Text(label, frame.gripper))
    if "caption" in overlays:
        if texts is None:
            _caption(scene, frame.caption, aspect)
        else:
            texts.extend(Text(line) for line in frame.caption)


_FONT = cv2.FONT_HERSHEY_SIMPLEX
_LABEL_SCALE = 0.4


def draw_texts(image: NDArray[np.uint8], camera: CameraInfo, texts: Sequence[Text]) -> None:
    """Draw texts on a rendered image (H, W, 3) in place: labels beside the pixel their
    point projects to through camera, white on a dark outline; caption lines on a dark
    strip across the top, as the 3D caption shows them."""
    h, w = image.shape[:2]
    caption = [t.text for t in texts if t.pos is None]
    if caption:
        line_h = _CAPTION_LINE * h
        strip = min(h, round(line_h * (len(caption) + 0.4)))
        image[:strip] = (image[:strip] * 0.45).astype(np.uint8)
        scale = line_h / 40
        for i, line in enumerate(caption):
            org = (round(0.012 * w), round(line_h * (i + 0.85)))
            cv2.putText(image, line, org, _FONT, scale, (255, 255, 255), 1, cv2.LINE_AA)
    labels = [t for t in texts if t.pos is not None]
    if not labels:
        return
    rot = camera.world_from_camera[:3, :3]
    origin = camera.world_from_camera[:3, 3]
    points = (np.asarray([t.pos for t in labels], dtype=np.float64) - origin) @ rot
    for label, (x, y, z) in zip(labels, points, strict=True):
        if z <= 1e-6:
            continue
        u, v = camera.fx * x / z + camera.cx, camera.fy * y / z + camera.cy
        if not (-w < u < 2 * w and -h < v < 2 * h):
            continue
        (tw, th), base = cv2.getTextSize(label.text, _FONT, _LABEL_SCALE, 1)
        x0, y1 = round(u) + 4, round(v) - 4
        x0, y0 = max(0, x0), max(0, y1 - th - base)
        x1, y1 = min(w, x0 + tw + 4), min(h, y1 + 2)
        if x1 > x0 and y1 > y0:
            image[y0:y1, x0:x1] = (image[y0:y1, x0:x1] * 0.4).astype(np.uint8)
        org = (x0 + 2, y1 - base)
        cv2.putText(image, label.text, org, _FONT, _LABEL_SCALE, (255, 255, 255), 1, cv2.LINE_AA)
