"""A task's simulated world as the model reaches it: the main prompt's tools and what
they record, composed of one part per job (trajgen.environments: handlers, block_guard,
model_images, video, tracking).

The world and the robot are built by the caller (trajgen.wiring, from the robot
catalogue) and handed in; the robot is reached only through the Robot protocol.

The model sees exactly what it would see on a real robot: printed detections
from the top-down camera image taken at the start of each attempt (the paper's
wrist camera at the start pose), errors from the safety layer, and tracked
boxes over the frames recorded while it acted. It never sees the simulator.
"""

from __future__ import annotations

from contextlib import AbstractContextManager
from pathlib import Path
from typing import Protocol, cast, runtime_checkable

import numpy as np

from trajgen.agent.config import EpisodeConfig
from trajgen.agent.record import GroundTruth
from trajgen.environments.block_guard import MAX_BLOCK_SIM_S, BlockTimeGuard
from trajgen.environments.handlers import RobotHandlers
from trajgen.environments.model_images import DETECTION_SIZE, ModelImages
from trajgen.environments.state_log import StateLog
from trajgen.environments.tracking import TRACKING_SIZE, AttemptTracks
from trajgen.environments.video import EpisodeVideo
from trajgen.llm import Detail, ImagePart
from trajgen.perception import (
    Box3D,
    Camera,
    Detection,
    DetectionResult,
    Segmenter,
    SimSegmenter,
    detect,
    fit_box,
)
from trajgen.perception.truth import true_box
from trajgen.robots import Robot
from trajgen.sim import Frame, SceneSpec, World
from trajgen.tasks import Task
from trajgen.viz.overlays import OverlayTimeline
from trajgen.viz.viewer import LiveViewer

__all__ = ["DETECTION_SIZE", "MAX_BLOCK_SIM_S", "TRACKING_SIZE", "HoldingRobot", "SimEnvironment"]


@runtime_checkable
class HoldingRobot(Protocol):
    """A simulated robot that can stop where it is (its controller keeps the current
    joint angles as its target): what a session's stop and reset use."""

    def hold(self) -> None: ...


class SimEnvironment(RobotHandlers):
    """One episode's world: scene, robot, cameras, the model's tools, ground truth.

    world: built from scene with the robot's model mounted; robot: the Robot driving it.
    Built once per episode; begin_attempt readies it for a re-plan (a full reset, or the
    arm sent home with the objects left as they are: config.between_attempts).
    max_block_sim_s: s of simulated time one code block's calls may run the world for
    (BlockTimeGuard). video_path: where the video is streamed when config.records_video
    (None: no video); defer_video: its frames are rendered only when finish_video keeps
    it.
    """

    def __init__(
        self,
        task: Task,
        scene: SceneSpec,
        world: World,
        robot: Robot,
        config: EpisodeConfig,
        *,
        segmenter: Segmenter | None = None,
        max_block_sim_s: float = MAX_BLOCK_SIM_S,
        video_path: Path | None = None,
        defer_video: bool = False,
    ) -> None:
        self.task = task
        self.scene = scene
        self.config = config
        self.world = world
        self.robot = robot
        self.segmenter = segmenter or SimSegmenter()
        self._tracks = AttemptTracks(task, scene, world, robot, config)
        self.images = ModelImages(world, config, cast(Detail, config.vision_detail))
        """The images sent to the model (model_images)."""
        self.guard = BlockTimeGuard(max_block_sim_s)
        """The per-block bound on simulated time (block_guard)."""
        world.add_step_callback(self.guard.on_step)
        self.video = EpisodeVideo(world, task.instruction, config, defer=defer_video)
        """The overlays and the video (video)."""
        if video_path is not None:
            self.video.start(video_path)
        self._start_frame: Frame | None = None
        self._start_boxes: dict[tuple[str, str | None], Box3D] = {}
        self._detections: list[Detection] = []
        self._queries: list[str] = []
        self._found = []
        self._completed = False
        self._attempt_t0 = 0.0
        self.state_log = StateLog(world, robot)
        """The episode's states at STATE_HZ (trajgen.environments.state_log)."""

    @property
    def overlays(self) -> OverlayTimeline:
        """What the video and a live viewer draw over the views."""
        return self.video.overlays

    @property
    def max_block_sim_s(self) -> float:
        return self.guard.max_s

    # --- how detect_object sees, and what the tools add (handlers.RobotHandlers) --------
    def _detect(self, query: str) -> DetectionResult:
        if self._start_frame is None:
            w, h = DETECTION_SIZE
            self._start_frame = self.world.render("top", width=w, height=h, rgb=self._detect_rgb)
            if self.config.perception == "ground-truth":
                self._start_boxes = self._all_true_boxes()
        measure = self._true_box if self.config.perception == "ground-truth" else None
        result = detect(self._start_frame, query, self.segmenter, measure=measure)
        self._tracks.looked()
        return result

    @property
    def _detect_rgb(self) -> bool:
        """Whether detect_object's frame needs its RGB image: for a segmenter that reads
        colours (the simulator's reads segment ids) or for the model's detection images;
        without it the world makes its RGB context only if something else asks (~27 MB
        of a 640x480 multisampled buffer and the scene's meshes on llvmpipe)."""
        return not isinstance(self.segmenter, SimSegmenter) or self.config.vision == "every-detect"

    def _detected(self, query: str, result: DetectionResult) -> None:
        assert self._start_frame is not None  # taken by _detect
        self.images.detected(self._start_frame, query, result)
        self.video.detected(result)

    def _planned(self, trajectory: object) -> None:
        self.video.planned(trajectory)

    def _moving(self) -> AbstractContextManager[None]:
        return self._tracks.moving()

    def measure(self, object_name: str, part: str | None = None) -> Box3D | None:
        """The box of a scene object (or its part) now, measured as this episode's
        perception mode measures: the top camera's depth (None when it sees too little
        of it) or the simulator's geometry. For methods that query objects by their
        scene name (the Code-as-Policies-style baseline)."""
        if self.config.perception == "ground-truth":
            return true_box(self.world, object_name, part)
        obj = self.world.built.object(object_name)
        ids = (
            [obj.part_seg_ids[part]]
            if part is not None
            else [obj.seg_id, *obj.part_seg_ids.values()]
        )
        w, h = DETECTION_SIZE
        frame = self.world.render("top", width=w, height=h, rgb=False)
        assert frame.segmentation is not None and frame.depth is not None
        mask = np.isin(frame.segmentation, ids)
        return fit_box(mask, frame.depth, Camera.from_info(frame.camera))

    def _all_true_boxes(self) -> dict[tuple[str, str | None], Box3D]:
        """Every object's and part's true box now (when the start frame is taken)."""
        out: dict[tuple[str, str | None], Box3D] = {}
        for obj in self.world.built.objects:
            for part in (None, *obj.part_seg_ids):
                out[(obj.name, part)] = true_box(self.world, obj.name, part)
        return out

    def _true_box(self, detection: Detection) -> Box3D | None:
        """The ground-truth box of a detection, as the scene was at the start frame."""
        return self._start_boxes.get((detection.object_name, detection.part))

    # --- images for the model (agent.vision.VisionSource) ----------------------------
    def start_images(self, size: int, front: bool, detail: Detail) -> list[ImagePart]:
        return self.images.start_images(size, front, detail)

    def take_detection_images(self) -> list[ImagePart]:
        return self.images.take_detection_images()

    def judge_frames(self, n: int, size: int, detail: Detail) -> list[ImagePart]:
        return self.images.judge_frames(n, size, detail)

    # --- what the loop asks --------------------------------------------------------
    def begin_attempt(self, index: int) -> None:
        self.state_log.begin_attempt(index)
        if index:
            self._between_attempts()
        self.video.begin_attempt(index)
        self._start_frame = None
        self._start_boxes = {}
        self._detections = []
        self._queries = []
        self._found = []
        self._completed = False
        self._attempt_t0 = self.world.time
        self.images.begin_attempt()
        self._tracks.begin_attempt()
        self.world.start_recording(self._tracks.streams, self.video.writer)

    def _between_attempts(self) -> None:
        """Before a re-plan (config.between_attempts): arm-home opens the gripper and sends
        the arm home, the objects staying where the failed attempt left them (the authors'
        loop); scene-reset builds the world again as the episode began."""
        if self.config.between_attempts == "arm-home":
            self.robot.open_gripper()
            self.robot.home()
        else:
            self.world.reset()

    def tracks(self) -> str:
        """The track table of the attempt (tracking.AttemptTracks.table)."""
        return self._tracks.table(self._detections)

    def ground_truth(self) -> GroundTruth | None:
        return self._tracks.ground_truth()

    def sim_time(self) -> float:
        return self.world.time - self._attempt_t0

    # --- video (video.EpisodeVideo) ----------------------------------------------------
    def start_video(self, path: Path) -> None:
        """Stream the video's frames from now on to path (an mp4), when
        config.records_video; a video already being written is finished first."""
        self.video.start(path)

    def attach_viewer(self, viewer: LiveViewer) -> None:
        """Let viewer follow the world from now on (with this episode's overlays)."""
        self.video.attach_viewer(viewer)

    def show_verdicts(self, lines: list[str], hold_s: float = 2.0) -> None:
        """End the video on the verdicts: hold_s s of frames of the final scene with
        lines in the caption."""
        self.video.show_verdicts(lines, hold_s)

    def finish_video(self, keep: bool = True) -> Path | None:
        """Finish the mp4 of every attempt's frames; its path, or None when video is off,
        no frame was recorded or keep is False (EpisodeVideo.finish)."""
        return self.video.finish(keep)

    def hold(self) -> None:
        """Stop the robot where it is, when it can (HoldingRobot); else nothing."""
        if isinstance(self.robot, HoldingRobot):
            self.robot.hold()

    def close(self) -> None:
        self.video.close()
        self.world.close()
