"""Detections as the episode record keeps them (typed boxes, not the printout text)."""

from __future__ import annotations

from trajgen.agent.record import DetectedBox
from trajgen.perception import Box3D

__all__ = ["detected_box"]


def detected_box(query: str, name: str, box: Box3D | None) -> DetectedBox:
    """The record's entry for the detection printed as name for query (None box: the
    camera saw too little of it to fit one)."""
    return DetectedBox(query=query, name=name, box=box)
