"""The detect_object printout, written and read back in one place.

The format (PRINTOUT_FORMAT documents it for the prompt) is stable: one header
line, then one line per instance in the segmenter's left-to-right order, metres
and radians to 3 decimals. An instance whose box cannot be measured keeps its
name and gets a line saying so, so no other name shifts. `parse_printout` reads
any text holding such printouts back into the same typed results, to the
printed precision (0.0005 m / rad).
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from trajgen.perception.box import Box3D
from trajgen.perception.segment import Detection

__all__ = [
    "GENERIC_QUERY",
    "PRINTOUT_FORMAT",
    "DetectionResult",
    "format_box",
    "format_detections",
    "parse_printout",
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

PRINTED_DECIMALS = 3
"""Every number is printed to this many decimals (m, rad)."""

_NOT_MEASURABLE = "seen but not measurable"
_NOTHING = "nothing matches"


@dataclass(frozen=True, eq=False)
class DetectionResult:
    """What one detect_object call found and printed.

    query: the text asked for. detections: the instances, left to right, each
    with its box (None where it could not be measured). text: exactly what is
    printed to the model (for a parsed result, the section of text it was read
    from).
    """

    query: str
    detections: tuple[Detection, ...]
    text: str

    @property
    def boxes(self) -> tuple[Box3D | None, ...]:
        """One box per detection (same order), None where it could not be measured."""
        return tuple(d.box for d in self.detections)

    @property
    def measured(self) -> tuple[Detection, ...]:
        """The detections that have a box, in order."""
        return tuple(d for d in self.detections if d.box is not None)


def _num(value: float) -> str:
    rounded = round(value, PRINTED_DECIMALS)
    return f"{(rounded if rounded != 0 else 0.0):.{PRINTED_DECIMALS}f}"


def format_box(name: str, box: Box3D | None, table_z: float = 0.0) -> str:
    """One instance's line of the printout; z is printed no lower than table_z (m)."""
    if box is None:
        return f"{name}: {_NOT_MEASURABLE} (too few pixels with valid depth)"
    x, y, z = box.center
    return (
        f"{name}: position [{_num(x)}, {_num(y)}, {_num(max(z, table_z))}], "
        f"width {_num(box.width)}, length {_num(box.length)}, height {_num(box.height)}, "
        f"yaw_width {_num(box.yaw_width)}, yaw_length {_num(box.yaw_length)}"
    )


def format_detections(query: str, detections: tuple[Detection, ...], table_z: float = 0.0) -> str:
    """The whole printout of one detect_object call (see PRINTOUT_FORMAT). A
    detector knows only what it was asked for, so the nothing-found line names no
    objects; it suggests the general query."""
    if not detections:
        return (
            f'detect_object("{query}"): {_NOTHING}. detect_object("{GENERIC_QUERY}") '
            "finds every object on the table."
        )
    n = len(detections)
    head = f'detect_object("{query}"): {n} found' + (", left to right" if n > 1 else "")
    lines = [head + " (m, rad)"]
    lines += [format_box(d.name, d.box, table_z) for d in detections]
    return "\n".join(lines)


_HEADER = re.compile(r'detect_object\("(?P<query>[^"]*)"\): (?P<rest>[^\n]*)')
_NUM = r"(-?\d+(?:\.\d+)?)"
_MEASURED = re.compile(
    rf"^(?P<name>[^:\n]+): position \[{_NUM}, {_NUM}, {_NUM}\], width {_NUM}, length {_NUM}, "
    rf"height {_NUM}, yaw_width {_NUM}, yaw_length {_NUM}\s*$",
    re.MULTILINE,
)
_UNMEASURED = re.compile(rf"^(?P<name>[^:\n]+): {_NOT_MEASURABLE}\b", re.MULTILINE)


def _measured(m: re.Match[str]) -> tuple[int, Detection]:
    x, y, z, width, length, height, yaw_w, yaw_l = (float(m.group(i)) for i in range(2, 10))
    box = Box3D((x, y, z), width, length, height, yaw_w, yaw_l)
    return m.start(), Detection(m.group("name").strip(), box=box)


def parse_printout(text: str) -> list[DetectionResult]:
    """Every detect_object printout in `text` (model feedback, a record's output),
    in order, each with its instances in printed order: the boxes as printed (to
    PRINTED_DECIMALS decimals; no mask, n_points 0, fill unknown), None for an
    instance seen but not measurable, no instances where nothing matched."""
    heads = list(_HEADER.finditer(text))
    out: list[DetectionResult] = []
    for k, h in enumerate(heads):
        end = heads[k + 1].start() if k + 1 < len(heads) else len(text)
        body = text[h.end() : end]
        found: list[tuple[int, Detection]] = []
        if _NOTHING not in h.group("rest"):
            found = [_measured(m) for m in _MEASURED.finditer(body)]
            found += [
                (m.start(), Detection(m.group("name").strip())) for m in _UNMEASURED.finditer(body)
            ]
        dets = tuple(d for _, d in sorted(found, key=lambda f: f[0]))
        out.append(DetectionResult(h.group("query"), dets, text[h.start() : end].rstrip("\n")))
    return out
