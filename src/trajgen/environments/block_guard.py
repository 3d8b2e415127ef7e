"""The simulator's own bound on one code block's work: the simulated time the block's
API calls may run the world for. The sandbox's limits count the model code's own time
only (wall time inside API calls counts toward none of them), so this is what stops a
block that would move the robot without end."""

from __future__ import annotations

from trajgen.sandbox import BlockLimitError, current_budget
from trajgen.sim import World

__all__ = ["MAX_BLOCK_SIM_S", "BlockTimeGuard"]

MAX_BLOCK_SIM_S = 120.0
"""s of simulated time the API calls of one code block may run the world for (2400 poses
of 50 ms): the simulator's own bound on a block's work (a few s of CPU), sized above any
plan the paper's loop ran in one block (an ordinary pick and place is 7-10 moves of about
100 poses, 35-50 s); the paper's loop had no such bound."""


class BlockTimeGuard:
    """Stops a block's calls mid-motion once they have run the world for max_s s of
    simulated time since the block's first step (a step callback of the world: on_step).
    Steps outside any block (no current_budget) are not counted."""

    def __init__(self, max_s: float = MAX_BLOCK_SIM_S) -> None:
        self.max_s = max_s
        self._block: tuple[int, int] | None = None
        self._t0 = 0.0

    def on_step(self, world: World) -> None:
        """Raise BlockLimitError once the current block has used its simulated time."""
        budget = current_budget()
        if budget is None:
            return
        key = (budget.owner, budget.block)
        if key != self._block:
            self._block, self._t0 = key, world.time
        if world.time - self._t0 > self.max_s:
            raise BlockLimitError(
                f"the robot was stopped: this code block has moved it for "
                f"{self.max_s:g} s of simulated time, the most one block may; split "
                "the motion over several code blocks"
            )
