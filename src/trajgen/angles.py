"""Angles about the vertical, in one convention: rad, anticlockwise positive.

wrap: any angle to [-pi, pi), the yaw of a pose. fold: to [-pi/2, pi/2), for
shapes symmetric under a half turn (a box's footprint, a two-finger grasp).
Both are exact (math.remainder rounds nothing); only the upper end moves to the lower.
"""

from __future__ import annotations

import math

__all__ = ["fold", "wrap"]


def wrap(angle: float) -> float:
    """angle (rad) wrapped to [-pi, pi)."""
    out = math.remainder(angle, 2 * math.pi)
    return -math.pi if out >= math.pi else out


def fold(angle: float) -> float:
    """angle (rad) folded by half turns to [-pi/2, pi/2)."""
    out = math.remainder(angle, math.pi)
    return -math.pi / 2 if out >= math.pi / 2 else out
