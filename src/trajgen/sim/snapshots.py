"""Copies of a world's state for the render thread, made into MjData it gave back.

copy.copy(MjData) allocates a new MjData, arena included (about 15 MB of address space in
a task scene), for every frame: about 1 ms. mj_copyData into an MjData whose frame was
rendered copies the same (the state buffer and the arena's used part) in tens of
microseconds. The renderer only reads the copy, so frames are the same either way.
"""

from __future__ import annotations

from collections import deque

import mujoco

__all__ = ["StatePool"]


class StatePool:
    """Copies of states of one model: take() a copy of d, give() it back once read.

    keep: how many given-back copies are held for reuse (more are let go). take() and
    give() may be called from different threads (deque's append and pop are atomic).
    """

    def __init__(self, model: mujoco.MjModel, keep: int = 2) -> None:
        self._m = model
        self._keep = keep
        self._free: deque[mujoco.MjData] = deque()

    def take(self, d: mujoco.MjData) -> mujoco.MjData:
        """A copy of d's state (kinematics and contacts included)."""
        try:
            c = self._free.pop()
        except IndexError:
            c = mujoco.MjData(self._m)
        mujoco.mj_copyData(c, self._m, d)
        return c

    def give(self, c: mujoco.MjData) -> None:
        """Hand back a copy nobody reads any more."""
        if len(self._free) < self._keep:
            self._free.append(c)

    def clear(self) -> None:
        """Let go of the copies held for reuse."""
        self._free.clear()
