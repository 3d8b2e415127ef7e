"""A code block's API calls in the real simulated world are held to the simulator's own
budget (simulated time per block, whatever the wall time), and nothing runs after
task_completed()."""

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


def test_a_huge_trajectory_stops_at_the_blocks_simulated_time_not_at_a_clock() -> None:
    env = environment(max_block_sim_s=2.0)
    code = (
        "n = 5000\n"
        "poses = [[0.1 * math.sin(i / 50), 0.35, 0.4, 0.0] for i in range(n)]\n"
        "execute_trajectory(poses)\n"
    )
    try:
        with Sandbox(env.api(), SandboxLimits(timeout_s=2.0)) as sb:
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
        with Sandbox(env.api(), SandboxLimits(timeout_s=1.0)) as sb:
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
