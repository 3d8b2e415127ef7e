"""A refused trajectory states only what the prompt variant told the model: the limits
with the "workspace" addition, advice on chaining steps only where the prompt chains."""

from __future__ import annotations

from collections.abc import Callable, Iterator

import pytest

from trajgen.agent import EpisodeConfig
from trajgen.environments.sim import SimEnvironment
from trajgen.tasks import episode_rng, get_task
from trajgen.trajectory import TrajectoryError
from trajgen.wiring import sim_environment

TASK = "push_can_right"
Maker = Callable[[str], SimEnvironment]


@pytest.fixture
def make_env() -> Iterator[Callable[[str], SimEnvironment]]:
    made: list[SimEnvironment] = []

    def make(variant: str) -> SimEnvironment:
        task = get_task(TASK)
        config = EpisodeConfig(video=False, prompt_variant=variant)
        env = sim_environment(task, task.build_scene(episode_rng(TASK, 0)), config)
        env.begin_attempt(0)
        made.append(env)
        return env

    yield make
    for env in made:
        env.close()


def _refusal(env: SimEnvironment, poses: list[list[float]]) -> str:
    with pytest.raises(TrajectoryError) as caught:
        env.execute_trajectory(poses)
    return str(caught.value)


def _high(env: SimEnvironment) -> list[list[float]]:
    p = env.robot.ee_pose()
    return [[p.x, p.y, p.z, p.yaw], [p.x, p.y, 0.9, p.yaw]]


def _far(env: SimEnvironment) -> list[list[float]]:
    p = env.robot.ee_pose()
    return [[p.x + 0.3, p.y, p.z, p.yaw]]


def test_the_main_prompt_gets_no_limits(make_env: Maker) -> None:
    env = make_env("main")
    assert _refusal(env, _high(env)) == "pose 1 has z = 0.900 m, outside the workspace"
    far = _refusal(env, _far(env))
    assert far.startswith("pose 0 is 0.300 m from where the gripper is now, [")
    assert far.endswith(", too far to move to in one step (start the trajectory at or near the "
                        "gripper's position, or add intermediate poses)")  # fmt: skip
    assert "0.100" not in far
    assert env.robot.ee_pose().z == pytest.approx(env.robot.start_pose.z, abs=1e-3)


def test_no_chain_steps_is_not_taught_chaining(make_env: Maker) -> None:
    env = make_env("no_chain_steps")
    far = _refusal(env, _far(env))
    assert "start the trajectory" not in far and far.endswith(" (add intermediate poses)")


def test_the_workspace_addition_gets_the_limits(make_env: Maker) -> None:
    env = make_env("main+workspace")
    high = _refusal(env, _high(env))
    assert high.startswith("pose 1 has z = 0.900 m, outside the workspace: z must be in [")
    assert "consecutive poses may be at most 0.100 m apart" in _refusal(env, _far(env))
