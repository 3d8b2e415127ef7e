"""A task's simulated world as the model reaches it: the API handlers and what they record.

The model sees exactly what it would see on a real robot: printed detections
from the top-down camera image taken at the start of each attempt (the paper's
wrist camera at the start pose), errors from the safety layer, and tracked
boxes over the frames recorded while it acted. It never sees the simulator.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from trajgen.agent.config import EpisodeConfig
from trajgen.agent.record import GroundTruth
from trajgen.perception import Detection, Segmenter, SimSegmenter, detect, format_tracks, track
from trajgen.robots import SimPanda
from trajgen.sandbox import Reply
from trajgen.sim import Frame, FrameStream, SceneSpec, VideoWriter, World
from trajgen.tasks import Task
from trajgen.trajectory import validate_trajectory

__all__ = ["DETECTION_SIZE", "TRACKING_SIZE", "SimEnvironment"]

DETECTION_SIZE = (640, 480)
"""px of the top-down image detect_object segments."""
TRACKING_SIZE = (320, 240)
"""px of the top-down frames kept for object tracks."""
VIDEO_SIZE = (480, 360)
"""px of the front-camera video."""


class SimEnvironment:
    """One episode's world: scene, robot, cameras, the model's API, ground truth.

    Built once per episode; begin_attempt resets it for a re-plan. video_path: where the
    front-camera mp4 is streamed when config.video is on (None: no video).
    """

    def __init__(
        self,
        task: Task,
        scene: SceneSpec,
        config: EpisodeConfig,
        *,
        segmenter: Segmenter | None = None,
        video_path: Path | None = None,
    ) -> None:
        self.task = task
        self.scene = scene
        self.config = config
        self.world = World(scene)
        self.robot = SimPanda(self.world)
        self.segmenter = segmenter or SimSegmenter()
        self._streams = [
            FrameStream(
                "top", fps=config.track_hz, width=TRACKING_SIZE[0], height=TRACKING_SIZE[1],
                rgb=False, depth=True, segmentation=True,
            ),
        ]  # fmt: skip
        self._video: VideoWriter | None = None
        if config.video and video_path is not None:
            w, h = VIDEO_SIZE
            self._video = self.world.video_writer(
                "front", video_path, fps=config.video_fps, width=w, height=h
            )
        self._start_frame: Frame | None = None
        self._detections: list[Detection] = []
        self._queries: list[str] = []
        self._completed = False
        self._attempt_t0 = 0.0

    # --- the model's API -----------------------------------------------------------
    def api(self) -> Mapping[str, Callable[..., Any]]:
        handlers: dict[str, Callable[..., Any]] = {
            "detect_object": self.detect_object,
            "execute_trajectory": self.execute_trajectory,
            "task_completed": self.task_completed,
        }
        if not self.config.variant().with_gripper_value:
            handlers["open_gripper"] = self.open_gripper
            handlers["close_gripper"] = self.close_gripper
        return handlers

    def detect_object(self, object_name: object) -> Reply:
        if not isinstance(object_name, str) or not object_name.strip():
            raise ValueError(
                f"detect_object takes the object's name as a non-empty string, e.g. "
                f'detect_object("red apple"); got {object_name!r}'
            )
        if self._start_frame is None:
            w, h = DETECTION_SIZE
            self._start_frame = self.world.render("top", width=w, height=h)
        result = detect(self._start_frame, object_name, self.segmenter)
        self._queries.append(object_name)
        known = {d.name for d in self._detections}
        self._detections.extend(d for d in result.detections if d.name not in known)
        return Reply(value=None, text=result.text)

    def execute_trajectory(self, trajectory: object) -> None:
        if self.config.variant().with_gripper_value:
            self._execute_with_gripper_values(trajectory)
        else:
            self.robot.execute(trajectory)  # type: ignore[arg-type]

    def _execute_with_gripper_values(self, trajectory: object) -> None:
        arr = validate_trajectory(trajectory, self.robot.limits, with_gripper=True)
        self.robot.plan(arr[:, :4])
        start = 0
        closed = self.robot.gripper_state().closed
        for i in range(len(arr) + 1):
            if i < len(arr) and bool(arr[i, 4]) == closed:
                continue
            if i > start:
                self.robot.execute(arr[start:i, :4])
            if i < len(arr):
                closed = bool(arr[i, 4])
                (self.robot.close_gripper if closed else self.robot.open_gripper)()
                start = i

    def open_gripper(self) -> None:
        self.robot.open_gripper()

    def close_gripper(self) -> None:
        self.robot.close_gripper()

    def task_completed(self) -> None:
        self._completed = True

    # --- what the loop asks --------------------------------------------------------
    def begin_attempt(self, index: int) -> None:
        if index:
            self.world.reset()
        self._start_frame = None
        self._detections = []
        self._queries = []
        self._completed = False
        self._attempt_t0 = self.world.time
        self.world.start_recording(self._streams, self._video)

    @property
    def completed_called(self) -> bool:
        return self._completed

    def take_completed(self) -> bool:
        done, self._completed = self._completed, False
        return done

    def detected(self) -> list[str]:
        return list(self._queries)

    def tracks(self) -> str:
        frames = self.world.recording().frames["top"]
        if not self._detections:
            return "No object was detected in this attempt, so there are no tracks."
        return format_tracks(track(frames, self._detections))

    def judge(self) -> GroundTruth:
        verdict = self.task.check(self.world.recording().trace, self.scene)
        return GroundTruth(
            success=verdict.success, reason=verdict.reason, measured=dict(verdict.measured)
        )

    def sim_time(self) -> float:
        return self.world.time - self._attempt_t0

    # --- video -----------------------------------------------------------------------
    def finish_video(self) -> Path | None:
        """Finish the mp4 of every attempt's front-camera frames (streamed to disk while the
        episode ran); its path, or None when video is off or no frame was recorded."""
        if self._video is None:
            return None
        video, self._video = self._video, None
        return video.close()

    def close(self) -> None:
        if self._video is not None:
            self._video.close()
            self._video = None
        self.world.close()
