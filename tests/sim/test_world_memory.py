"""What a world in flight holds: its compiled model once, two GL contexts whatever its
cameras, and not the compiler's freed temporaries nor a model copy per context.

A worker keeps several episodes' worlds at once; each used to add about 220 MB of
proportional set size (PSS) when it had rendered the detection and front cameras: a
second and third copy of the model (35 MB each with the Panda's meshes) kept by its
render contexts, and about 65 MB the compiler had freed that glibc's heap kept; then
about 115 MB with a GL context per kind of view (RGB with and without the robot, depth
and segmentation). Now about 90 MB (measured on a 2-core machine with Mesa's llvmpipe):
the model (34 MB), one multisampled RGB context with the robot's meshes (about 40 MB),
one for depth and segmentation without them (about 13 MB).
"""

from __future__ import annotations

import gc
from pathlib import Path

import pytest

from trajgen.sim import World
from trajgen.tasks import episode_rng, get_task

_ROLLUP = Path("/proc/self/smaps_rollup")


def _pss_mb() -> float:
    for line in _ROLLUP.read_text().splitlines():
        if line.startswith("Pss:"):
            return int(line.split()[1]) / 1024
    raise AssertionError("no Pss line in smaps_rollup")


def _world_that_rendered(task_id: str, trial: int) -> World:
    task = get_task(task_id)
    world = World(task.build_scene(episode_rng(task_id, trial, 0)))
    world.render("top", width=640, height=480)  # detection: RGB, depth and segmentation
    world.render("front", width=640, height=480, depth=False, segmentation=False)
    return world


@pytest.mark.skipif(not _ROLLUP.exists(), reason="needs Linux's /proc/self/smaps_rollup")
def test_each_world_in_flight_holds_one_model_and_its_contexts() -> None:
    first = _world_that_rendered("place_apple_in_bowl", 10)  # libraries and caches loaded
    gc.collect()
    before = _pss_mb()
    worlds = [_world_that_rendered("place_apple_in_bowl", trial) for trial in range(3)]
    per_world = (_pss_mb() - before) / len(worlds)
    model_mb = first.model.nbuffer / 2**20
    assert model_mb > 30  # the Panda's meshes: what a copy per context would cost
    # measured about 90 MB: the model, its data, two GL contexts (RGB with multisampling,
    # depth and segmentation) and their buffers; one more context (a third kind of view,
    # or one per camera: 27 MB or more), model copy or the compiler's freed heap would be over
    assert per_world < 102, f"{per_world:.0f} MB per world in flight"
    for world in [first, *worlds]:
        world.close()
