"""A closed environment's world (its model, data, frames and recording) is freed when the
last reference goes, not at the collector's next full pass: a worker running episodes one
after another would otherwise hold each one's buffers for several episodes."""

from __future__ import annotations

import gc
import weakref

from trajgen.agent import EpisodeConfig
from trajgen.tasks import episode_rng, get_task
from trajgen.wiring import sim_environment


def test_a_closed_environment_is_freed_without_the_collector() -> None:
    task = get_task("push_can_right")
    gc.collect()
    gc.disable()
    try:
        env = sim_environment(
            task, task.build_scene(episode_rng(task.id, 0)), EpisodeConfig(video="none")
        )
        env.begin_attempt(0)
        env.detect_object("can")
        env.execute_trajectory([[0.0, 0.35, 0.4, 0.0], [0.02, 0.35, 0.38, 0.0]])
        assert env.tracks()
        world = weakref.ref(env.world)
        owner = weakref.ref(env)
        env.close()
        del env
        assert world() is None and owner() is None
    finally:
        gc.enable()
