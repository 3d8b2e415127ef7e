"""A code block's API calls in the real simulated world are held to the block's limits:
simulated time, wall time inside the handlers, nothing after task_completed()."""

from __future__ import annotations

import time
from collections.abc import Iterator

import pytest

from trajgen.agent import EpisodeConfig
from trajgen.agent.runner import SandboxRunner
from trajgen.environments.sim import SimEnvironment
from trajgen.sandbox import Sandbox, SandboxLimits
from trajgen.tasks import episode_rng, get_task
from trajgen.wiring import sim_environment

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
    with Sandbox(short_sim_env.api()) as sb:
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


def test_a_huge_trajectory_stops_at_the_blocks_wall_limit() -> None:
    env = environment(max_block_sim_s=10_000.0)
    limits = SandboxLimits(block_wall_s=2.0, grace_s=0.5)
    code = (
        "n = 5000\n"
        "poses = [[0.1 * math.sin(i / 50), 0.35, 0.4, 0.0] for i in range(n)]\n"
        "execute_trajectory(poses)\n"
    )
    try:
        with Sandbox(env.api(), limits) as sb:
            sb.start(wait=True)
            t0 = time.monotonic()
            result = sb.run(code)
            took = time.monotonic() - t0
    finally:
        env.close()
    assert result.error_type == "BlockLimitError", result.error
    assert "the robot's motion was stopped: this code block reached its limit of 2 s" in (
        result.error or ""
    )
    # unbounded, this block ran for minutes; the slack is for a loaded machine
    assert took < limits.block_wall_s + limits.grace_s + 10.0
    assert env.sim_time() < 5000 * 0.05


def test_a_number_trajectory_is_held_to_the_same_limits() -> None:
    env = environment(max_block_sim_s=1.0)
    try:
        runner = SandboxRunner(env.api())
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
        with Sandbox(env.api()) as sb:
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
