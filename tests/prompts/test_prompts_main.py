"""The main prompt: snapshot, facts, API section from the stubs, and every variant."""

from __future__ import annotations

import ast
import inspect
import math
import os
import re
from dataclasses import replace
from pathlib import Path

import pytest

from trajgen.prompts import (
    ABLATIONS,
    GRIPPER_BINARY,
    MAIN,
    MAIN_API,
    MAIN_SECTIONS,
    OUTPUT_NUMBERS,
    VARIANTS,
    Part,
    PromptError,
    PromptVariant,
    RobotFacts,
    Section,
    api_functions,
    detect_object,
    get_variant,
    part_names,
    render_main_prompt,
    task_failed,
)
from trajgen.prompts.render import fill
from trajgen.trajectory import WorkspaceLimits

SNAPSHOTS = Path(__file__).parent / "snapshots"
FACTS = RobotFacts(
    finger_length_m=0.054,
    max_opening_m=0.08,
    start_pose=(0.0, 0.45, 0.35, 0.0),
    workspace=WorkspaceLimits(),
    points_per_trajectory=100,
)


def _part_texts(variant: PromptVariant) -> dict[str, str]:
    """Each applicable part's rendered text, by name (api excluded)."""
    values = FACTS.placeholders()
    out = {}
    for section in MAIN_SECTIONS:
        for part in section.parts:
            if part.name == "api":
                continue
            if part.output in (None, variant.output) and part.gripper in (None, variant.gripper):
                out[part.name] = fill(part.text, values, where=part.name)
    return out


@pytest.mark.parametrize("name", ["main", "output_numbers", "gripper_binary"])
def test_rendered_prompt_matches_snapshot(name: str) -> None:
    text = render_main_prompt(FACTS, get_variant(name))
    path = SNAPSHOTS / f"{name}.txt"
    if os.environ.get("TRAJGEN_UPDATE_SNAPSHOTS") == "1":
        path.parent.mkdir(exist_ok=True)
        path.write_text(text)
    assert path.exists(), f"no snapshot {path}; run with TRAJGEN_UPDATE_SNAPSHOTS=1"
    assert text == path.read_text(), (
        "prompt changed; review and rerun with TRAJGEN_UPDATE_SNAPSHOTS=1"
    )


def test_robot_facts_reach_the_prompt() -> None:
    other = RobotFacts(
        finger_length_m=0.061,
        max_opening_m=0.085,
        start_pose=(0.1, 0.4, 0.25, math.pi / 2),
        workspace=WorkspaceLimits(x_min=-0.45, z_max=0.55),
        points_per_trajectory=150,
    )
    text = render_main_prompt(other)
    for fragment in (
        "0.061 m long",
        "at most 0.085 m apart",
        "at [0.100, 0.400, 0.250] with yaw 1.571",
        "x in [-0.450, 0.600] m",
        "z in [0.000, 0.550] m",
        "a trajectory has 150 poses",
    ):
        assert fragment in text
    assert "0.054" not in text and "$" not in text


def test_missing_placeholder_fails_loudly() -> None:
    broken = (
        *MAIN_SECTIONS,
        Section("extra", "EXTRA", (Part("oops", "Wrist length: $wrist_length m."),)),
    )
    with pytest.raises(PromptError, match=r"extra\.oops.*\$wrist_length.*finger_length"):
        render_main_prompt(FACTS, sections=broken)
    with pytest.raises(PromptError, match="malformed"):
        fill("costs $ 5", {}, where="x")


def test_facts_are_validated() -> None:
    with pytest.raises(ValueError, match="positive"):
        replace(FACTS, max_opening_m=0.0)
    with pytest.raises(ValueError, match="start_pose"):
        replace(FACTS, start_pose=(0.0, 0.4, math.nan, 0.0))


def test_api_section_matches_the_stubs() -> None:
    text = render_main_prompt(FACTS)
    listed = re.findall(r"^\d+\. (\w+\(.*\) -> \w+)$", text, flags=re.MULTILINE)
    assert [s.split("(")[0] for s in listed] == [fn.__name__ for fn in MAIN_API]
    for line, fn in zip(listed, MAIN_API, strict=True):
        stub = ast.parse(f"def {line}: ...").body[0]
        assert isinstance(stub, ast.FunctionDef)
        real = inspect.signature(fn, eval_str=True)
        assert [a.arg for a in stub.args.args] == list(real.parameters)
        for arg, param in zip(stub.args.args, real.parameters.values(), strict=True):
            assert arg.annotation is not None
            assert eval(ast.unparse(arg.annotation)) == param.annotation
        assert ast.unparse(stub.returns) == "None" and real.return_annotation is None  # type: ignore[arg-type]
        doc = inspect.getdoc(fn)
        assert doc is not None and doc.splitlines()[0] in text
    assert "task_failed" not in text  # only for the success check
    assert [fn.__name__ for fn in MAIN_API] == [
        "detect_object",
        "execute_trajectory",
        "open_gripper",
        "close_gripper",
        "task_completed",
    ]


def test_stubs_only_document() -> None:
    with pytest.raises(RuntimeError, match="robot runtime"):
        detect_object("can")
    with pytest.raises(RuntimeError, match="robot runtime"):
        task_failed()


def test_the_prompt_covers_what_the_paper_lists() -> None:
    text = render_main_prompt(FACTS).lower()
    for topic in (
        "x increases to the right",
        "y increases away",
        "z increases upwards",
        "metres",
        "parallel to the x-axis",
        "anticlockwise",
        "clear objects and the tabletop",
        "number of poses sets the speed",
        "sub-trajectory steps",
        "lowered to make contact",
        "shape of the motion",
        "which part",
        "approach",
        "reuse them",
        "document every function",
        "trajectory_1",
        "starts exactly where the previous one",
        "3 decimal places",
        "```python",
        "stop writing and wait",
    ):
        assert topic in text, topic


def test_twelve_ablation_columns_in_figure_order() -> None:
    assert [v.paper_column for v in ABLATIONS.values()] == list(range(1, 13))
    keywords = [
        "sub-trajectory",
        "lower the gripper",
        "each code block",
        "reusable",
        "step number",
        "clear objects and the tabletop",
        "approach",
        "shape of the motion",
        "object part",
        "collision-avoidance section",
        "section headings",
        "chain",
    ]
    for variant, word in zip(ABLATIONS.values(), keywords, strict=True):
        assert word in variant.description
        assert VARIANTS[variant.name] is variant


@pytest.mark.parametrize("name", list(ABLATIONS))
def test_each_ablation_removes_exactly_its_parts(name: str) -> None:
    variant = ABLATIONS[name]
    full = render_main_prompt(FACTS)
    cut = render_main_prompt(FACTS, variant)
    assert cut != full and len(cut) < len(full)
    removed_parts = {
        p.name for s in MAIN_SECTIONS if s.name in variant.removed for p in s.parts
    } | (variant.removed & set(part_names()))
    for part, text in _part_texts(MAIN).items():
        assert text in full
        if part in removed_parts:
            assert text not in cut, part
        else:
            assert text in cut, part
    headings = [s.heading for s in MAIN_SECTIONS if s.heading]
    for section in MAIN_SECTIONS:
        if section.heading:
            shown = f"{section.heading}:" in cut
            assert shown == (variant.headings and section.name not in variant.removed)
    assert all(f"{h}:" in full for h in headings)


def test_without_composes_and_rejects_unknown_names() -> None:
    both = MAIN.without("collision", "motion_shape")
    text = render_main_prompt(FACTS, both)
    assert "AVOIDING COLLISIONS" not in text and "shape of the motion" not in text
    assert "SPEED:" in text
    with pytest.raises(PromptError, match=r"unknown section/part.*collisions.*parts: role"):
        MAIN.without("collisions")
    with pytest.raises(PromptError, match="valid: main"):
        get_variant("nope")


def test_numbers_output_variant_asks_for_tagged_numbers_not_code() -> None:
    text = render_main_prompt(FACTS, OUTPUT_NUMBERS)
    assert "<trajectory>" in text and "</trajectory>" in text
    assert "no functions, loops or variables" in text
    assert "execute_trajectory(" not in text
    assert "execute_trajectory" not in [fn.__name__ for fn in api_functions(OUTPUT_NUMBERS)]
    for code_only in ("reusable_functions", "numbered_trajectories", "print_values"):
        assert _part_texts(MAIN)[code_only] not in text


def test_binary_gripper_variant_uses_a_fifth_value_instead_of_functions() -> None:
    text = render_main_prompt(FACTS, GRIPPER_BINARY)
    assert "[x, y, z, yaw, gripper]" in text and "0 for open and 1 for closed" in text
    assert "open_gripper" not in text and "close_gripper" not in text
    assert GRIPPER_BINARY.with_gripper_value and not MAIN.with_gripper_value
    assert "[x, y, z, yaw]:" in render_main_prompt(FACTS)
