"""What the simulated world is before a re-plan: with arm-home the arm is back home with
the gripper open and the objects stay where the failed attempt left them (the authors'
loop); with scene-reset everything is as the episode began."""

from __future__ import annotations

import numpy as np
import pytest

from trajgen.agent import EpisodeConfig
from trajgen.environments.sim import SimEnvironment
from trajgen.tasks import episode_rng, get_task
from trajgen.wiring import sim_environment

TASK = "push_can_right"


def _pushed(between: str) -> tuple[SimEnvironment, np.ndarray, np.ndarray]:
    """An environment whose first attempt moved the can 5 cm (it is placed there, as a
    push would leave it) and closed the gripper away from home; the can's position then."""
    task = get_task(TASK)
    config = EpisodeConfig(video=False, loop="paper", between_attempts=between)
    env = sim_environment(task, task.build_scene(episode_rng(TASK, 0)), config)
    env.begin_attempt(0)
    name = env.world.object_names[0]
    start = env.world.object_pose(name).pos.copy()
    env.world.set_object_pose(name, start + np.array([0.05, 0.0, 0.0]))
    home = env.robot.ee_pose()
    env.robot.execute([[home.x, home.y, home.z - 0.05 * k / 10, home.yaw] for k in range(1, 11)])
    env.robot.close_gripper()
    env.world.step_for(0.5)
    return env, start, env.world.object_pose(name).pos.copy()


@pytest.mark.parametrize("between", ["arm-home", "scene-reset"])
def test_the_world_before_a_replan(between: str) -> None:
    env, start, moved = _pushed(between)
    try:
        assert np.linalg.norm(moved - start) > 0.04
        env.begin_attempt(1)
        name = env.world.object_names[0]
        now = env.world.object_pose(name).pos
        home = np.array(env.robot.start_pose.to_list()[:3])
        assert np.linalg.norm(np.array(env.robot.ee_pose().to_list()[:3]) - home) < 0.005
        assert not env.robot.gripper_state().closed
        expected = moved if between == "arm-home" else start
        assert np.linalg.norm(now - expected) < 0.005
        assert env.sim_time() == pytest.approx(0.0)  # the attempt's clock starts after it
    finally:
        env.close()
