"""detect_object: segment a query in a frame, fit boxes, print them for the model.

The printed format (PRINTOUT_FORMAT documents it for the prompt) is stable:
one header line, then one line per instance in the segmenter's left-to-right
order, metres and radians to 3 decimals. An instance whose box cannot be
measured keeps its name and gets a line saying so, so no other name shifts.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from trajgen.perception.box import DEFAULT_PARAMS, Box3D, BoxFitParams, fit_box
from trajgen.perception.camera import Camera
from trajgen.perception.segment import Detection, Segmenter, SimSegmenter
from trajgen.sim.types import Frame

__all__ = [
    "GENERIC_QUERY",
    "PRINTOUT_FORMAT",
    "DetectionResult",
    "detect",
    "format_box",
    "format_detections",
]

GENERIC_QUERY = "objects"
"""The query the nothing-found line suggests: it returns every object on the table."""

PRINTOUT_FORMAT = """\
detect_object(query) prints one header line and then one line per instance found, ordered
left to right (increasing x), metres and radians to 3 decimals:
  <name>: position [x, y, z], width W, length L, height H, yaw_width A, yaw_length B
- name: the query's object (singular), numbered "can 1", "can 2", ... when several match;
  a general query ("objects", "everything") names them "object 1", "object 2", ...
- position: the centre of the object's box; z is halfway between its bottom and its top, so
  the top is at z + H / 2 (at 2 * z for an object standing on the table).
- width: the shorter horizontal side; length: the longer one (width <= length). height: from
  the surface the object stands on (the table, or the object under it) to its top.
- yaw_width: the gripper yaw that closes the fingers along the width (grasps the object across
  its narrow side, the usual grasp); yaw_length: the yaw that closes them along the length.
  Both are in [-1.571, 1.571) (a gripper turned by pi gives the same grasp); at yaw 0 the
  fingers close along the x-axis.
An instance that is seen but cannot be measured prints "<name>: seen but not measurable
(...)". When nothing matches, one line says so."""


@dataclass(frozen=True, eq=False)
class DetectionResult:
    """What one detect_object call found and printed.

    query: the text asked for. detections: the instances, left to right.
    boxes: one per detection (same order), None where it could not be measured.
    text: exactly what is printed to the model.
    """

    query: str
    detections: tuple[Detection, ...]
    boxes: tuple[Box3D | None, ...]
    text: str


def _num(value: float) -> str:
    rounded = round(value, 3)
    return f"{(rounded if rounded != 0 else 0.0):.3f}"


def format_box(name: str, box: Box3D | None, table_z: float = 0.0) -> str:
    """One instance's line of the printout."""
    if box is None:
        return f"{name}: seen but not measurable (too few pixels with valid depth)"
    x, y, z = box.center
    return (
        f"{name}: position [{_num(x)}, {_num(y)}, {_num(max(z, table_z))}], "
        f"width {_num(box.width)}, length {_num(box.length)}, height {_num(box.height)}, "
        f"yaw_width {_num(box.yaw_width)}, yaw_length {_num(box.yaw_length)}"
    )


def format_detections(
    query: str,
    detections: tuple[Detection, ...],
    boxes: tuple[Box3D | None, ...],
    table_z: float = 0.0,
) -> str:
    """The whole printout of one detect_object call (see PRINTOUT_FORMAT). A
    detector knows only what it was asked for, so the nothing-found line names no
    objects; it suggests the general query."""
    if not detections:
        return (
            f'detect_object("{query}"): nothing matches. detect_object("{GENERIC_QUERY}") '
            "finds every object on the table."
        )
    n = len(detections)
    head = f'detect_object("{query}"): {n} found' + (", left to right" if n > 1 else "")
    lines = [head + " (m, rad)"]
    lines += [format_box(d.name, b, table_z) for d, b in zip(detections, boxes, strict=True)]
    return "\n".join(lines)


def detect(
    frame: Frame,
    query: str,
    segmenter: Segmenter | None = None,
    params: BoxFitParams = DEFAULT_PARAMS,
    measure: Callable[[Detection], Box3D | None] | None = None,
) -> DetectionResult:
    """Segment `query` in `frame` (default: SimSegmenter), fit one box per
    instance from the frame's depth, and build the printout. measure: where the
    boxes come from instead of the depth (e.g. the simulator's ground truth,
    trajgen.perception.truth.true_box); the printout is the same."""
    if frame.depth is None and measure is None:
        raise ValueError("detect needs a frame rendered with depth")
    seg = segmenter if segmenter is not None else SimSegmenter()
    detections = tuple(seg.segment(frame, query))
    if measure is not None:
        boxes = tuple(measure(d) for d in detections)
    else:
        assert frame.depth is not None
        camera = Camera.from_info(frame.camera)
        boxes = tuple(fit_box(d.mask, frame.depth, camera, params) for d in detections)
    text = format_detections(query, detections, boxes, params.table_z)
    return DetectionResult(query, detections, boxes, text)
