"""Episodes that start together compile their worlds in turn: no more at once in a process
than the CPUs it may use (a compile's transient memory is a few times the world's)."""

from __future__ import annotations

import threading

import pytest

from trajgen.cpus import usable_cpus
from trajgen.sim import SceneSpec, World
from trajgen.wiring import build_sim_robot
from trajgen.wiring import robots as robots_module


def test_worlds_built_at_once_are_at_most_the_cpus(monkeypatch: pytest.MonkeyPatch) -> None:
    inside, most = [0], [0]
    lock = threading.Lock()

    class CountedWorld(World):  # the real World, counted while it is built
        def __init__(self, *args: object, **kwargs: object) -> None:
            with lock:
                inside[0] += 1
                most[0] = max(most[0], inside[0])
            try:
                super().__init__(*args, **kwargs)  # type: ignore[arg-type]
            finally:
                with lock:
                    inside[0] -= 1

    monkeypatch.setattr(robots_module, "World", CountedWorld)
    built: list[World] = []
    start = threading.Barrier(usable_cpus() + 2)

    def build() -> None:
        start.wait()
        built.append(build_sim_robot("panda", SceneSpec(()))[0])

    threads = [threading.Thread(target=build) for _ in range(usable_cpus() + 2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    try:
        assert len(built) == len(threads)
        assert 1 <= most[0] <= usable_cpus()
    finally:
        for world in built:
            world.close()
