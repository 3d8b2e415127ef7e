"""End-to-end controls over every registered task, through the real episode loop
(scene, sandbox worker, robot, perception, ground-truth check): the scripted reference
succeeds, a null policy that only calls task_completed() fails, and near-miss
policies fail for the right reason on the same scene as the reference."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import pytest

from trajgen.agent import EpisodeConfig, EpisodeRecord, SilentObserver, run_episode
from trajgen.llm import LLM, ReferenceLLM, ScriptedLLM
from trajgen.tasks import TASKS, MessageLike, get_task
from trajgen.tasks.motions import carry_to, grasp_height, leftmost, pick_up, rightmost
from trajgen.tasks.reference import Pose, Script, Seen, scripted_policy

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


def policy(task_id: str, plan: Callable[[Seen, Pose], Script]) -> ReferenceLLM:
    task = get_task(task_id)
    reply = scripted_policy(task.instruction, plan)

    def fn(messages: Sequence[MessageLike]) -> str:
        return reply(messages)

    return ReferenceLLM(fn, policy_name=f"{task_id}-near-miss")


def lift_5cm(seen: Seen, start: Pose) -> Script:
    can = rightmost(seen.get("can"))
    s = Script(start).say("Near miss: lift the right can only 5 cm.")
    return pick_up(s, can, lift_to=grasp_height(can) + 0.05, what="the rightmost can")


def wrong_can(seen: Seen, start: Pose) -> Script:
    can = leftmost(seen.get("can"))
    return pick_up(Script(start).say("Near miss: lift the leftmost can."), can, what="a can")


def apple_beside_bowl(seen: Seen, start: Pose) -> Script:
    (apple,), (bowl,) = seen.need("apple", "bowl")
    side = -1.0 if bowl.x > 0 else 1.0
    gx = bowl.x + side * (bowl.length / 2 + apple.width / 2 + 0.03)
    s = Script(start).say("Near miss: put the apple down beside the bowl.")
    pick_up(s, apple, lift_to=0.2, what="the apple", hold=False)
    return carry_to(s, gx, bowl.y, grasp_height(apple) + 0.01, what="the apple")


def can_carried_right(seen: Seen, start: Pose) -> Script:
    (can,) = seen.get("can")
    s = Script(start).say("Near miss: carry the can 15 cm to the right instead of pushing it.")
    pick_up(s, can, lift_to=grasp_height(can) + 0.03, what="the can", hold=False)
    return carry_to(s, can.x + 0.15, can.y, grasp_height(can) + 0.005, what="the can")


NEAR_MISSES = {
    "lift_5cm": ("pick_rightmost_can", lift_5cm, "lifted only"),
    "wrong_can": ("pick_rightmost_can", wrong_can, "lifted only"),
    "apple_beside_bowl": ("place_apple_in_bowl", apple_beside_bowl, "is not inside"),
    "can_carried_not_pushed": ("push_can_right", can_carried_right, "not pushed"),
}


@pytest.mark.parametrize("name", list(NEAR_MISSES))
def test_near_miss_fails_for_the_right_reason(name: str) -> None:
    task_id, plan, expected = NEAR_MISSES[name]
    rec = episode(task_id, policy(task_id, plan))
    ok, reason, measured = verdict(rec)
    assert not errors(rec), errors(rec)
    assert not ok and expected in reason, reason
    if name == "lift_5cm":
        assert 0.03 < measured["lift_m"] < 0.07, measured
    if name == "wrong_can":
        assert abs(measured["lift_m"]) < 0.005, measured  # the target never left the table
    if name == "apple_beside_bowl":
        assert measured["offset_m"] > measured["inner_radius_m"], measured
    # same trial and seed -> the same scene: replaying the first reply prints the same boxes
    replay = ScriptedLLM([rec.attempts[0].turns[0].reply] + [NULL_REPLY] * 4)
    assert first_printout(rec) == first_printout(episode(task_id, replay))
