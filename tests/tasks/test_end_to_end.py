"""End-to-end controls over every registered task, through the real episode loop
(scene, sandbox worker, robot, perception, ground-truth check, the task's table-only judge):
the scripted reference succeeds, the null control (it only calls task_completed()) fails,
and the task's near miss fails for its named reason on the same scene as the reference.
Each episode runs once and is asserted every way: its ground truth, and the table judge's
verdict, which reads only the judge message and must agree with the ground truth
(except where a near miss is too near for the table to tell: TABLE_CANNOT_TELL). Each near
miss misses its criterion by a small margin, computed from the check's measured values.
These rows are controls and scripted references, not a model's results."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping

import pytest

from trajgen.agent import EpisodeConfig, EpisodeRecord, SilentObserver
from trajgen.llm import LLM, ScriptedLLM
from trajgen.sim.kinds_fixtures import TOASTER_SLOT as SLOT
from trajgen.tasks import TASKS
from trajgen.tasks.controls import CONTROL_LABEL
from trajgen.tasks.controls import NEAR_MISSES as CONTROL_NEAR_MISSES
from trajgen.wiring import TABLE_JUDGE_LABEL, RunOptions, run_episode

TRIALS = (0, pytest.param(1, marks=pytest.mark.slow))
NULL_REPLY = "```python\ntask_completed()\n```"
CONFIG = EpisodeConfig(video=False, max_attempts=1)

NEAR_MISS_REASONS = {
    "pick_rightmost_can": "lifted only",
    "place_apple_in_bowl": "is not inside",
    "push_can_right": "moved only",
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
SMALL = 0.3
"""A near miss of a measured criterion misses it by at most this share of the criterion's
own value (e.g. a lift of >= 7 cm where 10 cm are needed)."""
CLOSE_M = 0.025
"""m, a near miss of a criterion of contact or containment ends at most this far from
where it would hold (e.g. a ball resting against the cup's outside wall)."""

Measured = Mapping[str, float]
Margin = tuple[Callable[[Measured], float], Callable[[Measured], float]]
"""(how far the near miss fell short, in the criterion's unit; the most that is near)."""


def _short_of(value: str, need: str | float) -> Margin:
    """A value that must reach `need` (a measured key or a number): share SMALL of it."""

    def required(m: Measured) -> float:
        return m[need] if isinstance(need, str) else need

    return (lambda m: required(m) - m[value]), (lambda m: SMALL * required(m))


def _over(value: str, limit: str | float, allowed: float | None = None) -> Margin:
    """A value that must stay at or under `limit`; near: over it by at most SMALL of it,
    or by `allowed` when given."""

    def lim(m: Measured) -> float:
        return m[limit] if isinstance(limit, str) else limit

    return (lambda m: m[value] - lim(m)), (lambda m: SMALL * lim(m) if allowed is None else allowed)


def _rise(value: str, start: str, need: str) -> Margin:
    """A height that must rise from `start` to above `need`: near is within SMALL of the rise."""
    return (lambda m: m[need] - m[value]), (lambda m: SMALL * (m[need] - m[start]))


_LIFT = _short_of("lift_m", "required_m")
_NEAR = _over("gap_m", "required_m")
_MOVED = _short_of("moved_m", "required_m")
_OUTSIDE = ((lambda m: m["surface_gap_m"]), (lambda m: CLOSE_M))
NEAR_MISS_MARGINS: dict[str, Margin] = {
    "pick_left_chip_bag": _LIFT,
    "pick_rightmost_can": _LIFT,
    "pick_middle_fruit": _LIFT,
    "pick_chip_bag_right_of_can": _LIFT,
    "pick_up_bowl": _LIFT,
    "move_right_fruit_to_bottle": _NEAR,
    "move_banana_near_pear": _NEAR,
    "move_lonely_object": _NEAR,
    "push_left_bottle_to_orange": _NEAR,
    "push_can_right": _MOVED,
    "move_pan_left": _MOVED,
    "clean_can_with_sponge": ((lambda m: m["closest_m"]), (lambda m: CLOSE_M)),
    "wipe_plate_with_sponge": ((lambda m: m["closest_m"]), (lambda m: CLOSE_M)),
    "place_apple_in_bowl": _OUTSIDE,
    "drop_ball_into_cup": _OUTSIDE,
    "insert_bread_into_toaster": (
        (lambda m: max(abs(m["slot_x_m"]) - SLOT[0], abs(m["slot_y_m"]) - SLOT[1])),
        (lambda m: CLOSE_M),
    ),
    "shake_mustard_bottle": ((lambda m: m["required"] - m["shakes"]), (lambda m: 1.0)),
    "stir_mug_with_spoon": _short_of("stirred_rad", math.pi),
    "open_bottle_cap": _short_of("turned_rad", "required_rad"),
    "lower_lamp_brightness": (
        (lambda m: m["required_rad"] - m["turned_rad"]),
        (lambda m: math.radians(20.0)),
    ),
    "draw_star_with_pen": _over("chamfer_m", 0.008),
    "draw_circle_closed_gripper": _over("centre_off_m", 0.015),
    "align_bottle_vertically": _over("off_axis_rad", "tolerance_rad"),
    "unplug_charger": _rise("bottom_z_m", "start_bottom_z_m", "required_m"),
    "take_out_tissue": _rise("lowest_z_m", "start_lowest_z_m", "required_m"),
    "wipe_table_avoid_plate": ((lambda m: m["plate_overlap_m"]), (lambda m: CLOSE_M)),
}
"""Per task: how far its near miss fell short of the criterion, from the check's measured
values, and the most that still counts as near. The dimmer's turn must be anticlockwise:
near is a small turn the wrong way (within 20 deg of the 5 needed). The table wipe must
never touch the plate: near is grazing it (the sponge comes at most CLOSE_M nearer the
plate than where it first touched)."""
CATEGORICAL_NEAR_MISSES = {
    "knock_over_left_bottle": "a bottle stands or lies: the near miss knocks over the other",
    "take_apple_out_of_bowl": "the apple is in the bowl or out: it goes back in",
    "move_can_to_bottom": "the can is set down or not: it is carried there and kept held",
    "hang_towel_on_rack": "the towel hangs or falls: it is dropped in front of the rack",
}
"""Near misses of a criterion with no near side to miss by, and what they do instead."""


TABLE_CANNOT_TELL = {
    "pick_up_bowl": (
        "the top camera sees the pinched rim rise, not how far the bowl's far side hangs: "
        "its box rises over 10 cm while its lowest point stays under"
    ),
    "move_banana_near_pear": (
        "a curved banana's box reaches past its body: the boxes end under 5 cm apart "
        "while the banana itself stays over"
    ),
}
"""Near misses so near that the dense track table cannot carry the criterion: the
table-only judge is fooled (it says achieved) and benchmarks/judge_agreement.py counts it."""


REPLAYED = ("pick_rightmost_can", "place_apple_in_bowl", "push_can_right")
"""Near misses whose first reply is replayed by a scripted model on the same scene."""
FAST_NEAR_MISSES = (*REPLAYED, "shake_mustard_bottle", "lower_lamp_brightness")
"""Near misses in the fast tier; the others run in the slow tier."""


def episode(task_id: str, llm: LLM | str | None = None, trial: int = 0) -> EpisodeRecord:
    return run_episode(
        task_id, llm, trial=trial, seed=0, config=CONFIG, run=RunOptions(SilentObserver())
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
    rec = episode(task_id, "null")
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
    rec = episode(task_id, "near-miss")
    ok, reason, measured = verdict(rec)
    assert rec.llm == f"control:near-miss/{task_id}" and rec.scripted_reference
    assert rec.attempts[0].turns[0].reply.startswith(CONTROL_LABEL)
    assert not errors(rec), errors(rec)
    assert not ok and NEAR_MISS_REASONS.get(task_id, "") in reason, reason
    if task_id in TABLE_CANNOT_TELL:
        judged = rec.attempts[-1].judgement
        judge = TASKS[task_id].table_judge
        assert judged is not None and judge is not None and judge(judged.prompt) is True
    else:
        assert_table_judge_agrees(task_id, rec)
    if task_id in NEAR_MISS_MARGINS:
        short, most = NEAR_MISS_MARGINS[task_id]
        assert 0 < short(measured) <= most(measured), (short(measured), most(measured), measured)
    if task_id == "place_apple_in_bowl":
        assert measured["offset_m"] > measured["inner_radius_m"], measured
    if task_id in REPLAYED:
        # same trial and seed -> the same scene: replaying the first reply prints the same boxes
        replay = ScriptedLLM([rec.attempts[0].turns[0].reply] + [NULL_REPLY] * 4)
        assert first_printout(rec) == first_printout(episode(task_id, replay))


def test_every_task_has_a_near_miss_and_a_table_judge() -> None:
    assert set(CONTROL_NEAR_MISSES) == set(TASKS)
    assert set(NEAR_MISS_MARGINS) | set(CATEGORICAL_NEAR_MISSES) == set(TASKS)
    assert not set(NEAR_MISS_MARGINS) & set(CATEGORICAL_NEAR_MISSES)
    assert all(t.table_judge is not None for t in TASKS.values())
    assert set(NEAR_MISS_REASONS) <= set(TASKS)
    assert set(TABLE_CANNOT_TELL) <= set(NEAR_MISS_MARGINS)
