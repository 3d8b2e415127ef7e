"""Kinds for the tool-use and motion-shape tasks (pen, spoon, mustard bottle, plate, ...)."""

from __future__ import annotations

from trajgen.sim.shapes import ObjectKind

__all__ = ["TOOL_KINDS"]

TOOL_KINDS: tuple[ObjectKind, ...] = ()
