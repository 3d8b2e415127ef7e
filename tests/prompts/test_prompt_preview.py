"""`trajgen prompt` renders from the task's instruction and the robot's declared facts,
without building a world, and prints what it printed when it built one: every variant,
both loop modes, explained or not, on both simulated robots."""

from __future__ import annotations

from functools import cache

import pytest

from trajgen.agent.modes import explain_modes, named_loop_mode
from trajgen.agent.prompting import VariantPrompts
from trajgen.prompts import VARIANTS, RobotFacts, explain_prompt, get_variant
from trajgen.sim import SceneSpec, World
from trajgen.tasks import episode_rng, get_task
from trajgen.trajectory import WorkspaceLimits
from trajgen.wiring import FirstMessages, RobotSetupError, build_sim_robot, robot_facts
from trajgen.wiring.preview import PLACEHOLDER_INSTRUCTION, declared_facts, first_messages

ROBOTS = ("panda", "sawyer")
TASKS = ("place_apple_in_bowl", None)


@cache
def _facts_of_a_built_world(robot: str, task: str | None) -> RobotFacts:
    """The robot's facts as read from the robot in the task's trial-0 scene."""
    the_task = get_task(task) if task is not None else None
    scene = the_task.build_scene(episode_rng(the_task.id, 0, 0)) if the_task else SceneSpec(())
    world, arm = build_sim_robot(robot, scene)
    try:
        return robot_facts(arm)
    finally:
        world.close()


def _world_built(variant: str, task: str | None, robot: str, loop: str, explain: bool) -> object:
    """The first messages as `trajgen prompt` rendered them from a built world."""
    chosen = get_variant(variant)
    facts = _facts_of_a_built_world(robot, task)
    instruction = get_task(task).instruction if task is not None else PLACEHOLDER_INSTRUCTION
    first, *rest = named_loop_mode(loop, headings=chosen.headings).opening(
        VariantPrompts(chosen, facts), instruction, None, ()
    )
    user = rest[0].content if rest else ""
    system = first.content
    if explain:
        system = explain_prompt(facts, chosen, instruction=None if user else instruction)
    return FirstMessages(system, user, explain_modes(loop, "dense") if explain else "")


@pytest.mark.parametrize("robot", ROBOTS)
@pytest.mark.parametrize("task", TASKS)
def test_the_text_is_what_a_built_world_gave(robot: str, task: str | None) -> None:
    for variant in VARIANTS:
        for loop in ("trajgen", "paper"):
            for explain in (False, True):
                shown = first_messages(variant, task, explain=explain, robot=robot, loop=loop)
                assert shown == _world_built(variant, task, robot, loop, explain), (
                    variant,
                    loop,
                    explain,
                )


def test_no_world_is_built(monkeypatch: pytest.MonkeyPatch) -> None:
    def refuse(*args: object, **kwargs: object) -> None:
        raise AssertionError("a World was built")

    monkeypatch.setattr(World, "__init__", refuse)
    for robot in ROBOTS:
        assert "apple" in first_messages("main", "place_apple_in_bowl", robot=robot).user


def test_a_pose_at_zero_reads_as_zero() -> None:
    """The Sawyer's arm at home gives yaw -0.0, which the prompt once printed as -0.000."""
    start = declared_facts("sawyer").start_pose
    facts = RobotFacts(0.04, 0.08, (-0.0, start[1], start[2], -0.0), WorkspaceLimits(), 100)
    values = facts.placeholders()
    assert (values["start_position"], values["start_yaw"]) == ("[0.000, 0.350, 0.400]", "0.000")


def test_a_real_or_unknown_robot_is_refused() -> None:
    with pytest.raises(RobotSetupError, match="--robot-host"):
        first_messages(robot="franky")
    with pytest.raises(RobotSetupError, match="panda"):
        first_messages(robot="ur5")
