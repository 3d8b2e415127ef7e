"""Which worlds of a process step their physics at once: one per CPU, the oldest first.

Worlds that step together beyond the CPUs only share them: each episode's motion then
takes as long as all of theirs, and every episode in flight holds its world and its
frames until the slowest is done. A StepGate lets as many steppers in as it has permits;
a stepper that finds none waits, and a permit given back goes to the waiting stepper of
the lowest priority number (the world built first), so the episodes that started first
finish their motions first. The wait is wall time only: no simulated time passes and
nothing a world computes depends on it. A permit is held for one World.step call and
then offered to the waiting worlds again, so a world built later steps whenever fewer
worlds built before it than there are permits want to (the others wait for their model,
detect, or are done); a world paced to wall time (the live viewer's) holds its permit
while it sleeps.
"""

from __future__ import annotations

import heapq
import itertools
import threading

from trajgen.cpus import usable_cpus

__all__ = ["STEPS", "GatePass", "StepGate"]


class StepGate:
    """permits steppers at once; waiters are let in by priority (lower first), then in
    the order they came. A thread already inside enters again without waiting."""

    def __init__(self, permits: int) -> None:
        if permits < 1:
            raise ValueError(f"a step gate needs at least 1 permit; got {permits}")
        self.permits = permits
        self._lock = threading.Lock()
        self._free = permits
        self._waiting: list[tuple[int, int, threading.Event]] = []
        self._order = itertools.count()
        self._inside = threading.local()

    def waiting(self) -> int:
        """Steppers waiting for a permit now."""
        with self._lock:
            return len(self._waiting)

    def held(self, priority: int) -> GatePass:
        """A context (reusable, by any thread) inside which the thread holds a permit,
        waiting for one first if none is free."""
        return GatePass(self, priority)

    def enter(self, priority: int) -> None:
        """Hold a permit (wait for one first if none is free and this thread holds none)."""
        inside = self._inside
        depth = getattr(inside, "depth", 0)
        if not depth:
            self._acquire(priority)
        inside.depth = depth + 1

    def leave(self) -> None:
        """Give back what the matching enter() took."""
        inside = self._inside
        inside.depth -= 1
        if not inside.depth:
            self._release()

    def _acquire(self, priority: int) -> None:
        with self._lock:
            if self._free and not self._waiting:
                self._free -= 1
                return
            turn = threading.Event()
            heapq.heappush(self._waiting, (priority, next(self._order), turn))
        turn.wait()

    def _release(self) -> None:
        with self._lock:
            if self._waiting:
                heapq.heappop(self._waiting)[2].set()  # the permit passes to it
            else:
                self._free += 1


class GatePass:
    """StepGate.held(priority): enter to hold a permit of gate, leave to give it back."""

    __slots__ = ("_gate", "_priority")

    def __init__(self, gate: StepGate, priority: int) -> None:
        self._gate = gate
        self._priority = priority

    def __enter__(self) -> None:
        self._gate.enter(self._priority)

    def __exit__(self, *_exc: object) -> None:
        self._gate.leave()


STEPS = StepGate(usable_cpus())
"""The gate every World of this process steps through (trajgen.sim.world)."""
