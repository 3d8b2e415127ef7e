"""An attempt's track table and its ground truth in a simulated world: the top-camera
frames kept for tracking (or, in track "paper", the frames the authors' judge read:
trajgen.environments.motion_frames), the front-camera frames of a judge that sees
frames, the table printed for the model and the task's success check."""

from __future__ import annotations

from collections.abc import Sequence
from contextlib import AbstractContextManager, nullcontext

import numpy as np

from trajgen.agent.config import EpisodeConfig
from trajgen.agent.record import GroundTruth
from trajgen.environments.detections import NO_TRACKS
from trajgen.environments.motion_frames import MotionFrames
from trajgen.perception import (
    BoxMemo,
    Detection,
    Tracks,
    format_paper_tracks,
    format_tracks,
    gripper_track,
    track,
)
from trajgen.robots import CONTROL_PERIOD, Robot
from trajgen.sim import FrameStream, SceneSpec, World
from trajgen.tasks import Task

__all__ = ["JUDGE_FRONT_HZ", "TRACKING_SIZE", "AttemptTracks"]

TRACKING_SIZE = (320, 240)
"""px of the top-down frames kept for object tracks."""
JUDGE_FRONT_HZ = 2.0
"""Hz at which front-camera frames are kept for a judge that sees frames."""


class AttemptTracks:
    """What an attempt keeps of the world for its track table and judge, and the table.

    Track "paper" renders the frames the authors' judge read (MotionFrames: one when
    detect_object first looks, then one per 20 poses of motion); track "dense" records
    top-camera frames at config.track_hz (streams). A judge that sees frames (config.judge
    other than "tracks") also gets RGB top frames and front frames at JUDGE_FRONT_HZ.
    """

    def __init__(
        self, task: Task, scene: SceneSpec, world: World, robot: Robot, config: EpisodeConfig
    ) -> None:
        self.task = task
        self.scene = scene
        self.world = world
        frames = config.judge != "tracks"
        self.motion: MotionFrames | None = None
        if config.track == "paper":
            pose_s = float(getattr(robot, "control_period", CONTROL_PERIOD))
            self.motion = MotionFrames(world, pose_s, TRACKING_SIZE)
        streams: list[FrameStream] = []
        w, h = TRACKING_SIZE
        if frames or self.motion is None:
            streams.append(
                FrameStream(
                    "top",
                    fps=config.track_hz,
                    width=w,
                    height=h,
                    rgb=frames,
                    depth=True,
                    segmentation=True,
                )
            )
        if frames:
            streams.append(
                FrameStream(
                    "front",
                    fps=min(config.track_hz, JUDGE_FRONT_HZ),
                    width=w,
                    height=h,
                    rgb=True,
                    depth=False,
                    segmentation=False,
                )
            )
        self.streams: tuple[FrameStream, ...] = tuple(streams)
        """What the world records while an attempt runs (World.start_recording)."""
        self.boxes = BoxMemo()
        """The attempt's boxes fitted so far: its table is printed for the judge and again
        for the record, over the same frames."""

    def begin_attempt(self) -> None:
        """Forget the last attempt's paper frames and boxes."""
        if self.motion is not None:
            self.motion.reset()
        self.boxes = BoxMemo()

    def looked(self) -> None:
        """detect_object looked at the scene (the paper's first frame)."""
        if self.motion is not None:
            self.motion.start()

    def moving(self) -> AbstractContextManager[None]:
        """A context the arm follows poses inside (the paper's frames are rendered then)."""
        return self.motion.moving() if self.motion is not None else nullcontext()

    def table(self, detections: Sequence[Detection]) -> str:
        """The track table of the attempt: every detected object over the recorded top
        frames, and the gripper itself for a task whose criterion needs it (track
        "dense"); or every detected object at the frames the paper's judge read, nothing
        else (track "paper")."""
        if self.motion is not None:
            shown = self.motion.frames()
            if not detections or not shown:
                return NO_TRACKS
            return format_paper_tracks(track(shown, detections, memo=self.boxes))
        recording = self.world.recording()
        frames = recording.frames["top"]
        found = track(frames, detections, memo=self.boxes).tracks if detections else ()
        if self.task.track_gripper and frames:
            times = np.array([f.time for f in frames], dtype=np.float64)
            found = (*found, gripper_track(recording.trace, times))
        if not found:
            return NO_TRACKS
        return format_tracks(Tracks(tracks=tuple(found), source="camera"))

    def ground_truth(self) -> GroundTruth | None:
        """The task's success check over the attempt's ground-truth trace; None when the
        task has none."""
        if self.task.check is None:
            return None
        verdict = self.task.check(self.world.recording().trace, self.scene)
        return GroundTruth(
            success=verdict.success, reason=verdict.reason, measured=dict(verdict.measured)
        )
