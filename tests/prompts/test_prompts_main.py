"""The main prompt against the paper's content (PROMPT-SPEC): the ID set of `main`, each
ablation column's exact removal, the numbers and binary modes, trajgen's additions, the
API section from the stubs, the robot's facts, snapshots, and bad variants."""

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
    ADDITIONS,
    GRIPPER_BINARY,
    MAIN,
    MAIN_SECTIONS,
    MAIN_TOOLS,
    OUTPUT_NUMBERS,
    SPEC_IDS,
    VARIANTS,
    Part,
    PromptError,
    PromptVariant,
    RenderedPart,
    RobotFacts,
    Section,
    Tool,
    api_tools,
    bind,
    explain_prompt,
    get_variant,
    render_main_prompt,
    render_parts,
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

# PROMPT-SPEC's main prompt, written out here independently of the code under test.
PAPER_IDS = [
    "R1",
    "R2",
    "F1",
    "F2",
    "F3",
    "E1",
    "E2",
    "E3",
    "E4",
    "E5",
    "E6",
    "C1",
    "C2",
    "C2p",
    "V1",
    "V2",
    "G1",
    "G2",
    "G2f",
    "G2r",
    "G3",
    "G3x",
    "G4",
    "G5",
    "G6",
    "P1",
    "P2",
    "P2s",
    "P3",
    "P4",
    "P5",
    "P5g",
    "P6",
    "P6n",
    "P7",
]

# PROMPT-SPEC's ablation table: the IDs each column removes, and the IDs whose wording
# it changes (what remains of them must say so).
COLUMNS: dict[str, tuple[set[str], set[str]]] = {
    "no_sub_trajectory_steps": (
        {"G2", "G2f", "G2r", "G3", "G3x", "P5", "P5g", "P6", "P6n"},
        set(),
    ),
    "no_stepwise_execution": ({"F3", "P2s", "P7"}, set()),
    "no_motion_shape": ({"G1"}, set()),
    "no_approach_description": ({"P4"}, set()),
    "no_lower_gripper_plan": ({"P5g"}, set()),
    "no_reusable_functions": ({"G2f", "G4"}, set()),
    "no_numbered_trajectories": ({"P6n"}, {"G3"}),
    "no_chain_steps": ({"G3", "G3x", "P6n"}, set()),
    "no_object_part": ({"P1"}, {"F2", "P2"}),
    "no_collision_section": ({"C1", "C2", "C2p"}, set()),
    "no_clear_objects_phrase": ({"C2p"}, set()),
    "no_section_headings": (set(), set()),
}

# PROMPT-SPEC's "not in the paper's prompt", as the old prompt worded it.
NOT_IN_PAPER = (
    "use yaw theta",  # aligning the yaw with an object
    "open_gripper() or close_gripper() between",  # when to open and close
    "0.054",  # finger length
    "finger length",
    "workspace",  # limits
    "0.700",
    "0.100 m",  # maximum distance between poses
    "a handle, a lid",  # example parts
    "an arc, a circle",  # example motion shapes
    "as parameters",
)


def _ids(parts: list[RenderedPart]) -> list[str]:
    return [i for p in parts for i in p.ids]


def _by_id(parts: list[RenderedPart]) -> dict[str, str]:
    return {i: p.text for p in parts for i in p.ids}


@pytest.mark.parametrize("name", ["main", "output_numbers", "gripper_binary", "main+hints"])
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


def test_main_carries_each_paper_id_once_and_nothing_untagged() -> None:
    parts = render_parts(FACTS, MAIN)
    assert _ids(parts) == PAPER_IDS == list(SPEC_IDS)
    for part in parts:
        assert part.heading or part.ids, part.text
        assert part.addition is None
    text = render_main_prompt(FACTS).lower()
    for fragment in NOT_IN_PAPER:
        assert fragment.lower() not in text, fragment


def test_main_states_the_paper_s_facts_for_this_robot() -> None:
    other = RobotFacts(
        finger_length_m=0.061,
        max_opening_m=0.085,
        start_pose=(0.1, 0.4, 0.25, math.pi / 2),
        workspace=WorkspaceLimits(yaw_min=-2.5, yaw_max=2.5),
        points_per_trajectory=150,
    )
    by_id = _by_id(render_parts(other))
    assert "[0.100, 0.400, 0.250] with yaw 1.571" in by_id["E2"] and "open" in by_id["E2"]
    assert "from -2.500 to 2.500" in by_id["E3"]
    assert "parallel to the y-axis" in by_id["E4"]  # turned a quarter at the start
    assert "0.085 m" in by_id["E5"]
    assert "150 points" in by_id["V1"] and "at least 150 points" in by_id["G2"]
    main = _by_id(render_parts(FACTS))
    assert "from -pi to pi" in main["E3"] and "parallel to the x-axis" in main["E4"]
    assert "right" in main["E1"] and "away" in main["E1"] and "upwards" in main["E1"]
    assert "anticlockwise" in main["E6"] and "clockwise" in main["E6"]
    assert "$" not in render_main_prompt(other)


def test_missing_placeholder_fails_loudly() -> None:
    broken = (
        *MAIN_SECTIONS,
        Section("extra", "EXTRA", (Part(("G1",), "Wrist length: $wrist_length m."),)),
    )
    with pytest.raises(PromptError, match=r"extra\.G1.*\$wrist_length.*finger_length"):
        render_main_prompt(FACTS, sections=broken)
    with pytest.raises(PromptError, match="malformed"):
        fill("costs $ 5", {}, where="x")


def test_facts_are_validated() -> None:
    with pytest.raises(ValueError, match="positive"):
        replace(FACTS, max_opening_m=0.0)
    with pytest.raises(ValueError, match="start_pose"):
        replace(FACTS, start_pose=(0.0, 0.4, math.nan, 0.0))
    with pytest.raises(ValueError, match="point_spacing_m"):
        replace(FACTS, point_spacing_m=0.5)


def test_api_section_matches_the_tools() -> None:
    text = render_main_prompt(FACTS)
    listed = re.findall(r"^\d+\. (\w+\(.*\) -> \w+)$", text, flags=re.MULTILINE)
    tools = api_tools(MAIN)
    assert [s.split("(")[0] for s in listed] == [tool.name for tool in tools]
    for line, tool in zip(listed, tools, strict=True):
        stub = ast.parse(f"def {line}: ...").body[0]  # the listing is a Python signature
        assert isinstance(stub, ast.FunctionDef)
        assert [a.arg for a in stub.args.args] == [p.name for p in tool.params]
        for arg, param in zip(stub.args.args, tool.params, strict=True):
            assert arg.annotation is not None and ast.unparse(arg.annotation) == param.type
        assert stub.returns is not None and ast.unparse(stub.returns) == "None"
        doc = inspect.cleandoc(tool.doc)
        assert doc.splitlines()[0] in text
    assert "task_failed" not in text  # only for the success check
    assert listed[0] == "detect_object(object_or_object_part: str) -> None"
    assert [tool.name for tool in tools] == [
        "detect_object",
        "execute_trajectory",
        "open_gripper",
        "close_gripper",
        "task_completed",
    ]


class _Api:
    """A RobotApi that records what its detect_object was called with."""

    def __init__(self) -> None:
        self.asked: list[object] = []

    def detect_object(self, object_name: object) -> object:
        self.asked.append(object_name)
        return "found"

    def execute_trajectory(self, trajectory: object) -> object: ...
    def open_gripper(self) -> object: ...
    def close_gripper(self) -> object: ...
    def task_completed(self) -> object: ...


def test_a_bound_tool_takes_the_documented_arguments_only() -> None:
    api = _Api()
    handlers = bind(api_tools(MAIN), api)
    assert list(handlers) == [t.name for t in MAIN_TOOLS]
    detect = handlers["detect_object"]
    assert detect("can") == "found"
    assert detect(object_or_object_part="mug") == "found"
    assert api.asked == ["can", "mug"]
    with pytest.raises(TypeError, match=r"^detect_object\(object_or_object_part: str\) -> None: "):
        detect(name="can")  # the implementation's own parameter name is not the documented one
    with pytest.raises(TypeError, match="too many positional arguments"):
        handlers["task_completed"](1)
    whole = bind(api_tools(MAIN.without("P1")), api)["detect_object"]
    assert whole(object="bowl") == "found"  # the same handler, documented as P1 removed says


def test_a_tool_needs_an_identifier_and_a_doc() -> None:
    with pytest.raises(ValueError, match="identifier"):
        Tool(name="detect object", doc="Detect.", handler=lambda api: api)
    with pytest.raises(ValueError, match="no documentation"):
        Tool(name="detect", doc="  ", handler=lambda api: api)


def test_twelve_ablation_columns_in_figure_order() -> None:
    assert [v.paper_column for v in ABLATIONS.values()] == list(range(1, 13))
    assert set(ABLATIONS) == set(COLUMNS)
    for variant in ABLATIONS.values():
        assert VARIANTS[variant.name] is variant


@pytest.mark.parametrize("name", list(COLUMNS))
def test_each_ablation_removes_exactly_the_paper_s_ids(name: str) -> None:
    removed, reworded = COLUMNS[name]
    variant = ABLATIONS[name]
    full, cut = render_parts(FACTS, MAIN), render_parts(FACTS, variant)
    assert set(_ids(full)) - set(_ids(cut)) == removed
    assert sorted(_ids(cut)) == sorted(set(_ids(full)) - removed)  # the rest, each once
    before, after = _by_id(full), _by_id(cut)
    for spec_id, text in after.items():
        assert (text != before[spec_id]) == (spec_id in reworded), spec_id
    headings = {p.section for p in cut if p.heading}
    if name == "no_section_headings":
        text = render_main_prompt(FACTS, variant)
        assert not headings and not any(f"{s.heading}:" in text for s in MAIN_SECTIONS if s.heading)
    else:  # a heading stays exactly where some of its section stays
        assert headings == {p.section for p in cut if not p.heading} - {"role"}


def test_collision_column_drops_the_heading_with_the_section() -> None:
    text = render_main_prompt(FACTS, ABLATIONS["no_collision_section"])
    assert "COLLISION" not in text and "COLLISION AVOIDANCE:" in render_main_prompt(FACTS)


def test_number_column_names_the_steps_in_prose() -> None:
    g3 = _by_id(render_parts(FACTS, ABLATIONS["no_numbered_trajectories"]))["G3"]
    assert "trajectory 2" in g3 and "trajectory 1" in g3
    assert "trajectory_" not in render_main_prompt(FACTS, ABLATIONS["no_numbered_trajectories"])
    assert "trajectory_2" in _by_id(render_parts(FACTS))["G3"]


def test_object_part_column_speaks_of_objects_only() -> None:
    text = render_main_prompt(FACTS, ABLATIONS["no_object_part"])
    assert "detect_object(object: str) -> None" in text
    assert not re.search(r"\bparts?\b", text)
    assert "part" in _by_id(render_parts(FACTS))["F2"]


@pytest.mark.parametrize("variant", [ABLATIONS["no_object_part"], OUTPUT_NUMBERS.without("P1")])
def test_without_the_object_part_planning_starts_with_detection_not_then(
    variant: PromptVariant,
) -> None:
    p2 = _by_id(render_parts(FACTS, variant))["P2"]
    assert p2.startswith("Detect the objects") and "Then" not in p2
    assert _by_id(render_parts(FACTS))["P2"].startswith("Then detect")


def test_numbers_mode_is_the_paper_s() -> None:
    parts = render_parts(FACTS, OUTPUT_NUMBERS)
    by_id = _by_id(parts)
    # the authors' numbers prompt has no stop line after the trajectory (P7): it stops
    # only after an action
    assert set(_ids(parts)) == set(PAPER_IDS) - {"G2f", "G3x", "G4", "G5", "P6n", "P7"}
    assert len(_ids(parts)) == len(set(_ids(parts)))
    assert "[x, y, z, yaw, gripper]" in by_id["R2"] and "gripper value 1" in by_id["E2"]
    assert "<detect>" in by_id["F2"] and "<task_completed/>" in by_id["F2"]
    assert "0.010 m apart" in by_id["V1"] and "further apart" in by_id["V2"]
    assert "100" not in by_id["G2"] and "in words" in by_id["P3"]
    assert "<trajectory>" in by_id["G6"] and "Python list" in by_id["G6"]
    assert "no functions" in by_id["G6"] and "commented out" in by_id["G6"]
    text = render_main_prompt(FACTS, OUTPUT_NUMBERS)
    assert "```" not in text and "execute_trajectory" not in text and "100" not in text
    assert "FUNCTIONS:" not in text and "ACTIONS:" in text
    assert text.count("wait") == 2  # after an action tag (F3) and after detecting (P2s)
    assert [tool.name for tool in api_tools(OUTPUT_NUMBERS)] == [
        "detect_object",
        "task_completed",
    ]
    objects_only = OUTPUT_NUMBERS.without("P1")
    assert "part" not in _by_id(render_parts(FACTS, objects_only))["F2"]


def test_binary_mode_is_the_paper_s() -> None:
    parts = render_parts(FACTS, GRIPPER_BINARY)
    assert _ids(parts) == PAPER_IDS
    by_id = _by_id(parts)
    assert "[x, y, z, yaw, gripper]" in by_id["R2"]
    assert "open: gripper value 1 (0 is closed)" in by_id["E2"]
    assert "orientation and the gripper state" in by_id["G4"]
    text = render_main_prompt(FACTS, GRIPPER_BINARY)
    assert "open_gripper" not in text and "close_gripper" not in text
    assert GRIPPER_BINARY.with_gripper_value and not MAIN.with_gripper_value
    assert "[x, y, z, yaw]:" in render_main_prompt(FACTS)


@pytest.mark.parametrize("addition", [a.name for a in ADDITIONS])
def test_each_addition_is_its_own_switch(addition: str) -> None:
    variant = get_variant(f"main+{addition}")
    parts = render_parts(FACTS, variant)
    added = [p for p in parts if p.addition is not None]
    assert added and {p.addition for p in added} == {addition}
    assert all(not p.ids for p in added)
    assert _ids(parts) == PAPER_IDS  # the paper's content is untouched
    assert all(p.addition != addition for p in render_parts(FACTS, MAIN))


def test_hints_bring_back_what_the_paper_does_not_state() -> None:
    text = render_main_prompt(FACTS, get_variant("main+hints"))
    for fragment in ("use yaw theta", "open_gripper() or close_gripper() between", "0.054 m long"):
        assert fragment in text
    assert "x in [-0.600, 0.600] m" in text and "table top is at z = 0.000" in text


def test_additions_combine_with_ablations_and_modes() -> None:
    variant = get_variant("no_motion_shape+grasp_yaw+fingers")
    parts = render_parts(FACTS, variant)
    assert "G1" not in _ids(parts) and {p.addition for p in parts} == {None, "grasp_yaw", "fingers"}
    numbers = render_main_prompt(FACTS, get_variant("output_numbers+gripper_plan"))
    assert "(1 open, 0 closed)" in numbers
    assert get_variant("no_section_headings+hints").headings is False


def test_the_task_ends_the_first_message_where_the_authors_put_it() -> None:
    first = render_main_prompt(FACTS, instruction="  stir the mug with the spoon ")
    assert first == render_main_prompt(FACTS) + '\nThe task: "stir the mug with the spoon"\n'
    numbers = render_main_prompt(FACTS, OUTPUT_NUMBERS, instruction="shake the mustard bottle")
    assert numbers.rstrip().splitlines()[-1] == 'The task: "shake the mustard bottle"'
    assert '[task] The task: "x"' in explain_prompt(FACTS, instruction="x")
    with pytest.raises(PromptError, match="instruction is empty"):
        render_main_prompt(FACTS, instruction="  ")


def test_explain_marks_every_line() -> None:
    text = explain_prompt(FACTS, get_variant("main+grasp_yaw"))
    lines = [ln for ln in text.splitlines() if ln.strip()]
    starts = [ln for ln in lines if ln.startswith("[")]
    api_lines = [ln for ln in lines if not ln.startswith("[")]
    assert all(re.match(r"(\d+\. |   )", ln) for ln in api_lines)  # the API listing inside F2
    assert "[R1] You control a robot arm" in text and "[C2] " in text and "[C2p] " in text
    assert "[addition: grasp_yaw] " in text and "[heading] FUNCTIONS:" in text
    marked = set(re.findall(r"\[([A-Z]\d+[a-z]?)(?:,[A-Z]\d+[a-z]?)*\] ", text))
    assert marked == set(PAPER_IDS) and len(starts) > len(PAPER_IDS) // 2


def test_a_variant_that_removes_what_the_prompt_lacks_fails_when_defined() -> None:
    with pytest.raises(PromptError, match=r"removes X9.*carries: R1, R2"):
        PromptVariant("bad", "x", removed=frozenset({"X9"}))
    with pytest.raises(PromptError, match=r"removes G4, which the numbers/binary prompt"):
        PromptVariant("bad", "x", removed=frozenset({"G4"}), output="numbers", gripper="binary")
    with pytest.raises(PromptError, match=r"removes G5"):
        OUTPUT_NUMBERS.without("G5")
    with pytest.raises(PromptError, match="needs gripper='binary'"):
        PromptVariant("bad", "x", output="numbers")
    with pytest.raises(PromptError, match="additions: workspace, fingers"):
        PromptVariant("bad", "x", additions=("wrist",))
    both = MAIN.without("C1", "C2", "C2p", "G1")
    assert "COLLISION" not in render_main_prompt(FACTS, both)


@pytest.mark.parametrize(
    ("name", "fragment"),
    [
        ("nope", "valid: main, no_sub_trajectory_steps"),
        ("main+wrist", "no addition wrist"),
        ("nope+hints", "followed by +hints or by +workspace, +fingers"),
        ("main+hints+fingers", "adds an addition twice"),
    ],
)
def test_unknown_variant_names_list_the_valid_ones(name: str, fragment: str) -> None:
    with pytest.raises(PromptError) as err:
        get_variant(name)
    assert fragment in str(err.value)


@pytest.mark.parametrize("name", ["main", "output_numbers", "gripper_binary", "main+hints"])
def test_the_scripted_references_read_the_start_pose_from_the_prompt(name: str) -> None:
    from trajgen.llm import Message
    from trajgen.tasks.reference import _start_pose

    facts = replace(FACTS, start_pose=(0.1, 0.3, 0.45, 0.25))
    system = Message("system", render_main_prompt(facts, get_variant(name)))
    assert _start_pose([system]) == (0.1, 0.3, 0.45, 0.25)
