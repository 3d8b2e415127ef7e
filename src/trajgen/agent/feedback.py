"""How much of the model code's output and errors goes back to the model (one home for
both loop modes)."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["FEEDBACK_LIMITS", "FeedbackLimits"]


@dataclass(frozen=True)
class FeedbackLimits:
    """How much printed output and error text goes back to the model, in characters.

    turn_chars: after one reply (its blocks' output together, and its error).
    episode_chars: over all the replies of an episode. spent_chars: after one reply once
    the episode's share is spent (enough to see what went wrong).
    """

    turn_chars: int = 20_000
    episode_chars: int = 200_000
    spent_chars: int = 2_000


FEEDBACK_LIMITS = FeedbackLimits()
