"""Detections as the episode record keeps them (typed boxes, not the printout text)."""

from __future__ import annotations

from trajgen.agent.record import DetectedBox
from trajgen.perception import Box3D

__all__ = ["detected_box"]


def detected_box(query: str, name: str, box: Box3D | None) -> DetectedBox:
    """The record's entry for the detection printed as name for query (None sizes: the
    camera saw too little of it to fit a box)."""
    if box is None:
        return DetectedBox(query=query, name=name)
    x, y, z = box.center
    return DetectedBox(
        query=query, name=name, center=(float(x), float(y), float(z)), width=box.width,
        length=box.length, height=box.height, yaw_width=box.yaw_width,
        yaw_length=box.yaw_length,
    )  # fmt: skip
