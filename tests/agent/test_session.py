"""Several commands in one scene: state carried over, conversation kept within budget."""

from __future__ import annotations

import pytest

from trajgen.agent import EpisodeConfig
from trajgen.agent.nomodel import NoModelError
from trajgen.llm import make_llm
from trajgen.tasks import get_task
from trajgen.tasks.freeform import scene_task
from trajgen.wiring.session import SessionOptions, SessionRunner, conversation_tokens

DETECT = "I look first.\n```python\ndetect_object('apple')\n```"
LIFT = (
    "I raise the gripper 10 cm.\n```python\nimport numpy as np\n"
    "execute_trajectory([[0.0, 0.35, 0.4 + 0.01 * i, 0.0] for i in range(1, 11)])\n"
    "task_completed()\n```"
)
JUDGE = "```python\ntask_completed()\n```"
CONFIG = EpisodeConfig(video=False, max_attempts=1)


def _session(replies: list[str], **kw: object) -> SessionRunner:
    llm = make_llm("scripted:test", replies=replies)
    kw.setdefault("config", CONFIG)
    return SessionRunner(scene_task("red apple, bowl"), llm, **kw)  # type: ignore[arg-type]


def test_the_next_command_starts_where_the_last_left_the_arm() -> None:
    with _session([DETECT, LIFT, JUDGE] * 2) as s:
        first = s.run("lift the gripper")
        z_after = s.pose.z
        assert z_after == pytest.approx(0.5, abs=0.01)
        second = s.run("lift the gripper again")
        context = second.attempts[0].messages
    assert first.success_ground_truth is None and first.success_model is True
    # the second command continues the first's conversation, stating the new pose
    assert [m.content for m in context[1:4]] == [m.content for m in first.attempts[0].messages[1:4]]
    assert (
        "The gripper is now at [0.000, 0.350, 0.50"
        in context[len(first.attempts[0].messages)].content
    )


def test_old_commands_shrink_to_digests_to_fit_the_budget() -> None:
    with _session([DETECT, LIFT, JUDGE] * 3, options=SessionOptions(max_context_tokens=1)) as s:
        for n in range(3):
            s.run(f"command {n}")
        whole = _session([]).context  # an empty session has no context
        ctx = s.context()
    assert whole() == []
    digests = [m for m in ctx if m.content.startswith("(earlier turns left out")]
    # every command but the newest is a digest; the newest stays whole
    assert len(digests) == 2
    assert ctx[-1].content == LIFT
    assert conversation_tokens(ctx) < sum(
        conversation_tokens(c.record.attempts[0].messages) for c in s.commands
    )


def test_fresh_context_starts_each_command_from_the_main_prompt() -> None:
    with _session([DETECT, LIFT, JUDGE] * 2, options=SessionOptions(fresh_context=True)) as s:
        s.run("lift the gripper")
        second = s.run("lift the gripper again")
    messages = second.attempts[0].messages
    assert messages[0].role == "system" and "lift the gripper again" in messages[1].content
    assert not any("I look first" in m.content for m in messages[:2])


def test_reset_puts_the_scene_back() -> None:
    with _session([DETECT, LIFT, JUDGE]) as s:
        s.run("lift the gripper")
        s.reset()
        assert s.pose.z == pytest.approx(0.4, abs=0.005)
        assert s.context() == [] and s.resets == [1]


def test_the_reference_answers_only_benchmark_instructions() -> None:
    task = get_task("place_apple_in_bowl")
    with SessionRunner(task, None, config=CONFIG) as s:
        with pytest.raises(NoModelError, match="only solves the benchmark tasks"):
            s.run("juggle the apple")
        record = s.run(task.instruction)
    assert record.scripted_reference and record.success_ground_truth is True


def test_under_the_paper_loop_the_next_command_still_sees_the_first_ones_task() -> None:
    # the paper loop opens a command with the task inside its system message; the next
    # command continues that conversation, the first task kept as the user turn it was
    config = CONFIG.model_copy(update={"loop": "paper"})
    with _session([DETECT, LIFT, JUDGE] * 2, config=config) as s:
        first = s.run("lift the gripper")
        second = s.run("lift the gripper again")
    opened = first.attempts[0].messages
    assert [m.role for m in opened[:2]] == ["system", "assistant"]
    assert 'The task: "lift the gripper"' in opened[0].content
    context = second.attempts[0].messages
    assert [m.role for m in context[:3]] == ["system", "user", "assistant"]
    assert "lift the gripper" not in context[0].content  # the task-agnostic prompt
    assert context[1].content == 'The task: "lift the gripper"'
    assert context[2].content == DETECT
    assert any(m.role == "user" and "lift the gripper again" in m.content for m in context[3:])
