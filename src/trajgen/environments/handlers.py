"""The main prompt's tools over a Robot and a detector (trajgen.prompts.RobotApi), shared
by the simulated and the real environment: what each call checks, records and refuses,
and how a trajectory is followed (with the gripper values of the binary gripper mode).
An environment says how detect_object sees (_detect) and may add to what a call does
(the hooks _detected, _planned, _moving, _acted)."""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from contextlib import AbstractContextManager, nullcontext

from trajgen.agent.config import EpisodeConfig
from trajgen.environments.attempt import AttemptLog
from trajgen.environments.detections import detected_box, track_new
from trajgen.environments.refusals import as_told
from trajgen.perception import Detection, DetectionResult
from trajgen.prompts import CLOSE_GRIPPER, DETECT_OBJECT, EXECUTE_TRAJECTORY, OPEN_GRIPPER
from trajgen.robots import Robot
from trajgen.sandbox import Reply
from trajgen.trajectory import GRIPPER_CLOSED, validate_trajectory

__all__ = ["RobotHandlers", "follow"]


def _query(object_name: object) -> str:
    if not isinstance(object_name, str) or not object_name.strip():
        raise ValueError(
            f"{DETECT_OBJECT.name} takes the object's name as a non-empty string, e.g. "
            f'{DETECT_OBJECT.name}("red apple"); got {object_name!r}'
        )
    return object_name


def follow(
    robot: Robot,
    trajectory: object,
    with_gripper: bool,
    moving: Callable[[], AbstractContextManager[None]] = nullcontext,
) -> None:
    """Have robot follow trajectory; with_gripper: each pose's fifth value opens
    (GRIPPER_OPEN) or closes (GRIPPER_CLOSED) the gripper where it changes, every pose
    checked before anything moves. moving: a context entered around each stretch the
    arm follows."""
    if not with_gripper:
        with moving():
            robot.execute(trajectory)  # type: ignore[arg-type]  # validated by execute
        return
    arr = validate_trajectory(trajectory, robot.limits, with_gripper=True)
    robot.check(arr[:, :4])
    start = 0
    closed = robot.gripper_state().closed
    wanted = arr[:, 4] == GRIPPER_CLOSED
    for i in range(len(arr) + 1):
        if i < len(arr) and bool(wanted[i]) == closed:
            continue
        if i > start:
            with moving():
                robot.execute(arr[start:i, :4])
        if i < len(arr):
            closed = bool(wanted[i])
            (robot.close_gripper if closed else robot.open_gripper)()
            start = i


class RobotHandlers(AttemptLog, ABC):
    """The main prompt's tools over self.robot, as self.config's prompt variant tells
    them: refused once task_completed() was called, a refused trajectory stating only
    what the variant told (environments.refusals), every detection recorded and the
    objects found tracked once (self._detections)."""

    robot: Robot
    config: EpisodeConfig
    _detections: list[Detection]

    def detect_object(self, object_name: object) -> Reply:
        self._refuse_after_completion(DETECT_OBJECT.name)
        query = _query(object_name)
        result = self._detect(query)
        self._queries.append(query)
        self._found.extend(
            detected_box(query, d.name, b)
            for d, b in zip(result.detections, result.boxes, strict=True)
        )
        track_new(self._detections, result.detections)
        self._detected(query, result)
        return Reply(value=None, text=result.text)

    def execute_trajectory(self, trajectory: object) -> None:
        self._refuse_after_completion(EXECUTE_TRAJECTORY.name)
        self._planned(trajectory)
        variant = self.config.variant()
        with as_told(variant):
            follow(self.robot, trajectory, variant.with_gripper_value, self._moving)
        self._acted()

    def open_gripper(self) -> None:
        self._refuse_after_completion(OPEN_GRIPPER.name)
        self.robot.open_gripper()
        self._acted()

    def close_gripper(self) -> None:
        self._refuse_after_completion(CLOSE_GRIPPER.name)
        self.robot.close_gripper()
        self._acted()

    @abstractmethod
    def _detect(self, query: str) -> DetectionResult:
        """What detect_object(query) finds (in the attempt's start frame)."""

    def _detected(self, query: str, result: DetectionResult) -> None:
        """After detect_object(query) found result (nothing by default)."""

    def _planned(self, trajectory: object) -> None:
        """Before a trajectory is followed, as the model gave it (nothing by default)."""

    def _moving(self) -> AbstractContextManager[None]:
        """A context entered around each stretch of motion (by default: nothing)."""
        return nullcontext()

    def _acted(self) -> None:
        """After a motion or gripper action that ran without an error (nothing by default)."""
