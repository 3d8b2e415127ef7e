"""Refusals told as the model's prompt lets them be: a refused trajectory states the
rule's limits only where the prompt variant gave them (its "workspace" addition), and
advice about chaining steps only where the prompt teaches chaining (spec ID G3)."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

from trajgen.prompts import PromptVariant
from trajgen.trajectory import Told, TrajectoryError

__all__ = ["LIMITS_ADDITION", "as_told", "told_by"]

LIMITS_ADDITION = "workspace"
"""The prompt addition that states the table height, the workspace and the safety rules."""
CHAINING_ID = "G3"
"""The spec ID of the prompt's chaining instruction (each step starts where the last ended)."""


def told_by(variant: PromptVariant) -> Told:
    """What variant's main prompt tells the model of the safety layer."""
    return Told(
        limits=LIMITS_ADDITION in variant.additions, chaining=CHAINING_ID not in variant.removed
    )


@contextmanager
def as_told(variant: PromptVariant) -> Iterator[None]:
    """A TrajectoryError raised inside is raised again stating only what variant told."""
    try:
        yield
    except TrajectoryError as exc:
        raise exc.as_told(told_by(variant)) from None
