"""Worlds stepping at once: no more than the gate's permits, the world built first first."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable

import pytest

from trajgen.cpus import usable_cpus
from trajgen.sim import SceneSpec, World
from trajgen.sim import world as world_module
from trajgen.sim.stepping import STEPS, StepGate

WAIT_S = 10.0


def _queued(gate: StepGate, n: int) -> None:
    """Until n steppers wait at gate."""
    end = time.monotonic() + WAIT_S
    while gate.waiting() < n:
        assert time.monotonic() < end, f"{gate.waiting()} of {n} steppers queued"
        time.sleep(0.001)


def _let_in_order(gate: StepGate, enter: Callable[[int], None], arrivals: list[int]) -> None:
    """Hold gate's only permit while steppers of the given priorities queue, in that
    order, then give it back; each calls enter(priority) inside."""
    threads = []
    with gate.held(-1):
        for k, priority in enumerate(arrivals):
            t = threading.Thread(target=enter, args=(priority,))
            t.start()
            threads.append(t)
            _queued(gate, k + 1)
    for t in threads:
        t.join(WAIT_S)
        assert not t.is_alive()


class _Inside:
    """How many threads are between enter() and leave() at once, at the most."""

    def __init__(self) -> None:
        self.now = self.most = 0
        self._lock = threading.Lock()

    def stay(self, seconds: float) -> None:
        """Count this thread in for seconds."""
        with self._lock:
            self.now += 1
            self.most = max(self.most, self.now)
        time.sleep(seconds)
        with self._lock:
            self.now -= 1


def _first_step_noted(order: list[int], k: int) -> Callable[[World], None]:
    def note(_w: World) -> None:
        if k not in order:
            order.append(k)

    return note


def test_a_freed_permit_goes_to_the_lowest_priority_waiting() -> None:
    gate = StepGate(1)
    order: list[int] = []

    def enter(priority: int) -> None:
        with gate.held(priority):
            order.append(priority)

    _let_in_order(gate, enter, [5, 2, 9, 1, 2])
    assert order == [1, 2, 2, 5, 9]
    assert gate.waiting() == 0


def test_equal_priorities_enter_in_the_order_they_came() -> None:
    gate = StepGate(1)
    order: list[str] = []

    def enter(priority: int) -> None:
        with gate.held(0):
            order.append(threading.current_thread().name)

    threads: list[threading.Thread] = []
    with gate.held(-1):
        for k in range(4):
            t = threading.Thread(target=enter, args=(0,), name=f"s{k}")
            t.start()
            threads.append(t)
            _queued(gate, k + 1)
    for t in threads:
        t.join(WAIT_S)
    assert order == ["s0", "s1", "s2", "s3"]


def test_no_more_steppers_inside_than_permits() -> None:
    gate = StepGate(2)
    inside, ran = _Inside(), [0]
    lock = threading.Lock()
    start = threading.Barrier(6)

    def step() -> None:
        start.wait()
        for _ in range(20):
            with gate.held(0):
                inside.stay(0.0005)
                with lock:
                    ran[0] += 1

    threads = [threading.Thread(target=step) for _ in range(6)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(WAIT_S)
    assert ran[0] == 6 * 20
    assert inside.most == 2


def test_a_thread_inside_enters_again_without_waiting() -> None:
    gate = StepGate(1)
    entered = threading.Event()

    def nested() -> None:
        with gate.held(0), gate.held(0):
            entered.set()

    t = threading.Thread(target=nested)
    t.start()
    t.join(WAIT_S)
    assert entered.is_set() and not t.is_alive()
    with gate.held(0):  # the permit came back
        pass


def test_a_gate_without_permits_is_refused() -> None:
    with pytest.raises(ValueError, match="at least 1 permit"):
        StepGate(0)


def test_the_process_gate_has_a_permit_per_cpu() -> None:
    assert STEPS.permits == usable_cpus()


def test_the_world_built_first_steps_first(monkeypatch: pytest.MonkeyPatch) -> None:
    gate = StepGate(1)
    monkeypatch.setattr(world_module, "STEPS", gate)
    worlds = [World(SceneSpec(()), robot=None) for _ in range(3)]
    order: list[int] = []
    try:
        for k, w in enumerate(worlds):
            w.add_step_callback(_first_step_noted(order, k))

        def enter(k: int) -> None:
            worlds[k].step(3)

        _let_in_order(gate, enter, [2, 0, 1])  # the youngest asks first
    finally:
        for w in worlds:
            w.close()
    assert order == [0, 1, 2]


def test_worlds_stepping_together_are_at_most_the_cpus() -> None:
    n = usable_cpus() + 2
    worlds = [World(SceneSpec(()), robot=None) for _ in range(n)]
    inside = _Inside()
    start = threading.Barrier(n)

    def counted(_w: World) -> None:
        inside.stay(0.0005)

    def step(w: World) -> None:
        start.wait()
        for _ in range(10):
            w.step(2)

    try:
        for w in worlds:
            w.add_step_callback(counted)
        threads = [threading.Thread(target=step, args=(w,)) for w in worlds]
        for t in threads:
            t.start()
        for t in threads:
            t.join(60)
        assert all(w.data.time > 0 for w in worlds)
    finally:
        for w in worlds:
            w.close()
    assert 1 <= inside.most <= usable_cpus()
