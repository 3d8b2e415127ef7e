"""Camera images of a recorded episode, re-rendered from its state log: the scene rebuilt
from the record's task, trial and seed, each frame's qpos set and forwarded, the
project's cameras rendered (the same qpos gives the same image)."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

import mujoco
import numpy as np
from numpy.typing import NDArray

from trajgen.agent import EpisodeRecord
from trajgen.errors import UsageError
from trajgen.sim import World
from trajgen.tasks import TASKS, episode_rng
from trajgen.wiring.robots import build_sim_robot

__all__ = ["CAMERAS", "IMAGE_SIZE", "Rerenderer", "rerenderer"]

CAMERAS = ("top", "front")
"""The project's cameras an export renders (trajgen.sim.scene): top-down and front."""
IMAGE_SIZE = (320, 240)
"""px (width, height) of the exported images."""


class Rerenderer:
    """Renders one episode's world at given qpos. world: the rebuilt scene."""

    def __init__(self, world: World) -> None:
        self.world = world

    def render(self, qpos: NDArray[np.floating], camera: str) -> NDArray[np.uint8]:
        """(H, W, 3) uint8 image of camera with the world at qpos (the robot shown)."""
        w = self.world
        if qpos.shape != (w.model.nq,):
            raise ValueError(f"qpos of {qpos.shape[0]} values; this scene has {w.model.nq}")
        w.data.qpos[:] = qpos
        mujoco.mj_forward(w.model, w.data)
        width, height = IMAGE_SIZE
        frame = w.render(
            camera, width=width, height=height, depth=False, segmentation=False, show_robot=True
        )
        assert frame.rgb is not None
        return frame.rgb


@contextmanager
def rerenderer(record: EpisodeRecord) -> Iterator[Rerenderer]:
    """The world of record's episode (its task's scene for its trial and seed, its
    robot), closed on exit. UsageError for a task this trajgen does not have."""
    task = TASKS.get(record.task_id)
    if task is None:
        raise UsageError(
            f"episode {record.task_id} trial {record.trial} seed {record.seed}: no task "
            f"{record.task_id!r} in this trajgen to rebuild its scene from (--tasks-from?)"
        )
    scene = task.build_scene(episode_rng(task.id, record.trial, record.seed))
    world, _robot = build_sim_robot(record.config.robot, scene)
    try:
        yield Rerenderer(world)
    finally:
        world.close()
