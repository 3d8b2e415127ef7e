"""The paper's output-mode and gripper-mode variants through the real loop.

Numbers output: five-value poses between <trajectory> tags, <detect>...</detect> and
<task_completed/> tags instead of functions, no code. Binary gripper: code as usual, the
fifth pose value is the gripper state, 1 = open and 0 = closed.
"""

from __future__ import annotations

import ast
from collections.abc import Iterator

import pytest

from trajgen.agent import EpisodeConfig
from trajgen.agent.loop import Models, Stage, run_attempts
from trajgen.agent.runner import SandboxJudge, SandboxRunner
from trajgen.environments import SimEnvironment
from trajgen.llm import ScriptedLLM
from trajgen.prompts import CODE_NOT_RUN
from trajgen.tasks import episode_rng, get_task
from trajgen.wiring import robot_facts, run_episode, sim_environment
from trajgen.wiring.methods import get_method

TASK = "pick_rightmost_can"
COMPLETED = "Done.\n```python\ntask_completed()\n```"
START = [0.0, 0.35, 0.4, 0.0]
BOTTOM = [0.0, 0.45, 0.3, 0.0]
LIFTED = [0.0, 0.45, 0.35, 0.0]


def line(start: list[float], end: list[float], n: int, extra: list[float] | None = None) -> str:
    poses = [
        [round(s + (e - s) * (i + 1) / n, 4) for s, e in zip(start, end, strict=True)]
        + (extra or [])
        for i in range(n)
    ]
    return repr(poses)


@pytest.fixture
def numbers_env() -> Iterator[SimEnvironment]:
    task = get_task(TASK)
    config = EpisodeConfig(prompt_variant="output_numbers", video=False, max_attempts=1)
    env = sim_environment(task, task.build_scene(episode_rng(TASK, 0, 0)), config)
    yield env
    env.close()


def test_numbers_mode_runs_tags_and_five_value_trajectories(numbers_env: SimEnvironment) -> None:
    env, config = numbers_env, numbers_env.config
    down_open = ast.literal_eval(line(START, BOTTOM, 20, [1.0]))
    closed_up = ast.literal_eval(line(BOTTOM, LIFTED, 10, [0.0]))
    replies = [
        "First the can.\n<detect>can</detect>",
        f"Down open, then close and lift.\n<trajectory>\n{down_open + closed_up}\n</trajectory>",
        "```python\nprint('hello')\n```",
        "<trajectory>[[0.1, 0.45, 0.3, 0.0]]</trajectory>",
        "Nothing to do here.",
        "All steps ran. <task_completed/>",
        COMPLETED,  # the success-detection answer
    ]
    llm = ScriptedLLM(replies)
    method = get_method("zero_shot")
    runner = SandboxRunner(
        method.api(env, config.variant()), trajectory_handler=env.execute_trajectory
    )
    judge = SandboxJudge()
    try:
        outcome = run_attempts(
            instruction=env.task.instruction, models=Models(llm), stage=Stage(env, runner, judge),
            prompts=method.prompts(config.variant(), robot_facts(env.robot)), config=config,
        )  # fmt: skip
        trace = env.world.recording().trace
        closed_at = trace.tcp[trace.gripper_closed]
        still_closed = env.robot.gripper_state().closed
    finally:
        runner.close()
        judge.close()
    turns = outcome.attempts[0].turns
    detect = turns[0].blocks[0]
    assert detect.kind == "action" and detect.code == "<detect>can</detect>"
    assert detect.calls[0].name == "detect_object" and detect.calls[0].args == ["can"]
    assert "can 1: position [" in detect.output and "can 1: position [" in turns[0].feedback  # type: ignore[operator]
    assert outcome.attempts[0].detected == ["can"]
    move = turns[1].blocks[0]
    assert move.kind == "trajectory" and move.error is None
    assert len(move.calls[0].args[0]) == 30 and len(move.calls[0].args[0][0]) == 5
    # 1 = open on the way down, 0 = closed from the bottom on
    assert closed_at.size and abs(closed_at[0, 2] - BOTTOM[2]) < 0.01 and still_closed
    assert turns[2].blocks[0].error == CODE_NOT_RUN and "hello" not in turns[2].feedback  # type: ignore[operator]
    assert "pose 0" in (turns[3].blocks[0].error or "") and "gripper" in turns[3].blocks[0].error  # type: ignore[operator]
    assert turns[4].blocks == [] and "<task_completed/>" in (turns[4].feedback or "")
    done = turns[5].blocks[0]
    assert done.kind == "action" and done.calls[0].name == "task_completed"
    assert outcome.end_reason == "model_judged_success"
    system = llm.calls[0][0].content
    assert "<trajectory>" in system and "<detect>" in system and "<task_completed/>" in system
    assert "```python" not in system and "execute_trajectory" not in system
    assert "gripper value 1" in system and "0.010 m apart" in system


def test_numbers_mode_detect_errors_go_back_to_the_model() -> None:
    config = EpisodeConfig(prompt_variant="output_numbers", video=False, max_attempts=1)
    llm = ScriptedLLM(["<detect></detect>", "<detect>can</detect> <task_completed/>", COMPLETED])
    record = run_episode(TASK, llm, config=config)
    first, second = record.attempts[0].turns[:2]
    assert first.blocks[0].error is not None and "non-empty string" in first.blocks[0].error
    assert "non-empty string" in (first.feedback or "")
    assert [b.calls[0].name for b in second.blocks] == ["detect_object", "task_completed"]
    assert record.end_reason == "model_judged_success"


def test_binary_gripper_mode_closes_on_zero_and_has_no_gripper_functions() -> None:
    config = EpisodeConfig(prompt_variant="gripper_binary", video=False, max_attempts=1)
    down = line(START, BOTTOM, 10, [1.0])
    closed = line(BOTTOM, LIFTED, 10, [0.0])
    code = f"execute_trajectory({down} + {closed})\nprint('ok')"
    replies = [
        f"Go.\n```python\n{code}\n```",
        "```python\nclose_gripper()\n```",
        "```python\nexecute_trajectory([[0.0, 0.45, 0.35, 0.0, 0.5]])\n```",
        COMPLETED,
        COMPLETED,
    ]
    llm = ScriptedLLM(replies)
    record = run_episode(TASK, llm, config=config)
    turns = record.attempts[0].turns
    assert turns[0].blocks[0].error is None and turns[0].blocks[0].output == "ok\n"
    assert "NameError" in (turns[1].blocks[0].error or "")  # no gripper functions in this mode
    assert "gripper = 0.5; it must be 1 (open) or 0 (closed)" in (turns[2].blocks[0].error or "")
    system = llm.calls[0][0].content
    assert "close_gripper" not in system and "open_gripper" not in system
    assert "[x, y, z, yaw, gripper]" in system and "gripper value 1 (0 is closed)" in system


def test_binary_gripper_values_switch_the_gripper_at_the_right_pose() -> None:
    task = get_task(TASK)
    config = EpisodeConfig(prompt_variant="gripper_binary", video=False)
    env = sim_environment(task, task.build_scene(episode_rng(TASK, 0, 0)), config)
    try:
        env.begin_attempt(0)
        down = ast.literal_eval(line(START, BOTTOM, 10, [1.0]))
        up = ast.literal_eval(line(BOTTOM, LIFTED, 10, [0.0]))
        reopen = ast.literal_eval(line(LIFTED, [0.0, 0.45, 0.38, 0.0], 5, [1.0]))
        env.execute_trajectory(down + up)
        trace = env.world.recording().trace
        closed_at = trace.tcp[trace.gripper_closed]
        assert env.robot.gripper_state().closed
        assert closed_at.size and abs(closed_at[0, 2] - BOTTOM[2]) < 0.01  # closed at the bottom
        assert not trace.gripper_closed[trace.tcp[:, 2] > LIFTED[2] + 0.01].any()
        env.execute_trajectory(reopen)
        assert not env.robot.gripper_state().closed  # 1 opens it again
    finally:
        env.close()


def test_the_documented_keyword_names_reach_the_handlers() -> None:
    replies = [
        '```python\ndetect_object(object_or_object_part="can")\n```',
        '```python\ndetect_object(name="can")\n```',
        COMPLETED,
        COMPLETED,
    ]
    record = run_episode(
        TASK, ScriptedLLM(replies), config=EpisodeConfig(video=False, max_attempts=1)
    )
    first, second = record.attempts[0].turns[:2]
    assert first.blocks[0].error is None and "can 1: position [" in first.blocks[0].output
    error = second.blocks[0].error or ""
    assert "TypeError" in error and "detect_object(object_or_object_part: str)" in error
