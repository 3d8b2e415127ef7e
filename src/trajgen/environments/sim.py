"""A task's simulated world as the model reaches it: the API handlers and what they record.

The world and the robot are built by the caller (trajgen.wiring, from the robot
catalogue) and handed in; the robot is reached only through the Robot protocol.

The model sees exactly what it would see on a real robot: printed detections
from the top-down camera image taken at the start of each attempt (the paper's
wrist camera at the start pose), errors from the safety layer, and tracked
boxes over the frames recorded while it acted. It never sees the simulator.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager, nullcontext
from pathlib import Path
from typing import Protocol, cast, runtime_checkable

import mujoco
import numpy as np

from trajgen.agent.config import EpisodeConfig
from trajgen.agent.record import DetectedBox, GroundTruth
from trajgen.agent.vision import draw_boxes, resized, rgb_image, stamp
from trajgen.environments.attempt import AttemptLog
from trajgen.environments.detections import detected_box
from trajgen.environments.motion_frames import MotionFrames
from trajgen.environments.refusals import as_told
from trajgen.environments.state_log import StateLog
from trajgen.llm import Detail, ImagePart
from trajgen.perception import (
    Box3D,
    Camera,
    Detection,
    Segmenter,
    SimSegmenter,
    Tracks,
    detect,
    fit_box,
    format_paper_tracks,
    format_tracks,
    gripper_track,
    track,
)
from trajgen.perception.truth import true_box
from trajgen.robots import CONTROL_PERIOD, Robot
from trajgen.sandbox import BlockLimitError, Reply, current_budget
from trajgen.sim import Frame, FrameStream, SceneSpec, VideoWriter, World
from trajgen.tasks import Task
from trajgen.trajectory import GRIPPER_CLOSED, validate_trajectory
from trajgen.viz.overlays import BoxMark, OverlayTimeline
from trajgen.viz.viewer import LiveViewer

__all__ = ["DETECTION_SIZE", "MAX_BLOCK_SIM_S", "TRACKING_SIZE", "HoldingRobot", "SimEnvironment"]

DETECTION_SIZE = (640, 480)
"""px of the top-down image detect_object segments."""
TRACKING_SIZE = (320, 240)
"""px of the top-down frames kept for object tracks."""
NO_TRACKS = "No object was detected in this attempt, so there are no tracks."
"""The track table of an attempt in which nothing was detected."""
JUDGE_FRONT_HZ = 2.0
"""Hz at which front-camera frames are kept for a judge that sees frames."""
VIDEO_SIZE = (480, 360)
"""px of the video's main view (the camera behind the robot); the top-down panel beside
it is as large."""
OVERLAY_SAMPLE_STEPS = 25
"""Physics steps between samples of the gripper for the overlays (50 ms)."""
MAX_BLOCK_SIM_S = 120.0
"""s of simulated time the API calls of one code block may run the world for (2400 poses
of 50 ms): the simulator's own bound on a block's work (a few s of CPU), sized above any
plan the paper's loop ran in one block (an ordinary pick and place is 7-10 moves of about
100 poses, 35-50 s); the paper's loop had no such bound."""


@runtime_checkable
class HoldingRobot(Protocol):
    """A simulated robot that can stop where it is (its controller keeps the current
    joint angles as its target): what a session's stop and reset use."""

    def hold(self) -> None: ...


class SimEnvironment(AttemptLog):
    """One episode's world: scene, robot, cameras, the model's API, ground truth.

    world: built from scene with the robot's model mounted; robot: the Robot driving it.
    Built once per episode; begin_attempt readies it for a re-plan (a full reset, or the
    arm sent home with the objects left as they are: config.between_attempts).
    video_path: where the front-camera mp4 is streamed when config.records_video (None: no
    video); defer_video: its frames are rendered only when finish_video keeps it.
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
        frames = config.judge != "tracks"
        self._motion: MotionFrames | None = None
        if config.track == "paper":
            pose_s = float(getattr(robot, "control_period", CONTROL_PERIOD))
            self._motion = MotionFrames(world, pose_s, TRACKING_SIZE)
        self._streams: list[FrameStream] = []
        if frames or self._motion is None:
            self._streams.append(
                FrameStream(
                    "top", fps=config.track_hz, width=TRACKING_SIZE[0],
                    height=TRACKING_SIZE[1], rgb=frames, depth=True, segmentation=True,
                )
            )  # fmt: skip
        if frames:
            self._streams.append(
                FrameStream(
                    "front", fps=min(config.track_hz, JUDGE_FRONT_HZ), width=TRACKING_SIZE[0],
                    height=TRACKING_SIZE[1], rgb=True, depth=False, segmentation=False,
                )
            )  # fmt: skip
        self._seen: list[ImagePart] = []
        self.overlays = OverlayTimeline(task.instruction, config.overlays)
        self._marks: list[BoxMark] = []
        self._video: VideoWriter | None = None
        self._defer_video = defer_video
        if video_path is not None:
            self.start_video(video_path)
        self._start_frame: Frame | None = None
        self._start_boxes: dict[tuple[str, str | None], Box3D] = {}
        self._detections: list[Detection] = []
        self._queries: list[str] = []
        self._found: list[DetectedBox] = []
        self._completed = False
        self._attempt_t0 = 0.0
        self.max_block_sim_s = max_block_sim_s
        self._block: tuple[int, int] | None = None
        self._block_sim_t0 = 0.0
        self.world.add_step_callback(self._block_guard)
        self._overlay_steps = 0
        self._plan_block: tuple[int, int] | None = None
        self._plan_counts = (0, 0)
        if config.records_video and config.overlays:
            self.world.add_step_callback(self._sample_overlays)
        self.state_log = StateLog(world, robot)
        """The episode's states at STATE_HZ (trajgen.environments.state_log)."""

    # --- the model's API -----------------------------------------------------------
    def _block_guard(self, world: World) -> None:
        """Stop a block's calls mid-motion once its simulated time is used up (the
        simulator's own budget: wall time inside API calls counts toward no limit)."""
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
            if self.config.perception == "ground-truth":
                self._start_boxes = self._all_true_boxes()
        measure = self._true_box if self.config.perception == "ground-truth" else None
        result = detect(self._start_frame, object_name, self.segmenter, measure=measure)
        if self._motion is not None:
            self._motion.start()
        self._queries.append(object_name)
        self._found.extend(
            detected_box(object_name, d.name, b)
            for d, b in zip(result.detections, result.boxes, strict=True)
        )
        if self.config.vision == "every-detect" and self._start_frame.rgb is not None:
            drawn = draw_boxes(
                self._start_frame.rgb,
                [(d.name, d.mask) for d in result.detections if d.mask is not None],
            )
            label = f"top camera, the frame detect_object({object_name!r}) was measured in"
            self._seen.append(rgb_image(drawn, self.config.vision_size, label, self._detail()))
        for d in result.detections:
            # an object found again under another name ("object 2", "can") is tracked once
            if all(
                d.name != k.name and (not d.seg_ids or d.seg_ids != k.seg_ids)
                for k in self._detections
            ):
                self._detections.append(d)
        self._marks.extend(
            BoxMark(d.name, b.center, b.width, b.length, b.height, b.yaw_length)
            for d, b in zip(result.detections, result.boxes, strict=True)
            if b is not None and all(m.label != d.name for m in self._marks)
        )
        self.overlays.boxes(self.world.time, self._marks)
        return Reply(value=None, text=result.text)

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

    def execute_trajectory(self, trajectory: object) -> None:
        self._refuse_after_completion("execute_trajectory")
        self._show_plan(trajectory)
        variant = self.config.variant()
        with as_told(variant):
            if variant.with_gripper_value:
                self._execute_with_gripper_values(trajectory)
            else:
                with self._moving():
                    self.robot.execute(trajectory)  # type: ignore[arg-type]

    @contextmanager
    def _moving(self) -> Iterator[None]:
        """The arm follows poses inside (the paper's track renders its frames then)."""
        with self._motion.moving() if self._motion is not None else nullcontext():
            yield

    def _execute_with_gripper_values(self, trajectory: object) -> None:
        arr = validate_trajectory(trajectory, self.robot.limits, with_gripper=True)
        self.robot.check(arr[:, :4])
        start = 0
        closed = self.robot.gripper_state().closed
        wanted = arr[:, 4] == GRIPPER_CLOSED
        for i in range(len(arr) + 1):
            if i < len(arr) and bool(wanted[i]) == closed:
                continue
            if i > start:
                with self._moving():
                    self.robot.execute(arr[start:i, :4])
            if i < len(arr):
                closed = bool(wanted[i])
                (self.robot.close_gripper if closed else self.robot.open_gripper)()
                start = i

    def _show_plan(self, trajectory: object) -> None:
        """Hand the overlays the poses about to be followed (numbered by code block)."""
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

    def _sample_overlays(self, world: World) -> None:
        self._overlay_steps += 1
        if self._overlay_steps % OVERLAY_SAMPLE_STEPS == 1:
            self.overlays.sample(
                world.time, world.data.site_xpos[world.tcp_site], world.gripper_width(),
                world.gripper_commanded_closed(),
            )  # fmt: skip

    def open_gripper(self) -> None:
        self._refuse_after_completion("open_gripper")
        self.robot.open_gripper()

    def close_gripper(self) -> None:
        self._refuse_after_completion("close_gripper")
        self.robot.close_gripper()

    # --- images for the model (agent.vision.VisionSource) ----------------------------
    def _detail(self) -> Detail:
        return cast(Detail, self.config.vision_detail)

    def start_images(self, size: int, front: bool, detail: Detail) -> list[ImagePart]:
        cameras = ("top", "front") if front else ("top",)
        w, h = DETECTION_SIZE
        out = []
        for camera in cameras:
            frame = self.world.render(camera, width=w, height=h, depth=False, segmentation=False)
            assert frame.rgb is not None
            view = "top-down camera" if camera == "top" else "front camera"
            out.append(rgb_image(frame.rgb, size, f"{view} at the start of the attempt", detail))
        return out

    def take_detection_images(self) -> list[ImagePart]:
        seen, self._seen = self._seen, []
        return seen

    def judge_frames(self, n: int, size: int, detail: Detail) -> list[ImagePart]:
        frames = self.world.recording().frames
        top = [f for f in frames.get("top", ()) if f.rgb is not None]
        front = [f for f in frames.get("front", ()) if f.rgb is not None]
        if not top:
            return []
        picks = sorted({round(i) for i in np.linspace(0, len(top) - 1, min(n, len(top)))})
        out = []
        for i in picks:
            t = top[i].time
            shots = [("top-down camera", top[i])]
            if front:
                shots.append(("front camera", min(front, key=lambda f: abs(f.time - t))))
            for view, frame in shots:
                assert frame.rgb is not None
                rel = frame.time - self._attempt_t0
                img = stamp(resized(frame.rgb, size), f"t={rel:.2f} s")
                out.append(rgb_image(img, size, f"{view} at t={rel:.2f} s", detail))
        return out

    # --- what the loop asks --------------------------------------------------------
    def begin_attempt(self, index: int) -> None:
        self.state_log.begin_attempt(index)
        if index:
            self._between_attempts()
            self.overlays.new_epoch()
        self._marks = []
        self._plan_block, self._plan_counts = None, (0, 0)
        self._start_frame = None
        self._start_boxes = {}
        self._detections = []
        self._queries = []
        self._found = []
        self._seen = []
        self._completed = False
        self._attempt_t0 = self.world.time
        if self._motion is not None:
            self._motion.reset()
        self.world.start_recording(self._streams, self._video)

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
        """The track table of the attempt: every detected object over the recorded top
        frames, and the gripper itself for a task whose criterion needs it (track
        "dense"); or every detected object at the frames the paper's judge read, nothing
        else (track "paper": trajgen.environments.motion_frames)."""
        if self._motion is not None:
            return self._paper_tracks(self._motion)
        recording = self.world.recording()
        frames = recording.frames["top"]
        found = track(frames, self._detections).tracks if self._detections else ()
        if self.task.track_gripper and frames:
            times = np.array([f.time for f in frames], dtype=np.float64)
            found = (*found, gripper_track(recording.trace, times))
        if not found:
            return NO_TRACKS
        return format_tracks(Tracks(tracks=tuple(found), source="camera"))

    def _paper_tracks(self, motion: MotionFrames) -> str:
        shown = motion.frames()
        if not self._detections or not shown:
            return NO_TRACKS
        return format_paper_tracks(track(shown, self._detections))

    def ground_truth(self) -> GroundTruth | None:
        if self.task.check is None:
            return None
        verdict = self.task.check(self.world.recording().trace, self.scene)
        return GroundTruth(
            success=verdict.success, reason=verdict.reason, measured=dict(verdict.measured)
        )

    def sim_time(self) -> float:
        return self.world.time - self._attempt_t0

    # --- video -----------------------------------------------------------------------
    def start_video(self, path: Path) -> None:
        """Stream the front camera's frames from now on to path (an mp4), when
        config.records_video; a video already being written is finished first."""
        self.finish_video()
        if self.config.records_video:
            w, h = VIDEO_SIZE
            main, side = self.overlays.painter(aspect=w / h), self.overlays.painter(caption=False)
            self._video = self.world.video_writer(
                "behind", path, fps=self.config.video_fps, width=w, height=h,
                decorate=main.decorate, annotate=main.annotate, side="top", side_width=w,
                side_decorate=side.decorate, side_annotate=side.annotate,
                deferred=self._defer_video,
            )  # fmt: skip

    def attach_viewer(self, viewer: LiveViewer) -> None:
        """Let viewer follow the world from now on (with this episode's overlays)."""
        if not (self.config.records_video and self.config.overlays):
            self.world.add_step_callback(self._sample_overlays)
        self.world.add_step_callback(lambda world: viewer.offer(world.data))

    def show_verdicts(self, lines: list[str], hold_s: float = 2.0) -> None:
        """End the video on the verdicts: hold_s s of frames of the final scene with
        lines in the caption."""
        if self._video is None:
            return
        m, d = self.world.model, self.world.data
        t_end = float(d.time)
        self.overlays.verdicts(t_end + 0.5 / self._video.fps, lines)
        hold = mujoco.MjData(m)
        mujoco.mj_copyData(hold, m, d)
        hold.time = t_end + 1 / self._video.fps
        self._video.capture(hold, repeat=max(1, round(hold_s * self._video.fps)))

    def finish_video(self, keep: bool = True) -> Path | None:
        """Finish the mp4 of every attempt's front-camera frames (streamed to disk while the
        episode ran, or rendered now when deferred); its path, or None when video is off,
        no frame was recorded or keep is False (the video is dropped)."""
        if self._video is None:
            return None
        video, self._video = self._video, None
        if not keep:
            video.discard()
            return None
        return video.close()

    def hold(self) -> None:
        """Stop the robot where it is, when it can (HoldingRobot); else nothing."""
        if isinstance(self.robot, HoldingRobot):
            self.robot.hold()

    def close(self) -> None:
        if self._video is not None:
            self._video.close()
            self._video = None
        self.world.close()
