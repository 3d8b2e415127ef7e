"""A task's world as the model reaches it when the robot is real: the same API as in
simulation over a Robot (through its protocol) and a camera (a
trajgen.perception.sources.FrameSource), with no simulator behind either.

detect_object segments the camera's frame read at the start of each attempt; a frame
is read after every motion and gripper action, and the objects detect_object found are
followed through those frames by a Tracker (default: a ResegmentTracker over the
episode's segmenter, asked the attempt's queries). Its tracks are the success check's
table. There is no ground truth: the model's verdict is the only one. The world cannot
be reset: a re-plan sends the robot home and continues from the scene as it is.

A recorded source ends; HoldLastFrame makes it a camera that always has a frame "now".
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import replace

from trajgen.agent.config import EpisodeConfig
from trajgen.agent.record import GroundTruth
from trajgen.environments.detections import NO_TRACKS
from trajgen.environments.handlers import RobotHandlers
from trajgen.errors import InvalidValueError
from trajgen.perception import (
    Detection,
    DetectionResult,
    EndOfStreamError,
    FrameSource,
    ResegmentTracker,
    Segmenter,
    Tracker,
    detect,
    format_tracks,
)
from trajgen.robots import Robot
from trajgen.sim.types import Frame

__all__ = [
    "HELD_FRAME_STEP",
    "REAL_TRACK_ERROR",
    "HoldLastFrame",
    "RealEnvironment",
    "TrackerFactory",
    "resegment_tracker",
]

TrackerFactory = Callable[[Segmenter, tuple[str, ...]], Tracker]
"""Builds the attempt's tracker from the episode's segmenter and the attempt's queries."""

REAL_TRACK_ERROR = (
    "track 'paper' needs a frame at every pose the arm follows, which only the simulator "
    "renders; a real robot's judge reads track 'dense'"
)
HELD_FRAME_STEP = 1e-3
"""s, the least a held frame's time advances past the previous read's."""


def resegment_tracker(segmenter: Segmenter, queries: tuple[str, ...]) -> Tracker:
    """The default tracker: re-segments every frame with segmenter, asked the queries
    detect_object was asked (a learned model answers only what it is asked)."""
    return ResegmentTracker(segmenter, queries=queries)


class HoldLastFrame:
    """A FrameSource over a recording (or any source that ends) that never ends: each
    read() advances to the recording's next frame, with its recorded time; once the
    recording is used up every read() repeats its last frame, stamped with the time of
    the read (the last recorded time + s elapsed on the monotonic clock since the end,
    at least HELD_FRAME_STEP after the previous read), so the scene stands still as
    last recorded and frame times keep increasing. close() closes the source."""

    def __init__(self, source: FrameSource) -> None:
        self.source = source
        self._last: Frame | None = None
        self._ended_at: float | None = None
        self._time = float("-inf")

    def read(self) -> Frame:
        if self._ended_at is None:
            try:
                frame = self.source.read()
            except EndOfStreamError:
                if self._last is None:
                    raise
                self._ended_at = time.monotonic()
            else:
                self._last, self._time = frame, frame.time
                return frame
        assert self._last is not None
        now = self._last.time + (time.monotonic() - self._ended_at)
        self._time = max(now, self._time + HELD_FRAME_STEP)
        return replace(self._last, time=self._time)

    def close(self) -> None:
        self.source.close()


class RealEnvironment(RobotHandlers):
    """An Environment over a real robot and a camera: the main prompt's tools of
    handlers.RobotHandlers, seeing through the camera.

    segmenter: what detect_object segments with (a model segmenter: a real camera has
    no simulator labels). tracker: builds the attempt's Tracker from the segmenter and
    the attempt's queries (default: resegment_tracker). The robot and camera belong to
    the caller, who closes them. config.track must be "dense" (REAL_TRACK_ERROR) and
    config.between_attempts is always arm-home in effect (the robot goes home).
    """

    def __init__(
        self,
        robot: Robot,
        camera: FrameSource,
        segmenter: Segmenter,
        config: EpisodeConfig,
        *,
        tracker: TrackerFactory = resegment_tracker,
    ) -> None:
        if config.track != "dense":
            raise InvalidValueError(REAL_TRACK_ERROR)
        self.robot = robot
        self.camera = camera
        self.segmenter = segmenter
        self.config = config
        self.tracker = tracker
        self._start: Frame | None = None
        self._kept: list[Frame] = []
        self._queries: list[str] = []
        self._found = []
        self._detections: list[Detection] = []
        self._completed = False
        self._t0 = time.monotonic()

    # --- how detect_object sees, and what the tools add (handlers.RobotHandlers) --------
    def _detect(self, query: str) -> DetectionResult:
        if self._start is None:
            self._start = self.camera.read()
            self._kept.append(self._start)
        return detect(self._start, query, self.segmenter)

    def _acted(self) -> None:
        """Keep the camera's frame after an action, for the track table."""
        if self._queries:
            self._kept.append(self.camera.read())

    # --- what the loop asks --------------------------------------------------------
    def begin_attempt(self, index: int) -> None:
        if index:
            self.robot.home()
        self._start = None
        self._kept = []
        self._queries = []
        self._found = []
        self._detections = []
        self._completed = False
        self._t0 = time.monotonic()

    def tracks(self) -> str:
        """The track table of each object detect_object found, followed by the tracker
        through the frames read in this attempt (the first is the one detected in)."""
        if not self._detections or not self._kept:
            return NO_TRACKS
        tracker = self.tracker(self.segmenter, tuple(dict.fromkeys(self._queries)))
        return format_tracks(tracker.track(self._kept, self._detections).to_tracks())

    def ground_truth(self) -> GroundTruth | None:
        return None

    def sim_time(self) -> float:
        """s of wall time since the attempt began (the robot's time is real time)."""
        return time.monotonic() - self._t0

    def close(self) -> None:
        """Nothing to release here; the robot's and camera's owners close them."""
