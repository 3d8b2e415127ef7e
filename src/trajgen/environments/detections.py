"""Detections as the episode record keeps them (typed boxes, not the printout text), and
as an attempt's track table follows them."""

from __future__ import annotations

from collections.abc import Iterable

from trajgen.agent.record import DetectedBox
from trajgen.perception import Box3D, Detection

__all__ = ["NO_TRACKS", "detected_box", "track_new"]

NO_TRACKS = "No object was detected in this attempt, so there are no tracks."
"""The track table of an attempt in which nothing was detected."""


def detected_box(query: str, name: str, box: Box3D | None) -> DetectedBox:
    """The record's entry for the detection printed as name for query (None box: the
    camera saw too little of it to fit one)."""
    return DetectedBox(query=query, name=name, box=box)


def track_new(tracked: list[Detection], found: Iterable[Detection]) -> None:
    """Add to tracked each detection of found that is not tracked yet: an object found
    again under another name ("object 2", "can": the same segment ids) is tracked once."""
    for d in found:
        if all(d.name != k.name and (not d.seg_ids or d.seg_ids != k.seg_ids) for k in tracked):
            tracked.append(d)
