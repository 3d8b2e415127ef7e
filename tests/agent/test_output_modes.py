"""The paper's output-mode and gripper-mode variants through the real loop."""

from __future__ import annotations

from trajgen.agent import EpisodeConfig, run_episode
from trajgen.llm import ScriptedLLM

TASK = "pick_rightmost_can"
COMPLETED = "Done.\n```python\ntask_completed()\n```"


def line(start: list[float], end: list[float], n: int, extra: list[float] | None = None) -> str:
    poses = [
        [round(s + (e - s) * (i + 1) / n, 4) for s, e in zip(start, end, strict=True)]
        + (extra or [])
        for i in range(n)
    ]
    return repr(poses)


def test_numbers_mode_executes_trajectory_blocks_and_reports_parse_errors() -> None:
    config = EpisodeConfig(prompt_variant="output_numbers", video=False, max_attempts=1)
    move = line([0.0, 0.35, 0.4, 0.0], [0.1, 0.45, 0.3, 0.0], 20)
    replies = [
        f"Moving.\n<trajectory>{move}</trajectory>",
        "Again.\n<trajectory>[[0.1, 0.45]]</trajectory>",
        "With code.\n```python\nexecute_trajectory([[0.1, 0.45, 0.3, 0.0]])\n```",
        COMPLETED,
        COMPLETED,
    ]
    llm = ScriptedLLM(replies)
    record = run_episode(TASK, llm, config=config)
    turns = record.attempts[0].turns
    first = turns[0].blocks[0]
    assert first.kind == "trajectory" and first.error is None
    assert first.calls[0].name == "execute_trajectory" and len(first.calls[0].args[0]) == 20
    assert turns[1].blocks[0].error is not None and "pose 0" in turns[1].blocks[0].error
    # in numbers mode the model has no execute_trajectory function to call from code
    assert "NameError" in (turns[2].blocks[0].error or "")
    assert "<trajectory>" in llm.calls[0][0].content
    assert "execute_trajectory(" not in llm.calls[0][0].content


def test_binary_gripper_mode_opens_and_closes_along_the_trajectory() -> None:
    config = EpisodeConfig(prompt_variant="gripper_binary", video=False, max_attempts=1)
    down = line([0.0, 0.35, 0.4, 0.0], [0.0, 0.45, 0.3, 0.0], 10, [0.0])
    closed = line([0.0, 0.45, 0.3, 0.0], [0.0, 0.45, 0.35, 0.0], 10, [1.0])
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
    assert "gripper = 0.5" in (turns[2].blocks[0].error or "")
    assert "close_gripper()" not in llm.calls[0][0].content


def test_binary_gripper_values_switch_the_gripper_at_the_right_pose() -> None:
    import ast

    from trajgen.agent import SimEnvironment
    from trajgen.tasks import episode_rng, get_task

    task = get_task(TASK)
    config = EpisodeConfig(prompt_variant="gripper_binary", video=False)
    env = SimEnvironment(task, task.build_scene(episode_rng(TASK, 0, 0)), config)
    env.begin_attempt(0)
    down = ast.literal_eval(line([0.0, 0.35, 0.4, 0.0], [0.0, 0.45, 0.3, 0.0], 10, [0.0]))
    up = ast.literal_eval(line([0.0, 0.45, 0.3, 0.0], [0.0, 0.45, 0.35, 0.0], 10, [1.0]))
    env.execute_trajectory(down + up)
    trace = env.world.recording().trace
    closed_at = trace.tcp[trace.gripper_closed]
    assert env.robot.gripper_state().closed
    assert closed_at.size and abs(closed_at[0, 2] - 0.3) < 0.01  # closed at the bottom
    assert not trace.gripper_closed[trace.tcp[:, 2] > 0.36].any()
    env.close()
