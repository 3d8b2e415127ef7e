"""The track table the success check reads: written from Tracks, and parsed back.

Two formats, one per EpisodeConfig.track mode:

paper (format_paper_tracks): what the authors' judge read. Per tracked object its
positions [x, y, z] then its orientations, one value per frame it was seen in, 3
decimals, nothing else: no sizes, no times, no top face, no gripper, no cap. Which
frames (every 20th rendered while the arm moved) is the environment's choice
(trajgen.environments.motion_frames).

dense (format_tracks; a named addition): per tracked object the table prints its
size, then its positions, then its orientations, 3 decimals. Rows are
chosen adaptively instead of every n-th frame: of the frames recorded at the
episode's tracking rate, a row is kept wherever the motion starts, stops or
turns, so that joining the kept rows by straight lines reproduces every frame
within POSITION_TOL_M (each of x, y, z, top) and YAW_TOL_RAD. Rows are added
greedily, the frame farthest from the line through the rows kept so far first
(a Douglas-Peucker split on the values at each frame's time), so a turning point
of a shake or the start of a push is kept before any row on a straight stretch.
The first and last frame, and the frames where an object appears or disappears,
are always kept.

Budget per object: at most MAX_POSITION_ROWS position rows and MAX_YAW_ROWS
orientation rows, i.e. at most about 2,600 characters (a position row is 41
characters, an orientation row 19), about 650 tokens at 4 characters per token
(up to ~1,000 with tokenizers that split every digit). A track that needs more
rows than the budget keeps its largest turns and is marked as such in its
header.

`parse_track_table` reads either format back: the one parser of these tables, used by
the table-only judges of the tasks. A paper table has no times: its rows' t is their
number (0, 1, 2, ...; a row per 20 poses of motion), and size and top are NaN.
"""

from __future__ import annotations

import itertools
import math
import re
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from trajgen.perception.tracking import Track, Tracks

__all__ = [
    "GRIPPER_NOTE",
    "MAX_POSITION_ROWS",
    "MAX_YAW_ROWS",
    "PAPER_HEADER",
    "POSITION_TOL_M",
    "YAW_TOL_RAD",
    "TableTrack",
    "format_paper_tracks",
    "format_tracks",
    "parse_track_table",
    "select_rows",
]

POSITION_TOL_M = 0.003
"""m: between two kept rows, every frame lies within this of the straight line joining them."""
YAW_TOL_RAD = 0.02
"""rad: the same for orientations."""
MAX_POSITION_ROWS = 48
"""Position rows per object at most."""
MAX_YAW_ROWS = 24
"""Orientation rows per object at most."""

_INTRO = (
    "Tracked objects ({source}). t: s since the attempt began. Positions: x, y, z of the "
    "centre of the object's box and top, the z of its top face, m. Orientations: the "
    "angle of the object's width side about z, rad. A row is shown wherever the motion "
    "starts, stops or turns: between two rows the object moved in a straight line "
    "(within {pos_mm:.0f} mm, {yaw:.2f} rad)."
)


def select_rows(
    time: NDArray[np.float64],
    values: NDArray[np.float64],
    tol: NDArray[np.float64] | float,
    max_rows: int,
) -> tuple[list[int], bool]:
    """(indices of the rows to print for one series in time order, whether they
    reproduce every frame within tol).

    time: (T,) s. values: (T, k), NaN where unknown (a row with any NaN breaks
    the series: the first and last frame of a gap and of a run are always kept). tol: (k,) or
    scalar, in the values' units. max_rows: rows to add at most (>= 2); the
    first and last frames and the gap edges are kept even beyond it.
    """
    if max_rows < 2:
        raise ValueError(f"max_rows must be >= 2 (first and last row); got {max_rows}")
    n = time.size
    if n == 0:
        return [], True
    vals = values.reshape(n, -1)
    scale = np.broadcast_to(np.asarray(tol, dtype=np.float64), (vals.shape[1],))
    known: NDArray[np.bool_] = np.asarray(np.isfinite(vals).all(axis=1))
    runs = _runs(known)
    keep = {0, n - 1}
    for a, b in [*runs, *_runs(np.logical_not(known))]:
        keep.update((a, b))
    while True:
        best, best_err = -1, 1.0
        for a, b in runs:
            inside = sorted(k for k in keep if a <= k <= b)
            for lo, hi in itertools.pairwise(inside):
                if hi - lo < 2:
                    continue
                i, err = _worst(time, vals, scale, lo, hi)
                if err > best_err:
                    best, best_err = i, err
        if best < 0:
            return sorted(keep), True
        if len(keep) >= max_rows:
            return sorted(keep), False
        keep.add(best)


def _runs(known: NDArray[np.bool_]) -> list[tuple[int, int]]:
    out: list[tuple[int, int]] = []
    start: int | None = None
    for i, k in enumerate(known):
        if k and start is None:
            start = i
        if not k and start is not None:
            out.append((start, i - 1))
            start = None
    if start is not None:
        out.append((start, known.size - 1))
    return out


def _worst(
    time: NDArray[np.float64],
    vals: NDArray[np.float64],
    scale: NDArray[np.float64],
    lo: int,
    hi: int,
) -> tuple[int, float]:
    t = time[lo : hi + 1]
    span = time[hi] - time[lo]
    w = (t - time[lo]) / span if span > 0 else np.linspace(0.0, 1.0, t.size)
    line = vals[lo] + w[:, None] * (vals[hi] - vals[lo])
    err = (np.abs(vals[lo : hi + 1] - line) / scale).max(axis=1)
    k = int(np.argmax(err))
    return lo + k, float(err[k])


def _f(v: float) -> str:
    if not math.isfinite(v):
        return "-"
    r = round(v, 3)
    return f"{(r if r != 0 else 0.0):.3f}"


def _size(tr: Track) -> str:
    if not math.isfinite(tr.width):
        return "size unknown"
    return f"width {_f(tr.width)}, length {_f(tr.length)}, height {_f(tr.height)} (m)"


GRIPPER_NOTE = "end effector (from the robot's joint readings, not the camera)"


def _position_values(tr: Track) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(values the rows are chosen on, their tolerances)."""
    if tr.closed is not None:
        vals = np.column_stack([tr.position, tr.closed.astype(np.float64)])
        tol = np.array([POSITION_TOL_M] * 3 + [0.1])  # keeps both sides of every change
    elif np.isfinite(tr.top_z).any():
        vals, tol = np.column_stack([tr.position, tr.top_z]), np.full(4, POSITION_TOL_M)
    else:
        vals, tol = tr.position.copy(), np.full(3, POSITION_TOL_M)
    vals[~tr.found] = np.nan
    return vals, tol


def format_tracks(
    tracks: Tracks,
    *,
    max_position_rows: int = MAX_POSITION_ROWS,
    max_yaw_rows: int = MAX_YAW_ROWS,
) -> str:
    """The success check's table: per object its size, positions, then orientations.

    Positions: t (s), x, y, z (box centre, m), top (box top z, m); orientations: t,
    rotation (rad about z, unwrapped). '-' marks an unknown value; a frame where
    the object was not seen prints 'not visible'.
    """
    lines = [_INTRO.format(source=tracks.source, pos_mm=POSITION_TOL_M * 1000, yaw=YAW_TOL_RAD)]
    if any(tr.closed is not None for tr in tracks.tracks):
        lines[0] += (
            " The gripper's positions are the point midway between its fingertips; fingers: "
            "closed or open; its orientation is its rotation about z."
        )
    for tr in tracks.tracks:
        lines.extend(_object_lines(tr, max_position_rows, max_yaw_rows))
    return "\n".join(lines)


def _kept(rows: list[int], frames: int, whole: bool) -> str:
    text = f"{len(rows)} of {frames} frames"
    return text if whole else text + "; row budget reached, the smallest turns left out"


def _object_lines(tr: Track, max_pos: int, max_yaw: int) -> list[str]:
    lines = [f"{tr.name}: {GRIPPER_NOTE if tr.closed is not None else _size(tr)}"]
    if not tr.found.any():
        return [*lines, "  not visible in any frame"]
    pos, tol = _position_values(tr)
    rows, whole = select_rows(tr.time, pos, tol, max_pos)
    last = "top" if tr.closed is None else "fingers"
    lines.append(f"  positions ({_kept(rows, tr.time.size, whole)}):")
    lines.append(f"  {'t':>6} {'x':>7} {'y':>7} {'z':>7} {last:>7}")
    for i in rows:
        if not tr.found[i]:
            lines.append(f"  {tr.time[i]:>6.2f} not visible")
            continue
        cells = [f"{_f(v):>7}" for v in tr.position[i]]
        if tr.closed is None:
            cells.append(f"{_f(float(tr.top_z[i])):>7}")
        else:
            cells.append(f"{'closed' if tr.closed[i] else 'open':>7}")
        lines.append(f"  {tr.time[i]:>6.2f} " + " ".join(cells))
    if tr.round:
        lines.append("  orientations: not observable (round footprint)")
        return lines
    yaw = np.where(tr.found, tr.yaw, np.nan)
    rows, whole = select_rows(tr.time, yaw[:, None], YAW_TOL_RAD, max_yaw)
    lines.append(f"  orientations ({_kept(rows, tr.time.size, whole)}):")
    lines.append(f"  {'t':>6} {'rotation':>8}")
    for i in rows:
        text = "not visible" if not tr.found[i] else f"{_f(float(tr.yaw[i])):>8}"
        lines.append(f"  {tr.time[i]:>6.2f} {text}")
    return lines


PAPER_HEADER = "positions and orientations over the trajectory"
"""What follows an object's name in the paper format's table ("can 2: " + PAPER_HEADER)."""


def _row(values: NDArray[np.float64]) -> str:
    return "[" + ", ".join(_f(float(v)) for v in values) + "]"


def format_paper_tracks(tracks: Tracks) -> str:
    """The paper's table: per object, its positions [x, y, z] (box centre, m) and then its
    orientations (rad about z, unwrapped) at each sample it was seen in; a round
    object's orientation is not observable and its list is empty."""
    lines: list[str] = []
    for tr in tracks.tracks:
        seen = np.flatnonzero(tr.found)
        yaws = [] if tr.round else [i for i in seen if math.isfinite(float(tr.yaw[i]))]
        lines.append(f"{tr.name}: {PAPER_HEADER}")
        lines.append("Positions:")
        lines.extend(_row(tr.position[i]) for i in seen)
        lines.append("Orientations:")
        lines.append(_row(tr.yaw[yaws]))
        lines.append("")
    return "\n".join(lines).rstrip("\n")


@dataclass(frozen=True)
class TableTrack:
    """One object as the table shows it.

    name: as printed ("can 2"; "gripper" for the robot's end effector). width,
    length, height: m (NaN when unknown). positions: (N, 5) [t s, x m, y m, z m,
    top m], rows where it was seen (NaN for '-'; top is NaN for the gripper).
    orientations: (M, 2) [t s, rotation rad]; empty when round (round=True).
    hidden: (K,) s, the times of rows that said 'not visible'. visible: seen at all.
    fingers: (N,) 1.0 closed / 0.0 open per position row for the gripper, NaN for an
    object. gripper: this is the robot's own end effector.
    """

    name: str
    width: float
    length: float
    height: float
    positions: NDArray[np.float64]
    orientations: NDArray[np.float64]
    hidden: NDArray[np.float64]
    round: bool
    visible: bool
    fingers: NDArray[np.float64]
    gripper: bool = False

    @property
    def t(self) -> NDArray[np.float64]:
        return self.positions[:, 0]

    @property
    def x(self) -> NDArray[np.float64]:
        return self.positions[:, 1]

    @property
    def y(self) -> NDArray[np.float64]:
        return self.positions[:, 2]

    @property
    def z(self) -> NDArray[np.float64]:
        return self.positions[:, 3]

    @property
    def top(self) -> NDArray[np.float64]:
        return self.positions[:, 4]

    @property
    def rotation(self) -> NDArray[np.float64]:
        return self.orientations[:, 1]

    def first(self) -> NDArray[np.float64]:
        """[t, x, y, z, top] of the first row where it was seen."""
        return np.asarray(self.positions[0], dtype=np.float64)

    def last(self) -> NDArray[np.float64]:
        """[t, x, y, z, top] of the last row where it was seen."""
        return np.asarray(self.positions[-1], dtype=np.float64)


_NUM = r"-?\d+(?:\.\d+)?|-"
_HEAD = re.compile(
    rf"^(?P<name>\S.*?): (?:width (?P<w>{_NUM}), length (?P<l>{_NUM}), height "
    rf"(?P<h>{_NUM}) \(m\)|size unknown|(?P<gripper>{re.escape(GRIPPER_NOTE)}))$"
)
_ROW = re.compile(r"^\s+(?P<t>-?\d+\.\d+)\s+(?P<rest>.*)$")
_PAPER_HEAD = re.compile(rf"^(?P<name>\S.*?): {re.escape(PAPER_HEADER)}$")
_LIST = re.compile(r"^\[(?P<values>[^\[\]]*)\]$")


def _num(s: str) -> float:
    return float("nan") if s == "-" else float(s)


@dataclass
class _Building:
    name: str
    size: tuple[float, float, float]
    pos: list[list[float]] = field(default_factory=list)
    yaw: list[list[float]] = field(default_factory=list)
    hidden: list[float] = field(default_factory=list)
    round: bool = False
    visible: bool = True
    fingers: list[float] = field(default_factory=list)
    gripper: bool = False
    paper: bool = False

    def done(self) -> TableTrack:
        return TableTrack(
            name=self.name,
            width=self.size[0],
            length=self.size[1],
            height=self.size[2],
            positions=np.array(self.pos, dtype=np.float64).reshape(-1, 5),
            orientations=np.array(self.yaw, dtype=np.float64).reshape(-1, 2),
            hidden=np.array(self.hidden, dtype=np.float64),
            round=self.round,
            visible=self.visible and (bool(self.pos) or not self.paper),
            fingers=np.array(self.fingers, dtype=np.float64),
            gripper=self.gripper,
        )


def parse_track_table(text: str) -> dict[str, TableTrack]:
    """Every object of a table written by format_tracks (found anywhere in text), by name."""
    done: list[TableTrack] = []
    cur: _Building | None = None
    section = ""
    for line in text.splitlines():
        paper = _PAPER_HEAD.match(line)
        if paper:
            if cur is not None:
                done.append(cur.done())
            cur, section = _Building(paper.group("name"), (math.nan,) * 3, paper=True), ""
            continue
        if cur is not None and cur.paper:
            section = _paper_line(cur, section, line.strip())
            continue
        head = _HEAD.match(line)
        if head:
            if cur is not None:
                done.append(cur.done())
            size = tuple(_num(head.group(k)) if head.group(k) else math.nan for k in "wlh")
            cur, section = _Building(head.group("name"), size), ""  # type: ignore[arg-type]
            cur.gripper = head.group("gripper") is not None
            continue
        if cur is None:
            continue
        stripped = line.strip()
        row = _ROW.match(line)
        if stripped.startswith("positions"):
            section = "pos"
        elif stripped.startswith("orientations"):
            section = "yaw"
            cur.round = "not observable" in stripped
        elif stripped == "not visible in any frame":
            cur.visible = False
        elif row is not None:
            _add_row(cur, section, float(row.group("t")), row.group("rest").split())
        elif stripped and not stripped.startswith("t "):
            done.append(cur.done())
            cur = None
    if cur is not None:
        done.append(cur.done())
    return {t.name: t for t in done}


def _paper_line(cur: _Building, section: str, line: str) -> str:
    """Read one line of a paper-format object into cur; returns the section it is in."""
    if line in ("Positions:", "Orientations:"):
        return "pos" if line == "Positions:" else "yaw"
    found = _LIST.match(line)
    if found is None:
        return section
    values = [_num(v.strip()) for v in found.group("values").split(",") if v.strip()]
    if section == "pos" and len(values) == 3:
        cur.pos.append([float(len(cur.pos)), *values, math.nan])
        cur.fingers.append(math.nan)
    elif section == "yaw":
        cur.yaw.extend([float(i), v] for i, v in enumerate(values, len(cur.yaw)))
    return section


def _add_row(cur: _Building, section: str, t: float, rest: list[str]) -> None:
    if rest == ["not", "visible"]:
        if section == "pos":
            cur.hidden.append(t)
    elif section == "pos" and len(rest) in (3, 4):
        fingers = {"closed": 1.0, "open": 0.0}.get(rest[-1], math.nan)
        if len(rest) == 4 and math.isfinite(fingers):
            rest = [*rest[:3], "-"]
        vals = [_num(v) for v in rest] + [math.nan] * (4 - len(rest))
        cur.pos.append([t, *vals])
        cur.fingers.append(fingers)
    elif section == "yaw" and len(rest) == 1:
        cur.yaw.append([t, _num(rest[0])])
