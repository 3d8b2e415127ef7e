"""End-to-end controls over every registered task, through the real episode loop
(scene, sandbox worker, robot, perception, ground-truth check, the task's table-only judge):
the scripted reference succeeds, the null control (it only calls task_completed()) fails,
and the task's near miss fails for its named reason on the same scene as the reference.
Each episode runs once and is asserted every way: its ground truth, and the table judge's
verdict, which reads only the success-check message and must agree with the ground truth.
These rows are controls and scripted references, not a model's results."""

from __future__ import annotations

import pytest

from trajgen.agent import EpisodeConfig, EpisodeRecord, SilentObserver
from trajgen.llm import LLM, ScriptedLLM
from trajgen.tasks import TASKS
from trajgen.tasks.controls import CONTROL_LABEL
from trajgen.tasks.controls import NEAR_MISSES as CONTROL_NEAR_MISSES
from trajgen.wiring import TABLE_JUDGE_LABEL, run_episode

TRIALS = (0, pytest.param(1, marks=pytest.mark.slow))
NULL_REPLY = "```python\ntask_completed()\n```"
CONFIG = EpisodeConfig(video=False, max_attempts=1)

NEAR_MISS_REASONS = {
    "pick_rightmost_can": "lifted only",
    "place_apple_in_bowl": "is not inside",
    "push_can_right": "not pushed",
    "wipe_plate_with_sponge": "never touched the plate",
    "shake_mustard_bottle": "shaken 1 time",
    "stir_mug_with_spoon": "went only",
    "draw_star_with_pen": "not a five-pointed star",
    "wipe_table_avoid_plate": "touched the plate",
    "draw_circle_closed_gripper": "off the centre",
    "open_bottle_cap": "turned only",
    "insert_bread_into_toaster": "not",
    "unplug_charger": "still in the socket",
    "take_out_tissue": "still in the dispenser",
    "lower_lamp_brightness": "clockwise",
    "hang_towel_on_rack": "table",
}
"""The reason a task's near miss must fail for (tasks not listed: it must fail)."""
REPLAYED = ("pick_rightmost_can", "place_apple_in_bowl", "push_can_right")
"""Near misses whose first reply is replayed by a scripted model on the same scene."""
FAST_NEAR_MISSES = (*REPLAYED, "shake_mustard_bottle", "lower_lamp_brightness")
"""Near misses in the fast tier; the others run in the slow tier."""


def episode(task_id: str, llm: LLM | None = None, trial: int = 0, **kw: str) -> EpisodeRecord:
    return run_episode(
        task_id, llm, trial=trial, seed=0, config=CONFIG, observer=SilentObserver(), **kw
    )


def verdict(rec: EpisodeRecord) -> tuple[bool, str, dict[str, float]]:
    gt = rec.attempts[-1].ground_truth
    assert gt is not None, f"no ground truth ({rec.end_reason})"
    return gt.success, gt.reason, gt.measured


def errors(rec: EpisodeRecord) -> list[str]:
    return [b.error for a in rec.attempts for t in a.turns for b in t.blocks if b.error]


def first_printout(rec: EpisodeRecord) -> str:
    return rec.attempts[0].turns[0].blocks[0].output


def assert_table_judge_agrees(task_id: str, rec: EpisodeRecord) -> None:
    """The task's table-only judge gave the verdict, from the message alone, and it is
    the ground truth's."""
    judged = rec.attempts[-1].judgement
    assert judged is not None and judged.reply.startswith(TABLE_JUDGE_LABEL)
    judge = TASKS[task_id].table_judge
    assert judge is not None and judge(judged.prompt) is rec.success_ground_truth
    assert rec.success_model is rec.success_ground_truth, rec.attempts[-1].ground_truth


@pytest.mark.parametrize("trial", TRIALS)
@pytest.mark.parametrize("task_id", list(TASKS))
def test_reference_succeeds(task_id: str, trial: int) -> None:
    rec = episode(task_id, trial=trial)
    ok, reason, _ = verdict(rec)
    assert rec.scripted_reference and rec.llm.startswith("reference")
    assert ok, f"{task_id} trial {trial}: {reason}; errors: {errors(rec)}"
    assert not errors(rec)
    assert_table_judge_agrees(task_id, rec)


@pytest.mark.parametrize("task_id", list(TASKS))
def test_null_control_fails(task_id: str) -> None:
    rec = episode(task_id, control="null")
    ok, reason, _ = verdict(rec)
    assert rec.llm.startswith("control:null") and rec.scripted_reference
    assert not ok, f"{task_id}: the null control passed: {reason}"
    assert rec.success_ground_truth is False
    assert_table_judge_agrees(task_id, rec)


@pytest.mark.parametrize(
    "task_id",
    [t if t in FAST_NEAR_MISSES else pytest.param(t, marks=pytest.mark.slow) for t in TASKS],
)
def test_near_miss_fails_for_its_reason(task_id: str) -> None:
    rec = episode(task_id, control="near-miss")
    ok, reason, measured = verdict(rec)
    assert rec.llm == f"control:near-miss/{task_id}" and rec.scripted_reference
    assert rec.attempts[0].turns[0].reply.startswith(CONTROL_LABEL)
    assert not errors(rec), errors(rec)
    assert not ok and NEAR_MISS_REASONS.get(task_id, "") in reason, reason
    assert_table_judge_agrees(task_id, rec)
    if task_id == "pick_rightmost_can":
        assert 0.03 < measured["lift_m"] < 0.07, measured
    if task_id == "place_apple_in_bowl":
        assert measured["offset_m"] > measured["inner_radius_m"], measured
    if task_id in REPLAYED:
        # same trial and seed -> the same scene: replaying the first reply prints the same boxes
        replay = ScriptedLLM([rec.attempts[0].turns[0].reply] + [NULL_REPLY] * 4)
        assert first_printout(rec) == first_printout(episode(task_id, replay))


def test_every_task_has_a_near_miss_and_a_table_judge() -> None:
    assert set(CONTROL_NEAR_MISSES) == set(TASKS)
    assert all(t.table_judge is not None for t in TASKS.values())
    assert set(NEAR_MISS_REASONS) <= set(TASKS)
