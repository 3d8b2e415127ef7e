"""Object tracks over an episode (the table the success check reads is in track_table).

`track` follows every detected instance through recorded frames the way a
camera pipeline would: per frame, the instance's mask (the simulator's ids, as
a video segmenter would propagate it) and the rendered depth give a box. The
object is taken as rigid: its height is the one measured in the first frame it
was seen, so a lifted object's centre z follows its top (z = top - height / 2)
instead of being pinned to the table. Yaw is the direction of the side that was
the width side when first seen, unwrapped across frames by choosing, of the
four equivalent angles yaw + k * pi / 2, the one closest to the previous value
(so rotations of less than 45 degrees between two frames are followed).
`track_from_trace` is the cheaper alternative from simulator state. A BoxMemo
passed to `track` keeps the boxes it fitted, so frames tracked again (an attempt's
table is printed for the judge, then again for the record) are not fitted twice.
"""

from __future__ import annotations

import math
import weakref
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from trajgen.perception.box import DEFAULT_PARAMS, Box3D, BoxFitParams, fit_box
from trajgen.perception.camera import Camera
from trajgen.perception.segment import Detection
from trajgen.sim.types import Frame, Trace

__all__ = [
    "GRIPPER",
    "BoxMemo",
    "Track",
    "Tracks",
    "gripper_track",
    "track",
    "track_from_trace",
]

GRIPPER = "gripper"
"""The name the robot's own end effector is tracked under."""


@dataclass(frozen=True, eq=False)
class Track:
    """One object over T samples.

    name: as printed by detect_object ("can 2"). object_name: scene name.
    time: (T,) s. position: (T, 3) m, box centre (NaN where not seen).
    top_z: (T,) m (NaN where not seen or unknown). yaw: (T,) rad, unwrapped
    (NaN where not seen or when round). found: (T,) bool. width, length,
    height: m, from the first frame the object was seen (NaN if never, or when
    unknown). round: a round footprint, whose yaw is not observable.
    closed: (T,) bool, the fingers closed, for the gripper's own track (None
    for an object).
    """

    name: str
    object_name: str
    time: NDArray[np.float64]
    position: NDArray[np.float64]
    top_z: NDArray[np.float64]
    yaw: NDArray[np.float64]
    found: NDArray[np.bool_]
    width: float
    length: float
    height: float
    round: bool = False
    closed: NDArray[np.bool_] | None = None


@dataclass(frozen=True)
class Tracks:
    """All tracked objects of an episode. source: "camera" (from rendered
    depth and segmentation) or "simulator state" (ground truth)."""

    tracks: tuple[Track, ...]
    source: str

    def __getitem__(self, name: str) -> Track:
        for t in self.tracks:
            if t.name == name:
                return t
        raise KeyError(f"no track {name!r}; tracks: {[t.name for t in self.tracks]}")


def _unwrap(prev: float, yaw: float) -> float:
    return yaw + round((prev - yaw) / (math.pi / 2)) * (math.pi / 2)


def _mask(seg: NDArray[np.int32], ids: tuple[int, ...]) -> NDArray[np.bool_]:
    m: NDArray[np.bool_] = seg == ids[0]
    for extra in ids[1:]:
        m |= seg == extra
    return m


class BoxMemo:
    """The boxes `track` fitted, by frame, segment ids and fit parameters: a frame
    tracked again gets the box fitted the first time (the same Box3D). Frames are
    referred to weakly, so the memo keeps none alive; frames must not change once
    tracked (the simulator's never do)."""

    def __init__(self) -> None:
        self._boxes: dict[
            tuple[int, tuple[int, ...], BoxFitParams], tuple[weakref.ref[Frame], Box3D | None]
        ] = {}

    def __len__(self) -> int:
        """Boxes held (a box of a frame since freed may still count)."""
        return len(self._boxes)

    def box(self, frame: Frame, seg_ids: tuple[int, ...], params: BoxFitParams) -> Box3D | None:
        """The box of the segments seg_ids in frame (fit_box; None: not found)."""
        key = (id(frame), tuple(seg_ids), params)
        held = self._boxes.get(key)
        if held is not None and held[0]() is frame:
            return held[1]
        assert frame.segmentation is not None and frame.depth is not None
        cam = Camera.from_info(frame.camera)
        box = fit_box(_mask(frame.segmentation, seg_ids), frame.depth, cam, params)
        self._boxes[key] = (weakref.ref(frame), box)
        return box


def track(
    frames: Sequence[Frame],
    detections: Sequence[Detection],
    params: BoxFitParams = DEFAULT_PARAMS,
    memo: BoxMemo | None = None,
) -> Tracks:
    """Boxes of every detection in every frame (frames in time order, each
    with depth and segmentation). Detections must carry seg_ids (the
    simulator's segmenter); learned masks need a video segmenter to follow them.
    memo: boxes fitted by earlier calls, reused for the same frames (and kept for later
    ones); None fits every box afresh."""
    for d in detections:
        if not d.seg_ids:
            raise ValueError(
                f"detection {d.name!r} has no segment ids to follow across frames; track "
                "detections from SimSegmenter, or propagate learned masks with a video "
                "segmenter first"
            )
    for i, f in enumerate(frames):
        if f.depth is None or f.segmentation is None:
            raise ValueError(f"frame {i} lacks depth or segmentation; tracking needs both")
    n = len(frames)
    times = np.array([f.time for f in frames], dtype=np.float64)
    boxes_of = (memo if memo is not None else BoxMemo()).box
    out: list[Track] = []
    for det in detections:
        boxes = [boxes_of(f, det.seg_ids, params) for f in frames]
        out.append(_track_of(det, times, boxes, n))
    return Tracks(tracks=tuple(out), source="camera")


def _track_of(
    det: Detection, times: NDArray[np.float64], boxes: list[Box3D | None], n: int
) -> Track:
    position = np.full((n, 3), np.nan)
    top = np.full(n, np.nan)
    yaw = np.full(n, np.nan)
    found = np.array([b is not None for b in boxes], dtype=bool)
    first = next((b for b in boxes if b is not None), None)
    is_round = first is not None and first.round
    prev: float | None = None
    for i, b in enumerate(boxes):
        if b is None or first is None:
            continue
        position[i] = (b.center[0], b.center[1], max(b.top_z - first.height / 2, b.bottom_z))
        top[i] = b.top_z
        if not is_round:
            prev = b.yaw_width if prev is None else _unwrap(prev, b.yaw_width)
            yaw[i] = prev
    nan = float("nan")
    return Track(
        name=det.name,
        object_name=det.object_name,
        time=times,
        position=position,
        top_z=top,
        yaw=yaw,
        found=found,
        width=first.width if first else nan,
        length=first.length if first else nan,
        height=first.height if first else nan,
        round=is_round,
    )


def _yaw_of_quat(quat: NDArray[np.float64]) -> NDArray[np.float64]:
    w, x, y, z = quat[..., 0], quat[..., 1], quat[..., 2], quat[..., 3]
    return np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


def track_from_trace(trace: Trace, names: Mapping[str, str], every: int = 1) -> Tracks:
    """Ground-truth tracks from simulator state. names: printed name ->
    scene object name ({"can 1": "can_1"}). every: keep every n-th sample.
    Positions are the objects' body origins; yaw is the body's rotation about
    +z, unwrapped; sizes and tops are unknown (NaN)."""
    if every < 1:
        raise ValueError(f"every must be >= 1; got {every}")
    idx = slice(None, None, every)
    t = trace.time[idx].astype(np.float64)
    out = []
    for printed, object_name in names.items():
        j = trace.index(object_name)
        n = t.size
        out.append(
            Track(
                name=printed,
                object_name=object_name,
                time=t,
                position=trace.pos[idx, j].astype(np.float64),
                top_z=np.full(n, np.nan),
                yaw=np.unwrap(_yaw_of_quat(trace.quat[idx, j].astype(np.float64))),
                found=np.ones(n, dtype=bool),
                width=float("nan"),
                length=float("nan"),
                height=float("nan"),
            )
        )
    return Tracks(tracks=tuple(out), source="simulator state")


def gripper_track(trace: Trace, times: NDArray[np.float64]) -> Track:
    """The robot's end effector at the given times (s), from the trace the robot itself
    records (its joint readings, not the camera): tool centre point [x, y, z] m, yaw rad
    (unwrapped) and whether the fingers are closed; each time takes the last sample at
    or before it."""
    n = times.size
    if trace.time.size == 0:
        raise ValueError("the trace has no samples, so the gripper has no track")
    k = np.clip(np.searchsorted(trace.time, times + 1e-9, side="right") - 1, 0, None)
    return Track(
        name=GRIPPER,
        object_name=GRIPPER,
        time=times.astype(np.float64),
        position=trace.tcp[k, :3].astype(np.float64),
        top_z=np.full(n, np.nan),
        yaw=np.unwrap(trace.tcp[k, 3].astype(np.float64)),
        found=np.ones(n, dtype=bool),
        width=float("nan"),
        length=float("nan"),
        height=float("nan"),
        closed=trace.gripper_closed[k].astype(bool),
    )
