"""A code block's API calls in the real simulated world are held to the simulator's own
budget (simulated time per block, whatever the wall time), and nothing runs after
task_completed()."""

from __future__ import annotations

import time
from collections.abc import Iterator

import pytest

from trajgen.agent import EpisodeConfig
from trajgen.agent.loop import Models, Stage, run_attempts
from trajgen.agent.runner import SandboxJudge, SandboxRunner
from trajgen.environments.sim import SimEnvironment
from trajgen.llm import ScriptedLLM
from trajgen.prompts import MAIN_TOOLS, bind
from trajgen.sandbox import Sandbox, SandboxLimits
from trajgen.tasks import episode_rng, get_task
from trajgen.wiring import robot_facts, sim_environment
from trajgen.wiring.methods import get_method

TASK = "pick_rightmost_can"


def environment(**kwargs: float) -> SimEnvironment:
    task = get_task(TASK)
    env = sim_environment(
        task, task.build_scene(episode_rng(TASK, 0)), EpisodeConfig(video=False), **kwargs
    )
    env.begin_attempt(0)
    return env


@pytest.fixture
def short_sim_env() -> Iterator[SimEnvironment]:
    env = environment(max_block_sim_s=3.0)
    yield env
    env.close()


def test_a_gripper_toggled_forever_stops_at_the_blocks_simulated_time(
    short_sim_env: SimEnvironment,
) -> None:
    with Sandbox(bind(MAIN_TOOLS, short_sim_env)) as sb:
        t_sim = short_sim_env.world.time
        result = sb.run("while True:\n    close_gripper()\n    open_gripper()\n")
        used = short_sim_env.world.time - t_sim
        assert result.error_type == "BlockLimitError", result.error
        assert "3 s of simulated time, the most one block may" in (result.error or "")
        assert not result.restarted
        assert 3.0 < used < 3.1
        # the next block has its own budget
        again = sb.run("close_gripper()\nprint('closed')")
        assert again.ok, again.error
        assert again.output == "closed\n"


def test_a_huge_trajectory_stops_at_the_blocks_simulated_time_not_at_a_clock() -> None:
    env = environment(max_block_sim_s=2.0)
    code = (
        "n = 5000\n"
        "poses = [[0.1 * math.sin(i / 50), 0.35, 0.4, 0.0] for i in range(n)]\n"
        "execute_trajectory(poses)\n"
    )
    try:
        with Sandbox(bind(MAIN_TOOLS, env), SandboxLimits(timeout_s=2.0)) as sb:
            t_sim = env.world.time
            result = sb.run(code)
            used = env.world.time - t_sim
    finally:
        env.close()
    assert result.error_type == "BlockLimitError", result.error
    assert "2 s of simulated time, the most one block may" in (result.error or "")
    assert not result.restarted
    assert 2.0 < used < 2.1  # unbounded, the 5000 poses would move it for 250 s


def test_a_number_trajectory_is_held_to_the_same_limits() -> None:
    env = environment(max_block_sim_s=1.0)
    try:
        runner = SandboxRunner(bind(MAIN_TOOLS, env))
        poses = [[0.1 * i / 100, 0.35, 0.4, 0.0] for i in range(100)]
        record = runner.run_trajectory(poses)
        runner.close()
    finally:
        env.close()
    assert record.error is not None
    assert "1 s of simulated time" in record.error


def test_calls_after_task_completed_in_the_same_block_are_refused() -> None:
    env = environment()
    try:
        with Sandbox(bind(MAIN_TOOLS, env)) as sb:
            t_sim = env.world.time
            result = sb.run(
                "task_completed()\nfor i in range(500):\n    close_gripper()\n    open_gripper()\n"
            )
            moved = env.world.time - t_sim
    finally:
        env.close()
    assert result.error_type == "RuntimeError"
    assert "close_gripper() was refused: task_completed() was already called" in (
        result.error or ""
    )
    assert [c.name for c in result.calls] == ["task_completed", "close_gripper"]
    assert moved == 0.0
    assert env.completed_called


SLOW_EPISODE = [
    "detect_object('can')",
    "poses = [[0.002 * i, 0.35, 0.4 - 0.002 * i, 0.0] for i in range(40)]\n"
    "execute_trajectory(poses)\nclose_gripper()\nopen_gripper()\nprint('moved')",
    "execute_trajectory([[0.08, 0.35, 0.32 + 0.002 * i, 0.0] for i in range(40)])\nprint('back')",
]


def _episode(step_delay_s: float) -> tuple[list[tuple[str, str | None, bool]], list[float]]:
    env = environment()
    if step_delay_s:  # a slowed simulator: every physics step takes longer in wall time
        env.world.add_step_callback(lambda world: time.sleep(step_delay_s))
    try:
        with Sandbox(bind(MAIN_TOOLS, env), SandboxLimits(timeout_s=1.0)) as sb:
            results = [sb.run(code) for code in SLOW_EPISODE]
        tcp = env.world.data.site_xpos[env.world.tcp_site]
        state = [round(float(v), 9) for v in (*tcp, env.world.time)]
    finally:
        env.close()
    if step_delay_s:  # the moving blocks spent more than their own limit inside the calls
        assert min(r.meta["handlers_s"] for r in results[1:]) > 1.0
    return [(r.output, r.error, r.restarted) for r in results], state


def test_an_episode_in_a_slowed_simulator_ends_as_in_an_idle_one() -> None:
    idle = _episode(0.0)
    assert all(error is None for _, error, _ in idle[0]), idle
    assert _episode(0.001) == idle


def _loop_episode(step_delay_s: float) -> tuple[str, int, list[str | None]]:
    """A whole episode through the loop with a model-time budget (1.5 s) far below the wall
    time its motions take when the simulator is slowed."""
    config = EpisodeConfig(video=False, max_attempts=1, max_model_s=1.5)
    env = environment()
    if step_delay_s:
        env.world.add_step_callback(lambda world: time.sleep(step_delay_s))
    moves = [f"Step {i}.\n```python\n{code}\n```" for i, code in enumerate(SLOW_EPISODE)]
    replies = [*moves, "Done.\n```python\ntask_completed()\n```"]
    method = get_method("zero_shot")
    runner = SandboxRunner(method.api(env, config.variant()))
    judge = SandboxJudge()
    t0 = time.perf_counter()
    try:
        outcome = run_attempts(
            instruction=env.task.instruction,
            models=Models(ScriptedLLM(replies), ScriptedLLM(["```python\ntask_completed()\n```"])),
            stage=Stage(env, runner, judge),
            prompts=method.prompts(config.variant(), robot_facts(env.robot)), config=config,
        )  # fmt: skip
    finally:
        runner.close()
        judge.close()
        env.close()
    if step_delay_s:  # the episode took longer than its budget in wall time
        assert time.perf_counter() - t0 > config.max_model_s
    turns = outcome.attempts[0].turns
    return outcome.end_reason, len(turns), [b.error for t in turns for b in t.blocks]


def test_a_busy_simulator_never_ends_an_episode_on_its_time_budget() -> None:
    idle = _loop_episode(0.0)
    assert idle[0] == "model_judged_success" and idle[1] == 4, idle
    assert _loop_episode(0.002) == idle
