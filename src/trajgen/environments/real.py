"""A task's world as the model reaches it when the robot is real: the same API as in
simulation over a Robot (through its protocol) and a camera (a source of frames), with
no simulator behind either.

detect_object segments the camera's frame taken at the start of each attempt; a frame
is kept after every motion and gripper action, and the track table re-detects each
detected object in those frames (matched by the name its detection printed). There is
no ground truth: the model's verdict is the only one. The world cannot be reset: a
re-plan sends the robot home and continues from the scene as it is.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from trajgen.agent.config import EpisodeConfig
from trajgen.agent.record import DetectedBox, GroundTruth
from trajgen.environments.detections import detected_box
from trajgen.perception import (
    Box3D,
    DetectionResult,
    Segmenter,
    Track,
    Tracks,
    detect,
    format_tracks,
)
from trajgen.robots import Robot
from trajgen.sandbox import Reply
from trajgen.sim.types import Frame
from trajgen.trajectory import GRIPPER_CLOSED, validate_trajectory

__all__ = ["FrameSource", "RealEnvironment"]


class FrameSource(Protocol):
    """A camera: frames with RGB, depth (float32 m, NaN = invalid), the camera's
    intrinsics and pose in the world frame (Frame.camera), and the time they were taken."""

    def frame(self) -> Frame:
        """The camera's frame now."""
        ...


class RealEnvironment:
    """An Environment over a real robot and a camera.

    instruction: the command (for the record only). segmenter: what detect_object
    segments with (a model segmenter: a real camera has no simulator labels).
    """

    def __init__(
        self,
        robot: Robot,
        camera: FrameSource,
        segmenter: Segmenter,
        config: EpisodeConfig,
    ) -> None:
        self.robot = robot
        self.camera = camera
        self.segmenter = segmenter
        self.config = config
        self._start: Frame | None = None
        self._kept: list[Frame] = []
        self._queries: list[str] = []
        self._found: list[DetectedBox] = []
        self._completed = False
        self._t0 = time.monotonic()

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

    def _refuse_after_completion(self, name: str) -> None:
        if self._completed:
            raise RuntimeError(
                f"{name}() was refused: task_completed() was already called, which ends the "
                "attempt; put task_completed() last, after every motion"
            )

    def _detect(self, frame: Frame, query: str) -> DetectionResult:
        return detect(frame, query, self.segmenter)

    def detect_object(self, object_name: object) -> Reply:
        self._refuse_after_completion("detect_object")
        if not isinstance(object_name, str) or not object_name.strip():
            raise ValueError(
                f"detect_object takes the object's name as a non-empty string, e.g. "
                f'detect_object("red apple"); got {object_name!r}'
            )
        if self._start is None:
            self._start = self.camera.frame()
            self._kept.append(self._start)
        result = self._detect(self._start, object_name)
        self._queries.append(object_name)
        self._found.extend(
            detected_box(object_name, d.name, b)
            for d, b in zip(result.detections, result.boxes, strict=True)
        )
        return Reply(value=None, text=result.text)

    def execute_trajectory(self, trajectory: object) -> None:
        self._refuse_after_completion("execute_trajectory")
        if self.config.variant().with_gripper_value:
            arr = validate_trajectory(trajectory, self.robot.limits, with_gripper=True)
            self.robot.check(arr[:, :4])  # every pose checked before anything moves
            closed = self.robot.gripper_state().closed
            start = 0
            for i in range(len(arr) + 1):
                if i < len(arr) and bool(arr[i, 4] == GRIPPER_CLOSED) == closed:
                    continue
                if i > start:
                    self.robot.execute(arr[start:i, :4])
                if i < len(arr):
                    closed = bool(arr[i, 4] == GRIPPER_CLOSED)
                    (self.robot.close_gripper if closed else self.robot.open_gripper)()
                    start = i
        else:
            self.robot.execute(self.robot.check(trajectory))
        self._keep()

    def open_gripper(self) -> None:
        self._refuse_after_completion("open_gripper")
        self.robot.open_gripper()
        self._keep()

    def close_gripper(self) -> None:
        self._refuse_after_completion("close_gripper")
        self.robot.close_gripper()
        self._keep()

    def task_completed(self) -> None:
        self._completed = True

    def _keep(self) -> None:
        """Keep the camera's frame after an action, for the track table."""
        if self._queries:
            self._kept.append(self.camera.frame())

    # --- what the loop asks --------------------------------------------------------
    def begin_attempt(self, index: int) -> None:
        if index:
            self.robot.home()
        self._start = None
        self._kept = []
        self._queries = []
        self._found = []
        self._completed = False
        self._t0 = time.monotonic()

    @property
    def completed_called(self) -> bool:
        return self._completed

    def take_completed(self) -> bool:
        done, self._completed = self._completed, False
        return done

    def detected(self) -> list[str]:
        return list(self._queries)

    def detections(self) -> list[DetectedBox]:
        return list(self._found)

    def tracks(self) -> str:
        """Each detected object over the kept frames, re-detected in every frame under
        the query that found it and matched by its printed name."""
        names = list(dict.fromkeys((d.query, d.name) for d in self._found))
        if not names or not self._kept:
            return "No object was detected in this attempt, so there are no tracks."
        per_frame = [
            {q: self._detect(f, q) for q in dict.fromkeys(q for q, _ in names)} for f in self._kept
        ]
        times = np.array([f.time for f in self._kept], dtype=np.float64) - self._kept[0].time
        found = tuple(
            _track(name, times, [_box_named(r[query], name) for r in per_frame])
            for query, name in names
        )
        return format_tracks(Tracks(tracks=found, source="camera"))

    def judge(self) -> GroundTruth | None:
        return None

    def sim_time(self) -> float:
        """s of wall time since the attempt began (the robot's time is real time)."""
        return time.monotonic() - self._t0

    def close(self) -> None:
        """Nothing to release here; the robot's and camera's owners close them."""


def _box_named(result: DetectionResult, name: str) -> Box3D | None:
    for d, b in zip(result.detections, result.boxes, strict=True):
        if d.name == name:
            return b
    return None


def _track(name: str, times: NDArray[np.float64], boxes: list[Box3D | None]) -> Track:
    """name's track from its box in each frame (None: not found there); sizes from the
    first frame it was found in."""
    nan = float("nan")
    first = next((b for b in boxes if b is not None), None)
    return Track(
        name=name, object_name=name, time=times,
        position=np.array([b.center if b else (nan, nan, nan) for b in boxes], dtype=np.float64),
        top_z=np.array([b.top_z if b else nan for b in boxes], dtype=np.float64),
        yaw=np.array([b.yaw_width if b else nan for b in boxes], dtype=np.float64),
        found=np.array([b is not None for b in boxes], dtype=np.bool_),
        width=first.width if first else nan, length=first.length if first else nan,
        height=first.height if first else nan, round=bool(first.round) if first else False,
    )  # fmt: skip
