"""The frames the paper's judge read (EpisodeConfig.track = "paper").

The authors rendered one top-camera frame per pose while the arm followed a trajectory
(none while the gripper opened or closed or while the arm rested), a first one when
detect_object looked at the scene, and printed every PAPER_FRAME_EVERY-th of them, with
no cap. Here a pose lasts the arm's control period, so MotionFrames renders the first
frame and then one frame per PAPER_FRAME_EVERY pose periods of motion: exactly the
frames printed, without rendering the ones left out. "Motion" is the time the arm spends
in Robot.execute (the poses, and the few tenths of a second it settles after the last).
"""

from __future__ import annotations

from collections.abc import Iterator
from concurrent.futures import Future
from contextlib import contextmanager

from trajgen.sim import Frame, World

__all__ = ["PAPER_FRAME_EVERY", "MotionFrames"]

PAPER_FRAME_EVERY = 20
"""The authors printed every 20th frame rendered while the arm moved (one per pose)."""


class MotionFrames:
    """Top-camera frames (depth and segmentation) of one attempt: the first when start()
    is called, then one every `every` pose periods (pose_s, s) of time spent inside
    moving(). size: (width, height) px."""

    def __init__(
        self, world: World, pose_s: float, size: tuple[int, int], every: int = PAPER_FRAME_EVERY
    ) -> None:
        if every < 1 or pose_s <= 0:
            raise ValueError(f"every must be >= 1 and pose_s > 0; got {every}, {pose_s}")
        self._world = world
        self._size = size
        self._steps_per_frame = max(1, round(every * pose_s / world.model.opt.timestep))
        self._frames: list[Future[Frame]] = []
        self._moving = False
        self._steps = 0
        world.add_step_callback(self._step)

    def reset(self) -> None:
        """Forget the attempt's frames (a new attempt begins)."""
        self._frames, self._steps, self._moving = [], 0, False

    def start(self) -> None:
        """The first frame, when there is none yet (the scene as detect_object sees it)."""
        if not self._frames:
            self._render()

    @contextmanager
    def moving(self) -> Iterator[None]:
        """Count the simulated time inside as the arm's motion."""
        self.start()
        self._moving = True
        try:
            yield
        finally:
            self._moving = False

    def frames(self) -> list[Frame]:
        """The attempt's frames so far, in time order."""
        return [f.result() for f in self._frames]

    def _render(self) -> None:
        w, h = self._size
        self._frames.append(self._world.render_later("top", width=w, height=h, rgb=False))

    def _step(self, world: World) -> None:
        if not self._moving:
            return
        self._steps += 1
        if self._steps % self._steps_per_frame == 0:
            self._render()
