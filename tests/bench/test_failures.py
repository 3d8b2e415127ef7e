"""Each failure rule on records that show it (and successes get no category)."""

from __future__ import annotations

from typing import Any

from trajgen.agent.record import (
    AttemptRecord,
    BlockRecord,
    CallRecord,
    EpisodeRecord,
    GroundTruth,
    TokenCount,
    TurnRecord,
)
from trajgen.bench import FAILURE_CATEGORIES, classify_failure
from trajgen.bench.failures import printed_boxes
from trajgen.sim.types import ObjectSpec, SceneSpec

CAN = (
    'detect_object("can"): 1 found (m, rad)\n'
    "can: position [0.100, 0.500, 0.060], width 0.066, length 0.066, height 0.120, "
    "yaw_width 0.000, yaw_length 1.571"
)
BOX = (
    'detect_object("box"): 1 found (m, rad)\n'
    "box: position [0.100, 0.500, 0.030], width 0.040, length 0.120, height 0.060, "
    "yaw_width 0.500, yaw_length -1.071"
)
SCENE = SceneSpec((ObjectSpec("can_1", "can", 0.1, 0.5),))


def _call(name: str, *args: Any, error: str | None = None) -> CallRecord:
    return CallRecord(name=name, args=list(args), error=error)


def _descend(x: float, y: float, z: float, yaw: float = 0.0) -> CallRecord:
    return _call("execute_trajectory", [[x, y, 0.3, yaw], [x, y, z, yaw]])


def _record(
    calls: list[CallRecord],
    output: str = CAN,
    *,
    success: bool = False,
    end: str = "model_judged_success",
) -> EpisodeRecord:
    block = BlockRecord(
        kind="code", code="...", output=output, error=None, calls=calls, duration_s=0.1
    )
    turn = TurnRecord(
        index=0, reply="...", tokens=TokenCount(), llm_latency_s=0.0, from_cache=False,
        blocks=[block], feedback=None,
    )  # fmt: skip
    attempt = AttemptRecord(
        index=0, messages=[], turns=[turn], detected=["can"], tracks=None, judgement=None,
        ground_truth=GroundTruth(success=success, reason="r", measured={}), summary=None,
        end_reason=end, sim_time_s=1.0,  # type: ignore[arg-type]
    )  # fmt: skip
    return EpisodeRecord(
        task_id="t", instruction="i", trial=0, seed=0, llm="reference:t",
        scripted_reference=True, config={}, attempts=[attempt], success_ground_truth=success,
        success_model=None, end_reason=end, turns=1, tokens=TokenCount(), wall_s=1.0,  # type: ignore[arg-type]
        timings={}, video=None, git_commit=None, git_dirty=None,
    )  # fmt: skip


GOOD = [_call("detect_object", "can"), _call("open_gripper"), _descend(0.1, 0.5, 0.09),
        _call("close_gripper"), _descend(0.1, 0.5, 0.25)]  # fmt: skip


def test_success_has_no_category() -> None:
    assert classify_failure(_record(GOOD, success=True)).category is None


def test_loop_endings() -> None:
    assert classify_failure(_record(GOOD, end="non_executable")).category == "non_executable"
    assert classify_failure(_record(GOOD, end="budget_tokens")).category == "budget_exhausted"
    assert classify_failure(_record(GOOD, end="llm_error")).category == "unclassifiable"


def test_detection_that_found_nothing() -> None:
    out = 'detect_object("mug"): nothing matches. detect_object("objects") finds every object.'
    assert classify_failure(_record(GOOD, out)).category == "detection"
    found_later = out + "\n" + CAN.replace('"can"', '"mug"')
    assert classify_failure(_record(GOOD, found_later)).category != "detection"


def test_calibration_when_a_box_is_far_from_every_true_object() -> None:
    far = SceneSpec((ObjectSpec("can_1", "can", 0.2, 0.5),))
    assert classify_failure(_record(GOOD), far).category == "calibration"
    assert classify_failure(_record(GOOD), SCENE).category == "unclassifiable"


def test_rejected_trajectory_is_a_trajectory_function_failure() -> None:
    bad = [*GOOD[:2], _call("execute_trajectory", [[0, 0, -1, 0]], error="below the table")]
    result = classify_failure(_record(bad))
    assert result.category == "trajectory_function"
    assert "below the table" in result.rule


def test_task_planning() -> None:
    no_motion = [_call("detect_object", "can")]
    assert classify_failure(_record(no_motion)).category == "task_planning"
    no_detect = GOOD[1:]
    assert classify_failure(_record(no_detect)).category == "task_planning"
    closed_first = [_call("detect_object", "can"), _call("close_gripper"), *GOOD[2:]]
    assert classify_failure(_record(closed_first)).category == "task_planning"


def test_gripper_pose() -> None:
    beside = [*GOOD[:2], _descend(0.2, 0.5, 0.09), *GOOD[3:]]
    assert classify_failure(_record(beside)).category == "gripper_pose"
    above = [*GOOD[:2], _descend(0.1, 0.5, 0.2), *GOOD[3:]]
    assert "above" in classify_failure(_record(above)).rule
    box = [_call("detect_object", "box"), _descend(0.1, 0.5, 0.04, yaw=1.3), _call("close_gripper")]
    assert classify_failure(_record(box, BOX)).category == "gripper_pose"
    aligned = [_call("detect_object", "box"), _descend(0.1, 0.5, 0.04, yaw=0.5 + 3.1416),
               _call("close_gripper")]  # fmt: skip
    assert classify_failure(_record(aligned, BOX)).category == "unclassifiable"
    round_any_yaw = [*GOOD[:2], _descend(0.1, 0.5, 0.09, yaw=1.0), *GOOD[3:]]
    assert classify_failure(_record(round_any_yaw)).category == "unclassifiable"


def test_binary_gripper_value_marks_the_close_pose() -> None:
    # 1 = open, 0 = closed: closing at the bottom (z 0.09, inside the can's height) is a
    # plausible grasp; closing at the top (z 0.3) is a gripper_pose failure
    down_then_close = [[0.1, 0.5, 0.3, 0.0, 1.0], [0.1, 0.5, 0.09, 0.0, 0.0]]
    close_at_top = [[0.1, 0.5, 0.3, 0.0, 0.0], [0.1, 0.5, 0.09, 0.0, 0.0]]
    for poses, category in ((down_then_close, "unclassifiable"), (close_at_top, "gripper_pose")):
        calls = [_call("detect_object", "can"), _call("execute_trajectory", poses)]
        assert classify_failure(_record(calls)).category == category
    calls = [_call("detect_object", "can"), _call("execute_trajectory", close_at_top)]
    assert "0.300" in classify_failure(_record(calls)).rule


def test_every_category_is_a_known_one() -> None:
    cases = [_record(GOOD), _record(GOOD[1:]), _record(GOOD, end="budget_turns")]
    assert {classify_failure(r).category for r in cases} <= set(FAILURE_CATEGORIES)


def test_printed_boxes_parse_the_perception_printout() -> None:
    (box,) = printed_boxes(BOX)
    assert (box.name, box.x, box.length, box.yaw_width) == ("box", 0.1, 0.12, 0.5)
    assert box.top == 0.06
