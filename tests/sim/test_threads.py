"""The simulator's render and video threads leave Ctrl-C to the main thread."""

from __future__ import annotations

import signal
from pathlib import Path

import mujoco

from trajgen.sim import Panel, World
from trajgen.tasks import episode_rng, get_task


def _mask() -> set[int | signal.Signals]:
    return set(signal.pthread_sigmask(signal.SIG_BLOCK, set()))


def test_render_and_video_threads_block_the_signals_a_user_sends(tmp_path: Path) -> None:
    task = get_task("push_can_right")
    world = World(task.build_scene(episode_rng(task.id, 0, 0)))
    try:
        world.render("top", width=32, height=24)  # the render thread starts
        renderers = world._renderers
        assert renderers is not None and renderers._thread is not None
        render_mask = renderers._thread.submit(_mask).result()
        seen: list[set[int | signal.Signals]] = []

        def decorate(scene: mujoco.MjvScene, t: float) -> None:
            seen.append(_mask())

        video = world.video_writer(
            Panel("front", 64, decorate), tmp_path / "v.mp4", fps=10, height=48
        )
        video.capture(world.data)
        video.close()
        for mask in (render_mask, *seen):
            assert {signal.SIGINT, signal.SIGTERM} <= mask
        assert len(seen) == 1
        assert signal.SIGINT not in _mask()  # the main thread still takes Ctrl-C
    finally:
        world.close()
