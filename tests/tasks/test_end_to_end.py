"""End-to-end controls over every registered task, through the real episode loop
(scene, sandbox worker, robot, perception, ground-truth check): the scripted reference
succeeds, a null policy that only calls task_completed() fails, and near-miss
policies fail for the right reason on the same scene as the reference."""

from __future__ import annotations

import pytest

from trajgen.agent import EpisodeConfig, EpisodeRecord, SilentObserver
from trajgen.llm import LLM, ScriptedLLM
from trajgen.tasks import TASKS
from trajgen.tasks.controls import CONTROL_LABEL
from trajgen.tasks.controls import NEAR_MISSES as CONTROL_NEAR_MISSES
from trajgen.wiring import run_episode

TRIALS = (0, pytest.param(1, marks=pytest.mark.slow))
NULL_REPLY = "```python\ntask_completed()\n```"
CONFIG = EpisodeConfig(video=False)


def episode(task_id: str, llm: LLM | None = None, trial: int = 0) -> EpisodeRecord:
    return run_episode(task_id, llm, trial=trial, seed=0, config=CONFIG, observer=SilentObserver())


def verdict(rec: EpisodeRecord) -> tuple[bool, str, dict[str, float]]:
    gt = rec.attempts[-1].ground_truth
    assert gt is not None, f"no ground truth ({rec.end_reason})"
    return gt.success, gt.reason, gt.measured


def errors(rec: EpisodeRecord) -> list[str]:
    return [b.error for a in rec.attempts for t in a.turns for b in t.blocks if b.error]


def first_printout(rec: EpisodeRecord) -> str:
    return rec.attempts[0].turns[0].blocks[0].output


@pytest.mark.parametrize("trial", TRIALS)
@pytest.mark.parametrize("task_id", list(TASKS))
def test_reference_succeeds(task_id: str, trial: int) -> None:
    rec = episode(task_id, trial=trial)
    ok, reason, _ = verdict(rec)
    assert rec.scripted_reference and rec.llm.startswith("reference")
    assert ok, f"{task_id} trial {trial}: {reason}; errors: {errors(rec)}"
    assert not errors(rec)


@pytest.mark.parametrize("task_id", list(TASKS))
def test_null_policy_fails(task_id: str) -> None:
    rec = episode(task_id, ScriptedLLM([NULL_REPLY] * 4, model="null"))
    ok, reason, _ = verdict(rec)
    assert not ok, f"{task_id}: the null policy passed: {reason}"
    assert rec.success_ground_truth is False


NEAR_MISSES = {
    "pick_rightmost_can": "lifted only",
    "place_apple_in_bowl": "is not inside",
    "push_can_right": "not pushed",
}


@pytest.mark.parametrize("task_id", list(NEAR_MISSES))
def test_near_miss_fails_for_the_right_reason(task_id: str) -> None:
    expected = NEAR_MISSES[task_id]
    rec = run_episode(
        task_id, trial=0, seed=0, config=CONFIG, observer=SilentObserver(), control="near-miss"
    )
    ok, reason, measured = verdict(rec)
    assert rec.llm == f"control:near-miss/{task_id}" and rec.scripted_reference
    assert rec.attempts[0].turns[0].reply.startswith(CONTROL_LABEL)
    assert not errors(rec), errors(rec)
    assert not ok and expected in reason, reason
    if task_id == "pick_rightmost_can":
        assert 0.03 < measured["lift_m"] < 0.07, measured
    if task_id == "place_apple_in_bowl":
        assert measured["offset_m"] > measured["inner_radius_m"], measured
    # same trial and seed -> the same scene: replaying the first reply prints the same boxes
    replay = ScriptedLLM([rec.attempts[0].turns[0].reply] + [NULL_REPLY] * 4)
    assert first_printout(rec) == first_printout(episode(task_id, replay))


def test_every_task_has_a_near_miss_and_a_table_judge() -> None:
    assert set(CONTROL_NEAR_MISSES) == set(TASKS)
    assert all(t.table_judge is not None for t in TASKS.values())
