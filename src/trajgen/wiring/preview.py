"""What the model receives first in an episode, for `trajgen prompt` and the estimates of
`bench --dry-run`: the system message and the first user message as the loop mode opens an
attempt, rendered from the task's instruction and the robot's declared facts, without
building a world."""

from __future__ import annotations

from dataclasses import dataclass

from trajgen.agent.modes import explain_modes, named_loop_mode
from trajgen.agent.prompting import VariantPrompts
from trajgen.prompts import RobotFacts, explain_prompt, get_variant
from trajgen.tasks import get_task
from trajgen.wiring.robots import (
    POINT_SPACING_M,
    POINTS_PER_TRAJECTORY,
    RobotSetupError,
    check_robot,
)

__all__ = ["PLACEHOLDER_INSTRUCTION", "FirstMessages", "declared_facts", "first_messages"]

PLACEHOLDER_INSTRUCTION = "<the task's instruction>"
"""Stands for the instruction when no task is given."""


@dataclass(frozen=True)
class FirstMessages:
    """system: the main prompt as sent (or, explained, with each line's spec IDs or
    "addition"). user: the first user message ("" where the loop mode sends the task in
    the system message, as the paper loop does). modes: explained, what the loop and track
    modes do (else "")."""

    system: str
    user: str
    modes: str = ""


def declared_facts(robot: str) -> RobotFacts:
    """What the prompt states about the simulated catalogue robot `robot` at the start of
    an episode, from its catalogue entry (trajgen.robots.catalog): its hand's fingers and
    opening, its start pose and its measured workspace. The facts robot_facts reads from
    the robot once its world is built and it is at home (its start pose, rounded to mm, is
    the entry's). RobotSetupError names the valid robots, or says that a real one has no
    declared start."""
    entry = check_robot(robot, None)
    if entry.runs != "simulation":
        raise RobotSetupError(f"robot {robot!r} is a real robot, not a simulated one")
    return RobotFacts(
        finger_length_m=entry.hand.finger_length,
        max_opening_m=entry.hand.max_opening,
        start_pose=entry.start_pose,
        workspace=entry.limits,
        points_per_trajectory=POINTS_PER_TRAJECTORY,
        point_spacing_m=POINT_SPACING_M,
    )


def first_messages(
    variant: str = "main",
    task: str | None = None,
    *,
    explain: bool = False,
    robot: str = "panda",
    loop: str = "trajgen",
    track: str = "dense",
) -> FirstMessages:
    """The first two messages of an episode with prompt variant (a get_variant name) on
    task (its instruction; None: a placeholder instruction), for the simulated catalogue
    robot `robot` (its declared_facts); loop, track: the modes explain describes.
    PromptError / KeyError name the valid variants / tasks / modes; RobotSetupError the
    valid robots."""
    modes = explain_modes(loop, track)  # checked even when not shown
    chosen = get_variant(variant)
    the_task = get_task(task) if task is not None else None
    facts = declared_facts(robot)
    prompts = VariantPrompts(chosen, facts)
    instruction = the_task.instruction if the_task else PLACEHOLDER_INSTRUCTION
    first, *rest = named_loop_mode(loop, headings=chosen.headings).opening(
        prompts, instruction, None, ()
    )
    user = rest[0].content if rest else ""
    system = first.content
    if explain:
        system = explain_prompt(facts, chosen, instruction=None if user else instruction)
    return FirstMessages(system=system, user=user, modes=modes if explain else "")
