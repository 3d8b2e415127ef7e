"""Kinds for the articulated and deformable tasks (bottle cap, toaster, charger, lamp, ...)."""

from __future__ import annotations

from trajgen.sim.shapes import ObjectKind

__all__ = ["FIXTURE_KINDS"]

FIXTURE_KINDS: tuple[ObjectKind, ...] = ()
