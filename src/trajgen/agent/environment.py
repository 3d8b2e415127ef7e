"""A task's simulated world as the model reaches it: the API handlers and what they record.

The model sees exactly what it would see on a real robot: printed detections
from the top-down camera image taken at the start of each attempt (the paper's
wrist camera at the start pose), errors from the safety layer, and tracked
boxes over the frames recorded while it acted. It never sees the simulator.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from trajgen.agent.config import EpisodeConfig
from trajgen.agent.record import GroundTruth
from trajgen.perception import Detection, Segmenter, SimSegmenter, detect, format_tracks, track
from trajgen.robots import SimPanda
from trajgen.sandbox import BlockLimitError, Reply, check_budget, current_budget
from trajgen.sim import Frame, FrameStream, SceneSpec, World, write_video
from trajgen.tasks import Task
from trajgen.trajectory import validate_trajectory

__all__ = ["DETECTION_SIZE", "MAX_BLOCK_SIM_S", "TRACKING_SIZE", "SimEnvironment"]

DETECTION_SIZE = (640, 480)
"""px of the top-down image detect_object segments."""
TRACKING_SIZE = (320, 240)
"""px of the top-down frames kept for object tracks."""
VIDEO_SIZE = (480, 360)
"""px of the front-camera video."""
MAX_BLOCK_SIM_S = 30.0
"""s of simulated time the API calls of one code block may run the world for (600 poses)."""


class SimEnvironment:
    """One episode's world: scene, robot, cameras, the model's API, ground truth.

    Built once per episode; begin_attempt resets it for a re-plan.
    """

    def __init__(
        self,
        task: Task,
        scene: SceneSpec,
        config: EpisodeConfig,
        *,
        segmenter: Segmenter | None = None,
        max_block_sim_s: float = MAX_BLOCK_SIM_S,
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
        if config.video:
            w, h = VIDEO_SIZE
            self._streams.append(FrameStream("front", fps=config.video_fps, width=w, height=h))
        self._video_frames: list[Frame] = []
        self._start_frame: Frame | None = None
        self._detections: list[Detection] = []
        self._queries: list[str] = []
        self._completed = False
        self._attempt_t0 = 0.0
        self.max_block_sim_s = max_block_sim_s
        self._block: tuple[int, int] | None = None
        self._block_sim_t0 = 0.0
        self.world.add_step_callback(self._block_guard)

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

    def _block_guard(self, world: World) -> None:
        """Stop a block's calls mid-motion once its wall or simulated time is used up."""
        budget = current_budget()
        if budget is None:
            return
        key = (budget.owner, budget.block)
        if key != self._block:
            self._block, self._block_sim_t0 = key, world.time
        if world.time - self._block_sim_t0 > self.max_block_sim_s:
            raise BlockLimitError(
                f"the robot was stopped: this code block has moved it for "
                f"{self.max_block_sim_s:g} s of simulated time, the most one block may; split "
                "the motion over several code blocks"
            )
        check_budget("the robot's motion")

    def _refuse_after_completion(self, name: str) -> None:
        if self._completed:
            raise RuntimeError(
                f"{name}() was refused: task_completed() was already called, which ends the "
                "attempt; put task_completed() last, after every motion"
            )

    def detect_object(self, object_name: object) -> Reply:
        self._refuse_after_completion("detect_object")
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
        self._refuse_after_completion("execute_trajectory")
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
        self._refuse_after_completion("open_gripper")
        self.robot.open_gripper()

    def close_gripper(self) -> None:
        self._refuse_after_completion("close_gripper")
        self.robot.close_gripper()

    def task_completed(self) -> None:
        self._completed = True

    # --- what the loop asks --------------------------------------------------------
    def begin_attempt(self, index: int) -> None:
        if index:
            self._keep_video()
            self.world.reset()
        self._start_frame = None
        self._detections = []
        self._queries = []
        self._completed = False
        self._attempt_t0 = self.world.time
        self.world.start_recording(self._streams)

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
    def _keep_video(self) -> None:
        if self.config.video:
            self._video_frames.extend(self.world.recording().frames.get("front", ()))

    def write_video(self, path: Path) -> Path | None:
        """Write every attempt's front-camera frames to path (mp4); None when video is off."""
        if not self.config.video:
            return None
        self._keep_video()
        frames: Sequence[Frame] = self._video_frames
        self._video_frames = []
        if not frames:
            return None
        return write_video(path, frames, self.config.video_fps)

    def close(self) -> None:
        self.world.close()
