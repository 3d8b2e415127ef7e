"""Seeing an episode: overlays drawn in the rendered scene, a live viewer, stills."""

from trajgen.viz.overlays import (
    OVERLAYS,
    BoxMark,
    OverlayFrame,
    OverlayTimeline,
    draw,
    parse_overlays,
    step_colour,
)

__all__ = [
    "OVERLAYS",
    "BoxMark",
    "OverlayFrame",
    "OverlayTimeline",
    "draw",
    "parse_overlays",
    "step_colour",
]
