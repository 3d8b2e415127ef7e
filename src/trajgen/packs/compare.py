"""Two runs of one episode side by side: the first place where they differ.

Verdicts, end reasons, model replies and every other text the model wrote are compared
exactly, as are counts (tokens, turns, indices). Measured values (floats: the ground
truth's measured values, simulated times, boxes, call results) and the numbers inside
printed output (detections, track tables, errors) are equal within TOLERANCE: MuJoCo's
results depend on the CPU's floating-point paths (vector width, fused multiply-add) and
on the libraries' builds, and contact-rich motion carries a last-bit difference into
millimetres (the same seed measured 0.068 m on one machine and 0.066 m on an AMD EPYC).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Any

from trajgen.agent.record import EpisodeRecord
from trajgen.text import shown

__all__ = [
    "ABS_TOLERANCE",
    "REL_TOLERANCE",
    "Divergence",
    "first_divergence",
    "first_text_change",
    "within",
]

ABS_TOLERANCE = 0.005
"""Measured values may differ by this much (m, rad or s; 5 mm, about 0.3 deg, 5 ms)
plus REL_TOLERANCE of the larger one: above the 2 mm seen between CPUs, below the task
checks' centimetre margins."""
REL_TOLERANCE = 0.02

_EXACT = frozenset(
    {
        "reply",
        "verdict",
        "end_reason",
        "summary",
        "code",
        "role",
        "name",
        "query",
        "kind",
        "error_type",
        "label",
        "detail",
        "sha256",
        "file",
        "task_id",
        "instruction",
        "llm",
        "backend",
        "success",
        "success_ground_truth",
        "success_model",
        "truncated",
        "worker_restarted",
        "scripted_reference",
    }
)
"""Fields whose text (or flag) must match exactly: the model's own words and verdicts."""
_SKIP = frozenset(
    {"spec", "video", "images", "stills", "git_commit", "git_dirty", "capped_from_chars"}
)
"""Fields that name where and by which code a run was made, or the pictures kept beside
its record, not what happened."""
_NUMBER = re.compile(r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?")
_ATTEMPT_ORDER = (
    "turns",
    "detections",
    "tracks",
    "judgement",
    "ground_truth",
    "summary",
    "end_reason",
    "sim_time_s",
    "detected",
    "messages",
    "index",
)
_TURN_ORDER = ("reply", "blocks", "feedback", "tokens", "index")
_EPISODE_ORDER = ("attempts", "success_ground_truth", "success_model", "end_reason", "turns")


@dataclass(frozen=True)
class Divergence:
    """Where two runs first differ: where (e.g. "attempt 0, turn 1: reply"), and each
    run's value there (shortened, control characters escaped)."""

    where: str
    recorded: str
    replayed: str

    def text(self) -> str:
        return f"{self.where}: recorded {self.recorded}, replayed {self.replayed}"


def within(a: float, b: float) -> bool:
    """Whether a and b are equal within ABS_TOLERANCE + REL_TOLERANCE * max(|a|, |b|)."""
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    return abs(a - b) <= ABS_TOLERANCE + REL_TOLERANCE * max(abs(a), abs(b))


def _short(value: Any) -> str:
    text = shown(repr(value))
    return text if len(text) <= 80 else text[:77] + "..."


def _around(a: str, b: str) -> tuple[str, str]:
    """a and b shortened to where they first differ (a little before it, some after)."""
    i = next((n for n, (x, y) in enumerate(zip(a, b, strict=False)) if x != y), min(len(a), len(b)))
    start = max(0, i - 20)

    def cut(text: str) -> str:
        part = text[start : i + 40]
        said = shown(repr(part))
        return ("..." if start else "") + said + ("..." if len(text) > i + 40 else "")

    return cut(a), cut(b)


def _texts_match(a: str, b: str) -> bool:
    """Equal apart from numbers, and each number within the tolerance."""
    if a == b:
        return True
    if _NUMBER.split(a) != _NUMBER.split(b):
        return False
    na, nb = _NUMBER.findall(a), _NUMBER.findall(b)
    return len(na) == len(nb) and all(
        within(float(x), float(y)) for x, y in zip(na, nb, strict=True)
    )


def _label(path: tuple[str | int, ...]) -> str:
    """("attempts", 0, "turns", 1, "reply") -> "attempt 0, turn 1: reply"."""
    said: list[str] = []
    field = []
    i = 0
    while i < len(path):
        key = path[i]
        nxt = path[i + 1] if i + 1 < len(path) else None
        if isinstance(key, str) and isinstance(nxt, int):
            said.append(f"{key.removesuffix('s')} {nxt}")
            i += 2
            continue
        field.append(str(key))
        i += 1
    where = ", ".join(said)
    return f"{where}: {'.'.join(field)}" if where and field else where or ".".join(field)


def _diff(a: Any, b: Any, path: tuple[str | int, ...], exact: bool) -> Divergence | None:
    here = _label(path)
    if isinstance(a, dict) and isinstance(b, dict):
        return _diff_dict(a, b, path, exact)
    if isinstance(a, list) and isinstance(b, list):
        for i, (x, y) in enumerate(zip(a, b, strict=False)):
            found = _diff(x, y, (*path, i), exact)
            if found is not None:
                return found
        if len(a) != len(b):
            return Divergence(f"{here} (how many)", str(len(a)), str(len(b)))
        return None
    if isinstance(a, bool) or isinstance(b, bool) or a is None or b is None:
        same = a is b or a == b
    elif isinstance(a, float) or isinstance(b, float):
        same = (
            isinstance(a, int | float)
            and isinstance(b, int | float)
            and (a == b if exact else within(float(a), float(b)))
        )
    elif isinstance(a, str) and isinstance(b, str):
        same = a == b if exact else _texts_match(a, b)
    else:
        same = a == b
    if same:
        return None
    if isinstance(a, str) and isinstance(b, str):
        return Divergence(here, *_around(a, b))
    return Divergence(here, _short(a), _short(b))


def _diff_dict(
    a: dict[str, Any], b: dict[str, Any], path: tuple[str | int, ...], exact: bool
) -> Divergence | None:
    last = path[-2] if len(path) >= 2 else None
    order = (
        _EPISODE_ORDER
        if not path
        else _ATTEMPT_ORDER
        if last == "attempts"
        else _TURN_ORDER
        if last == "turns"
        else ()
    )
    keys = [k for k in order if k in a or k in b]
    keys += [k for k in (*a, *b) if k not in keys and k not in _SKIP]
    assistant = a.get("role") == "assistant"  # a message the model wrote: its words exact
    for key in dict.fromkeys(keys):
        if key not in a or key not in b:
            return Divergence(_label((*path, key)), _short(a.get(key)), _short(b.get(key)))
        strict = exact or key in _EXACT or (assistant and key == "content")
        found = _diff(a[key], b[key], (*path, key), strict)
        if found is not None:
            return found
    return None


def first_divergence(
    recorded: EpisodeRecord, replayed: EpisodeRecord, *, prefix: bool = False
) -> Divergence | None:
    """The first difference between two runs of an episode (attempts and turns in order,
    then the episode's totals and verdicts; times, transport, provenance and file names
    left out); None when they agree. prefix: compare only what the replay got through (its
    attempts and, in its last attempt, its turns), for a replay cut short."""
    a, b = recorded.without_timings(), replayed.without_timings()
    if prefix:
        n = len(b["attempts"])
        if n == 0:
            return None
        a_att, b_att = a["attempts"][:n], b["attempts"]
        done = _diff(a_att[:-1], b_att[:-1], ("attempts",), False)
        if done is not None:
            return done
        k = len(b_att[-1]["turns"])
        return _diff(
            a_att[-1]["turns"][:k], b_att[-1]["turns"], ("attempts", n - 1, "turns"), False
        )
    return _diff_dict(a, b, (), False)


def first_text_change(recorded: EpisodeRecord, replayed: EpisodeRecord) -> Divergence | None:
    """The first text sent to the model (a message of an attempt, or the track table the
    judge reads when the replay got as far as the judge) that is not exactly the recorded
    one, over what the replay got through; None when all are. A change within the
    tolerance still changes the next request, which a replay-only cache cannot answer."""
    for i, (a, b) in enumerate(zip(recorded.attempts, replayed.attempts, strict=False)):
        for j, (ma, mb) in enumerate(zip(a.messages, b.messages, strict=False)):
            if (ma.content, ma.images) != (mb.content, mb.images):
                return Divergence(
                    f"attempt {i}, message {j}: content", *_around(ma.content, mb.content)
                )
        judged = len(b.turns) == len(a.turns)  # the replay reached the judge's request
        if judged and a.tracks is not None and b.tracks is not None and a.tracks != b.tracks:
            return Divergence(f"attempt {i}: tracks", *_around(a.tracks, b.tracks))
    return None
