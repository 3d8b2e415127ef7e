"""A simulated episode's overlays and video: the boxes detect_object found and the
plans about to be followed drawn over the views (an OverlayTimeline, also what a live
viewer shows), the gripper sampled for them, and the mp4 of the camera behind the robot
with the top-down view beside it, ending on the verdicts."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

from trajgen.agent.config import EpisodeConfig
from trajgen.perception import DetectionResult
from trajgen.sandbox import current_budget
from trajgen.sim import Panel, VideoWriter, World
from trajgen.viz.overlays import BoxMark, OverlayTimeline
from trajgen.viz.viewer import LiveViewer

__all__ = ["OVERLAY_SAMPLE_STEPS", "VIDEO_SIZE", "EpisodeVideo"]

VIDEO_SIZE = (480, 360)
"""px of the video's main view (the camera behind the robot); the top-down panel beside
it is as large."""
OVERLAY_SAMPLE_STEPS = 25
"""Physics steps between samples of the gripper for the overlays (50 ms)."""


class EpisodeVideo:
    """The overlays and the video of one episode's world.

    instruction: the caption. defer: the video's frames are rendered only when finish()
    keeps it. The gripper is sampled for the overlays while a video with overlays is
    recorded, or once a viewer is attached.
    """

    def __init__(
        self, world: World, instruction: str, config: EpisodeConfig, *, defer: bool = False
    ) -> None:
        self.world = world
        self.config = config
        self.overlays = OverlayTimeline(instruction, config.overlays)
        self.writer: VideoWriter | None = None
        """The video being written (what the world's recording captures frames for)."""
        self._defer = defer
        self._marks: list[BoxMark] = []
        self._plan_block: tuple[int, int] | None = None
        self._plan_counts = (0, 0)
        self._steps = 0
        self._sampling = False
        if config.records_video and config.overlays:
            self._sample_gripper()

    def begin_attempt(self, index: int) -> None:
        """A new attempt: after the first, the overlays start a new epoch; the boxes and
        plan numbers start again."""
        if index:
            self.overlays.new_epoch()
        self._marks = []
        self._plan_block, self._plan_counts = None, (0, 0)

    def detected(self, result: DetectionResult) -> None:
        """Draw the boxes of result (each object once, under its first name)."""
        self._marks.extend(
            BoxMark(d.name, b.center, b.width, b.length, b.height, b.yaw_length)
            for d, b in zip(result.detections, result.boxes, strict=True)
            if b is not None and all(m.label != d.name for m in self._marks)
        )
        self.overlays.boxes(self.world.time, self._marks)

    def planned(self, trajectory: object) -> None:
        """Draw the poses about to be followed (numbered by code block)."""
        try:
            poses = np.asarray(trajectory, dtype=np.float64)
        except (TypeError, ValueError):
            return
        if poses.ndim != 2 or poses.shape[1] < 3 or not len(poses):
            return
        budget = current_budget()
        key = (budget.owner, budget.block) if budget is not None else None
        block, count = self._plan_counts
        if key is None or key != self._plan_block:
            block, count = block + 1, 0
            self._plan_block = key
        self._plan_counts = (block, count + 1)
        self.overlays.plan(self.world.time, poses, block, count + 1)

    def _sample_gripper(self) -> None:
        if not self._sampling:
            self._sampling = True
            self.world.add_step_callback(self._sample)

    def _sample(self, world: World) -> None:
        self._steps += 1
        if self._steps % OVERLAY_SAMPLE_STEPS == 1:
            self.overlays.sample(
                world.time,
                world.data.site_xpos[world.tcp_site],
                world.gripper_width(),
                world.gripper_commanded_closed(),
            )

    def start(self, path: Path) -> None:
        """Stream the video's frames from now on to path (an mp4), when
        config.records_video; a video already being written is finished first."""
        self.finish()
        if self.config.records_video:
            w, h = VIDEO_SIZE
            main, side = self.overlays.painter(aspect=w / h), self.overlays.painter(caption=False)
            self.writer = self.world.video_writer(
                Panel("behind", w, main.decorate, main.annotate),
                path,
                fps=self.config.video_fps,
                height=h,
                side=Panel("top", w, side.decorate, side.annotate),
                deferred=self._defer,
            )

    def attach_viewer(self, viewer: LiveViewer) -> None:
        """Let viewer follow the world from now on (with the overlays)."""
        self._sample_gripper()
        self.world.add_step_callback(lambda world: viewer.offer(world.data))

    def show_verdicts(self, lines: list[str], hold_s: float = 2.0) -> None:
        """End the video on the verdicts: hold_s s of frames of the final scene with
        lines in the caption."""
        video = self.writer
        if video is None:
            return
        m, d = self.world.model, self.world.data
        t_end = float(d.time)
        self.overlays.verdicts(t_end + 0.5 / video.fps, lines)
        hold = mujoco.MjData(m)
        mujoco.mj_copyData(hold, m, d)
        hold.time = t_end + 1 / video.fps
        video.capture(hold, repeat=max(1, round(hold_s * video.fps)))

    def finish(self, keep: bool = True) -> Path | None:
        """Finish the mp4 (streamed to disk while the episode ran, or rendered now when
        deferred); its path, or None when there is no video, no frame was recorded or
        keep is False (the video is dropped)."""
        if self.writer is None:
            return None
        video, self.writer = self.writer, None
        if not keep:
            video.discard()
            return None
        return video.close()

    def close(self) -> None:
        """Close a video still being written (kept)."""
        if self.writer is not None:
            self.writer.close()
            self.writer = None
