"""The time budget of the block an API handler runs for (parent side).

A handler runs in the parent, where the sandbox cannot kill it; a long one
(a 5000-pose trajectory, a gripper toggled in a loop) must stop itself. While a
handler runs, `current_budget()` says which block it serves and by when that
block must end; a handler that steps a simulation checks it per step
(`check_budget`) and raises BlockLimitError when the time is up. The budget is
a context variable, set around each call, so concurrent episodes in threads
each see their own.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass

__all__ = ["BlockLimitError", "CallBudget", "budget_scope", "check_budget", "current_budget"]


class BlockLimitError(TimeoutError):
    """A handler stopped because its block used up its wall time (or another per-block limit)."""


@dataclass(frozen=True)
class CallBudget:
    """What the block a handler serves may still use.

    owner: identifies the sandbox (or runner) whose block this is. block: its
    number there, so a handler can tell one block from the next. deadline:
    time.monotonic() s by which the block must end. limit_s: the block's whole
    wall-time limit, s (for messages).
    """

    owner: int
    block: int
    deadline: float
    limit_s: float

    def left_s(self) -> float:
        """s until the deadline (negative once it has passed)."""
        return self.deadline - time.monotonic()


_CURRENT: ContextVar[CallBudget | None] = ContextVar("trajgen_call_budget", default=None)


def current_budget() -> CallBudget | None:
    """The budget of the block the running handler serves; None outside a sandbox call."""
    return _CURRENT.get()


@contextmanager
def budget_scope(budget: CallBudget) -> Iterator[CallBudget]:
    """Make budget the current one for the code inside the with-block."""
    token = _CURRENT.set(budget)
    try:
        yield budget
    finally:
        _CURRENT.reset(token)


def check_budget(what: str) -> None:
    """Raise BlockLimitError when the current block's deadline has passed.

    what: the action that is stopped, for the message (e.g. "execute_trajectory()").
    """
    budget = _CURRENT.get()
    if budget is not None and time.monotonic() > budget.deadline:
        raise BlockLimitError(
            f"{what} was stopped: this code block reached its limit of {budget.limit_s:g} s of "
            "wall time (time inside API calls counts); the robot stopped where it was. Split "
            "long motions into shorter trajectories over several code blocks"
        )
