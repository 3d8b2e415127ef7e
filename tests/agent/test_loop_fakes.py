"""The episode loop on a world without a simulator: a point robot behind the Robot
protocol, an environment over it, the real sandbox, prompts and judge, a scripted model.
The loop needs nothing of a simulator; what the records say follows what happened."""

from __future__ import annotations

import pytest

from fakes.world import GOAL, FakeEnvironment
from trajgen.agent import EpisodeConfig, Models, SandboxJudge, SandboxRunner, Stage, run_attempts
from trajgen.agent.prompting import VariantPrompts
from trajgen.llm import ScriptedLLM
from trajgen.prompts import get_variant
from trajgen.wiring import robot_facts

REACH = """```python
detect_object("cube")
path = np.linspace([0.0, 0.35, 0.4, 0.0], [0.1, 0.5, 0.1, 0.0], 20)
execute_trajectory(path[1:].tolist())
task_completed()
```"""
MISS = """```python
detect_object("cube")
execute_trajectory([[0.0, 0.4, 0.35, 0.0]])
task_completed()
```"""
COMPLETED = "```python\ntask_completed()\n```"
FAILED = "```python\ntask_failed()\n```"


def _run(
    parts: tuple[FakeEnvironment, SandboxRunner, SandboxJudge],
    replies: list[str],
    **config: int,
) -> tuple[ScriptedLLM, object]:
    env, runner, judge = parts
    llm = ScriptedLLM(replies)
    outcome = run_attempts(
        instruction="touch the cube", models=Models(llm), stage=Stage(env, runner, judge),
        prompts=VariantPrompts(get_variant("main"), robot_facts(env.robot)),
        config=EpisodeConfig(video=False, **config),  # type: ignore[arg-type]
    )  # fmt: skip
    return llm, outcome


def test_a_reply_that_reaches_the_goal_is_judged_and_recorded(
    parts: tuple[FakeEnvironment, SandboxRunner, SandboxJudge],
) -> None:
    llm, outcome = _run(parts, [REACH, COMPLETED])
    env = parts[0]
    attempt = outcome.attempts[0]  # type: ignore[attr-defined]
    assert outcome.end_reason == "model_judged_success"  # type: ignore[attr-defined]
    assert attempt.ground_truth.success and attempt.detected == ["cube"]
    assert [d.box.center for d in attempt.detections if d.box] == [GOAL]
    calls = attempt.turns[0].blocks[0].calls
    assert [c.name for c in calls] == ["detect_object", "execute_trajectory", "task_completed"]
    assert all(c.duration_s is not None and c.duration_s >= 0 for c in calls)
    assert len(env.robot.executed) == 1 and len(env.robot.executed[0]) == 19
    assert env.robot.ee_pose().z == pytest.approx(0.1)
    # the prompt states the fake robot's own facts: its start pose and opening
    system = llm.calls[0][0].content
    assert "[0.000, 0.350, 0.400] with yaw 0.000" in system and "shorter than 0.050 m" in system


def test_a_pose_outside_the_workspace_moves_nothing_and_its_error_is_typed(
    parts: tuple[FakeEnvironment, SandboxRunner, SandboxJudge],
) -> None:
    bad = "```python\nexecute_trajectory([[0.0, 0.4, -0.5, 0.0]])\n```"
    _, outcome = _run(parts, [bad] * 4, max_attempts=1, max_corrections=3)
    env = parts[0]
    turns = outcome.attempts[0].turns  # type: ignore[attr-defined]
    assert outcome.end_reason == "non_executable"  # type: ignore[attr-defined]
    assert len(turns) == 4 and not env.robot.executed
    assert turns[0].blocks[0].error_type == "TrajectoryError"
    assert turns[0].blocks[0].calls[0].error_type == "TrajectoryError"


def test_a_failure_by_the_models_verdict_replans_from_a_reset_world(
    parts: tuple[FakeEnvironment, SandboxRunner, SandboxJudge],
) -> None:
    llm, outcome = _run(parts, [MISS, FAILED, "I stopped short of the cube.", REACH, COMPLETED])
    env = parts[0]
    first, second = outcome.attempts  # type: ignore[attr-defined]
    assert first.end_reason == "model_judged_failure" and not first.ground_truth.success
    assert first.summary == "I stopped short of the cube."
    assert env.attempts_begun == [0, 1]
    assert "I stopped short of the cube." in second.messages[1].content
    assert second.end_reason == "model_judged_success" and second.ground_truth.success
    assert llm.remaining == 0
