"""Every prompt variant the experiments use, by name.

The twelve columns of the paper's prompt-ablation figure (each removes exactly the
spec IDs of PROMPT-SPEC's table), the numbers output mode and the binary gripper mode.
trajgen's own additions are switched on with "+": "main+hints" (all of them),
"main+grasp_yaw", "no_motion_shape+fingers+workspace", ...
"""

from __future__ import annotations

from collections.abc import Mapping

from trajgen.prompts.render import PromptError, PromptVariant, addition_names

__all__ = [
    "ABLATIONS",
    "GRIPPER_BINARY",
    "HINTS",
    "HINT_ADDITIONS",
    "MAIN",
    "MAIN_HINTS",
    "OUTPUT_NUMBERS",
    "VARIANTS",
    "VISION",
    "get_variant",
]

MAIN = PromptVariant("main", "the full task-agnostic prompt")

_ABLATION_COLUMNS: tuple[tuple[str, str, tuple[str, ...]], ...] = (
    (
        "no_sub_trajectory_steps",
        "break the trajectory down into sub-trajectory steps",
        ("G2", "G2f", "G2r", "G3", "G3x", "P5", "P5g", "P6", "P6n"),
    ),
    ("no_lower_gripper_plan", "plan when to lower the gripper to make contact", ("P5g",)),
    (
        "no_stepwise_execution",
        "break generation and execution into steps: stop after each code block",
        ("F3", "P2s", "P7"),
    ),
    (
        "no_reusable_functions",
        "define reusable and specific functions, annotate them",
        ("G2f", "G4"),
    ),
    (
        "no_numbered_trajectories",
        "name each trajectory variable with its step number",
        ("P6n",),
    ),
    ("no_clear_objects_phrase", "the phrase 'clear objects and the tabletop'", ("C2p",)),
    ("no_approach_description", "describe how best to approach the object", ("P4",)),
    ("no_motion_shape", "describe the shape of the motion trajectory", ("G1",)),
    ("no_object_part", "describe the object part most suitable for interaction", ("P1",)),
    ("no_collision_section", "the entire collision-avoidance section", ("C1", "C2", "C2p")),
    ("no_section_headings", "the section headings", ()),
    (
        "no_chain_steps",
        "chain sub-trajectories (start of one = end of the previous)",
        ("G3", "G3x", "P6n"),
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
    "poses with the gripper state as literal numbers between <trajectory> tags, actions "
    "as tags, no code",
    output="numbers",
    gripper="binary",
)
GRIPPER_BINARY = PromptVariant(
    "gripper_binary",
    "code as usual; the gripper state as a fifth pose value (1 open, 0 closed) instead of "
    "functions",
    gripper="binary",
)

HINTS = "hints"
"""The name that switches on trajgen's text additions at once (all but VISION)."""
VISION = "vision"
"""The addition describing attached camera images; an episode's vision setting (other
than none) switches it on, so "hints" leaves it out."""
HINT_ADDITIONS: tuple[str, ...] = tuple(a for a in addition_names() if a != VISION)

MAIN_HINTS = MAIN.plus(*HINT_ADDITIONS, name=f"main+{HINTS}")

VARIANTS: Mapping[str, PromptVariant] = {
    v.name: v for v in (MAIN, *ABLATIONS.values(), OUTPUT_NUMBERS, GRIPPER_BINARY, MAIN_HINTS)
}
"""The named variants. Any of them + additions ("no_motion_shape+grasp_yaw") also works
through get_variant."""


def _valid() -> str:
    return (
        f"{', '.join(VARIANTS)}; and any of these without '+' followed by +{HINTS} or by "
        f"+{', +'.join(addition_names())}"
    )


def get_variant(name: str) -> PromptVariant:
    """The variant called name: a VARIANTS key, or a base variant with '+addition'
    suffixes. PromptError naming the valid names otherwise."""
    if name in VARIANTS:
        return VARIANTS[name]
    base, *extra = name.split("+")
    if base not in VARIANTS or "+" in base or not extra:
        raise PromptError(f"unknown prompt variant {name!r}; valid: {_valid()}")
    wanted = [a for e in extra for a in (HINT_ADDITIONS if e == HINTS else (e,))]
    unknown = [a for a in wanted if a not in addition_names()]
    if unknown:
        raise PromptError(
            f"unknown prompt variant {name!r}: no addition {', '.join(unknown)}; valid: {_valid()}"
        )
    try:
        return VARIANTS[base].plus(*wanted, name=name)
    except PromptError as exc:
        raise PromptError(f"prompt variant {name!r}: {exc}") from None
