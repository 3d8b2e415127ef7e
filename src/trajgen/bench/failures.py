"""Failure categories, assigned from an episode's record by documented rules.

The paper sorts its failures by hand into five modes (gripper pose prediction, task
planning, trajectory-function definition, object detection, camera calibration); we
add two the loop reports itself (non-executable output, budget exhausted), and keep
whatever the rules cannot place as "unclassifiable" rather than guessing.

Rules, tried in this order on a failed episode (ground truth not success); all but the
first three read the LAST attempt, the one the ground truth judged:

1. crashed (the harness raised; handled by the runner) or the model backend failed
   (end reason "llm_error"): unclassifiable — the record says nothing about the model.
2. non_executable: the episode (or its last attempt) ended because the model's output
   could not be run after the allowed corrections.
3. budget_exhausted: it ended on the turn, token or wall-time budget.
4. detection: a detect_object query's last printout in the attempt found nothing
   ("nothing matches") or could not measure what it saw.
5. calibration: a printed box centre lies more than CALIBRATION_TOLERANCE_M (in x-y)
   from every object's true position at the start of the attempt (needs the scene;
   the simulated camera is exact, so this fires only when box fitting is off).
6. trajectory_function: an execute_trajectory call of the attempt was rejected (the
   code produced poses the safety layer refused: outside the workspace, below the
   table, too large a step, wrong shape).
7. task_planning: the attempt executed no trajectory, never called detect_object, or
   closed the gripper before any trajectory had run (grasping without approaching).
8. gripper_pose: where the gripper first closed (the last pose before close_gripper,
   or the first pose with gripper value 0, closed, in the binary mode), the nearest printed box
   is more than half its length away in x-y, or the tool point is above that box's
   top, or (for a box with distinct sides) the yaw is more than YAW_TOLERANCE_RAD
   from both of its side directions.
9. otherwise unclassifiable: the record shows a plausible attempt that still failed
   (e.g. an object slipped or was placed just outside the target).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from trajgen.agent.record import AttemptRecord, CallRecord, EpisodeRecord
from trajgen.angles import fold
from trajgen.perception import Detection, parse_printout
from trajgen.prompts import CLOSE_GRIPPER, DETECT_OBJECT, EXECUTE_TRAJECTORY
from trajgen.sim.types import SceneSpec
from trajgen.trajectory import GRIPPER_CLOSED

__all__ = [
    "CALIBRATION_TOLERANCE_M",
    "YAW_TOLERANCE_RAD",
    "Classification",
    "PrintedBox",
    "classify_failure",
    "printed_boxes",
]

CALIBRATION_TOLERANCE_M = 0.04
YAW_TOLERANCE_RAD = 0.35
_ROUND_M = 0.01
"""Sides within 1 cm of each other: the box has no usable yaw (a can, a ball)."""


@dataclass(frozen=True)
class Classification:
    """category: a FAILURE_CATEGORIES value, or None for a success. rule: why, one line."""

    category: str | None
    rule: str


PrintedBox = Detection
"""A box as detect_object printed it (read back by trajgen.perception.parse_printout)."""


def _outputs(attempt: AttemptRecord) -> list[str]:
    return [b.output for t in attempt.turns for b in t.blocks]


def _calls(attempt: AttemptRecord) -> list[CallRecord]:
    return [c for t in attempt.turns for b in t.blocks for c in b.calls]


def printed_boxes(text: str) -> list[PrintedBox]:
    """Every box line of detect_object printouts in text."""
    return [d for section in parse_printout(text) for d in section.measured]


def _failed_queries(attempt: AttemptRecord) -> list[str]:
    last: dict[str, bool] = {}
    for text in _outputs(attempt):
        for section in parse_printout(text):
            last[section.query] = bool(section.measured)
    return [q for q, ok in last.items() if not ok]


def _angle_gap(a: float, b: float) -> float:
    """|a - b| modulo pi (a gripper turned by pi closes the same way)."""
    return abs(fold(a - b))


def _close_pose(calls: Sequence[CallRecord]) -> list[float] | None:
    last: list[float] | None = None
    for call in calls:
        if call.name == CLOSE_GRIPPER.name and call.error is None:
            return last
        if call.name != EXECUTE_TRAJECTORY.name or call.error is not None or not call.args:
            continue
        poses = call.args[0]
        if not isinstance(poses, list):
            continue
        for pose in poses:
            if isinstance(pose, list) and len(pose) >= 4:
                if len(pose) >= 5 and float(pose[4]) == GRIPPER_CLOSED:
                    return [float(v) for v in pose[:4]]
                last = [float(v) for v in pose[:4]]
    return None


def _gripper_pose_problem(pose: Sequence[float], boxes: Sequence[PrintedBox]) -> str | None:
    x, y, z, yaw = pose[:4]
    box = min(boxes, key=lambda b: math.hypot(b.x - x, b.y - y))
    off = math.hypot(box.x - x, box.y - y)
    if off > box.length / 2:
        return f"closed {off * 100:.1f} cm from {box.name}'s centre, beside it"
    if z > box.top:
        return f"closed at z {z:.3f} m, above {box.name}'s top {box.top:.3f} m"
    if box.length - box.width > _ROUND_M:
        gap = min(_angle_gap(yaw, box.yaw_width), _angle_gap(yaw, box.yaw_length))
        if gap > YAW_TOLERANCE_RAD:
            return f"closed at yaw {yaw:.2f} rad, {gap:.2f} rad off {box.name}'s sides"
    return None


def _calibration_problem(boxes: Sequence[PrintedBox], scene: SceneSpec) -> str | None:
    if not scene.objects:
        return None
    for box in boxes:
        gap = min(math.hypot(box.x - o.x, box.y - o.y) for o in scene.objects)
        if gap > CALIBRATION_TOLERANCE_M:
            return f"{box.name} printed {gap * 100:.1f} cm from every true object position"
    return None


def classify_failure(record: EpisodeRecord, scene: SceneSpec | None = None) -> Classification:
    """The failure category of an episode by the module's rules (None for a success).

    scene: the episode's scene description, for the calibration rule (skipped without).
    """
    if record.success_ground_truth:
        return Classification(None, "succeeded")
    if record.end_reason == "llm_error":
        return Classification("unclassifiable", "the model backend failed")
    last = record.attempts[-1] if record.attempts else None
    if record.end_reason == "non_executable" or (last and last.end_reason == "non_executable"):
        return Classification("non_executable", "the output could not be run after corrections")
    if record.end_reason.startswith("budget_"):
        return Classification("budget_exhausted", f"ended on {record.end_reason}")
    if last is None:
        return Classification("unclassifiable", "no attempt recorded")
    failed = _failed_queries(last)
    if failed:
        return Classification("detection", f"detect_object found nothing for {failed[0]!r}")
    boxes = [b for text in _outputs(last) for b in printed_boxes(text)]
    if scene is not None:
        problem = _calibration_problem(boxes, scene)
        if problem:
            return Classification("calibration", problem)
    calls = _calls(last)
    rejected = [c for c in calls if c.name == EXECUTE_TRAJECTORY.name and c.error is not None]
    if rejected:
        return Classification(
            "trajectory_function", f"a trajectory was rejected: {rejected[0].error}"
        )
    executed = [i for i, c in enumerate(calls) if c.name == EXECUTE_TRAJECTORY.name]
    if not executed:
        return Classification("task_planning", "no trajectory was executed")
    if not any(c.name == DETECT_OBJECT.name for c in calls):
        return Classification("task_planning", "no object was detected before moving")
    closes = [i for i, c in enumerate(calls) if c.name == CLOSE_GRIPPER.name]
    if closes and closes[0] < executed[0]:
        return Classification("task_planning", "the gripper closed before any trajectory ran")
    pose = _close_pose(calls)
    if pose is not None and boxes:
        problem = _gripper_pose_problem(pose, boxes)
        if problem:
            return Classification("gripper_pose", problem)
    return Classification("unclassifiable", "no rule matched the record")
