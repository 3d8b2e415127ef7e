"""Every prompt variant the experiments use, by name.

The twelve removal columns of the paper's prompt-ablation figure (one part of the
main prompt removed each), the numbers-between-tags output mode and the binary
gripper mode.
"""

from __future__ import annotations

from collections.abc import Mapping

from trajgen.prompts.render import PromptError, PromptVariant

__all__ = ["ABLATIONS", "GRIPPER_BINARY", "MAIN", "OUTPUT_NUMBERS", "VARIANTS", "get_variant"]

MAIN = PromptVariant("main", "the full task-agnostic prompt")

_ABLATION_COLUMNS: tuple[tuple[str, str, tuple[str, ...]], ...] = (
    (
        "no_sub_trajectory_steps",
        "break the trajectory down into sub-trajectory steps",
        ("sub_trajectory_steps",),
    ),
    ("no_lower_gripper_plan", "plan when to lower the gripper to make contact", ("lower_gripper",)),
    (
        "no_stepwise_execution",
        "stop after each code block and use its output",
        ("stop_after_block", "detect_stop"),
    ),
    (
        "no_reusable_functions",
        "define reusable and specific functions, documented",
        ("reusable_functions", "document_functions"),
    ),
    (
        "no_numbered_trajectories",
        "name each trajectory variable with its step number",
        ("numbered_trajectories",),
    ),
    (
        "no_clear_objects_phrase",
        "the phrase 'clear objects and the tabletop'",
        ("clear_objects_phrase",),
    ),
    ("no_approach_description", "describe how best to approach the object", ("approach",)),
    ("no_motion_shape", "describe the shape of the motion trajectory", ("motion_shape",)),
    ("no_object_part", "describe the object part most suitable for interaction", ("object_part",)),
    ("no_collision_section", "the entire collision-avoidance section", ("collision",)),
    ("no_section_headings", "the section headings", ()),
    (
        "no_chain_steps",
        "chain sub-trajectories (start of one = end of the previous)",
        ("chain_steps",),
    ),
)

ABLATIONS: Mapping[str, PromptVariant] = {
    name: PromptVariant(
        name,
        f"main prompt without: {what}",
        removed=frozenset(removed),
        headings=name != "no_section_headings",
        paper_column=column,
    )
    for column, (name, what, removed) in enumerate(_ABLATION_COLUMNS, 1)
}
"""The paper's prompt-ablation columns, in figure order (paper_column 1..12)."""

OUTPUT_NUMBERS = PromptVariant(
    "output_numbers",
    "poses as literal numbers between <trajectory> tags, no code that computes them",
    output="numbers",
)
GRIPPER_BINARY = PromptVariant(
    "gripper_binary",
    "the gripper state as a fifth pose value (0 open, 1 closed) instead of functions",
    gripper="binary",
)

VARIANTS: Mapping[str, PromptVariant] = {
    v.name: v for v in (MAIN, *ABLATIONS.values(), OUTPUT_NUMBERS, GRIPPER_BINARY)
}


def get_variant(name: str) -> PromptVariant:
    try:
        return VARIANTS[name]
    except KeyError:
        raise PromptError(
            f"unknown prompt variant {name!r}; valid: {', '.join(VARIANTS)}"
        ) from None
