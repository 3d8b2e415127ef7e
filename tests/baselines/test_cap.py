"""The Code-as-Policies-style baseline through the real loop, world, sandbox and prompts.

The model is a ScriptedLLM whose replies are CaP-style code; everything else is real.
"""

from __future__ import annotations

import ast
import inspect
import math
import re
from collections.abc import Iterator

import pytest

from trajgen.agent import EpisodeConfig
from trajgen.agent.record import EpisodeRecord
from trajgen.baselines import (
    BASE_EXAMPLES,
    CAP_API,
    CAP_METHODS,
    HELD_OUT_INSTRUCTIONS,
    TASK_EXAMPLES,
    CapPrimitives,
    CodeAsPolicies,
    object_box,
    scene_names,
    task_examples,
)
from trajgen.baselines.example import SECTIONS
from trajgen.environments import SimEnvironment
from trajgen.llm import ScriptedLLM
from trajgen.prompts import MAIN, OUTPUT_NUMBERS, RobotFacts, bind, get_variant
from trajgen.sandbox import screen_code
from trajgen.sandbox.policy import SAFE_BUILTIN_NAMES
from trajgen.tasks import TASKS, episode_rng, get_task
from trajgen.wiring import first_messages, robot_facts, run_episode, sim_environment
from trajgen.wiring.backends import NO_DETECTION_LABEL
from trajgen.wiring.episode import verdict_lines
from trajgen.wiring.methods import METHODS, get_method

FAST = EpisodeConfig(
    video=False, max_attempts=1, max_turns=4, method="cap", perception="ground-truth"
)
"""The baseline as the paper ran it: ground-truth perception."""
PAPER_APPENDIX_TASKS = 30


def code(text: str) -> str:
    return f"```python\n{text}\n```"


COMPLETED = code("task_completed()")


def run(
    task: str, replies: list[str], config: EpisodeConfig = FAST
) -> tuple[EpisodeRecord, ScriptedLLM]:
    llm = ScriptedLLM(replies)
    return run_episode(task, llm, config=config), llm


# --- the method in the registry ---------------------------------------------------------
def test_the_three_variants_are_registered_with_0_10_and_20_extra_examples() -> None:
    assert {"cap", "cap_10", "cap_20"} <= set(METHODS)
    counts = {name: len(get_method(name).examples) - len(BASE_EXAMPLES)  # type: ignore[attr-defined]
              for name in CAP_METHODS}  # fmt: skip
    assert counts == {"cap": 0, "cap_10": 10, "cap_20": 20}
    # Code as Policies' prompts hold several dozen examples (the paper counts 77 with
    # its task examples): ours cover the same ground in about the same number
    assert len(BASE_EXAMPLES) >= 60
    per_section = {s: sum(e.section == s for e in BASE_EXAMPLES) for s in SECTIONS}
    assert per_section.pop("tasks") == 0 and min(per_section.values()) >= 8, per_section


def test_an_unsupported_example_count_or_output_mode_is_refused() -> None:
    with pytest.raises(ValueError, match="0, 10 or 20"):
        CodeAsPolicies("cap_5", 5)
    with pytest.raises(ValueError, match="output 'code'"):
        CAP_METHODS["cap"].api(None, OUTPUT_NUMBERS)  # type: ignore[arg-type]


@pytest.mark.parametrize("variant", ["no_motion_shape", "main+hints", "no_section_headings"])
def test_a_zero_shot_prompt_variant_is_refused_not_ignored(variant: str) -> None:
    with pytest.raises(ValueError, match="prompt of its own"):
        CAP_METHODS["cap"].api(None, get_variant(variant))  # type: ignore[arg-type]


# --- examples never leak the held-out tasks ----------------------------------------------
HELD_OUT_WORDS = ("toaster", "bread", "charger", "plug", "tissue", "dispenser", "lamp",
                  "brightness", "dimmer", "towel", "rack", "pan", "bottle cap", "avoid",
                  "[0.0,0.3", "0.3, 0.0")  # fmt: skip


def test_the_paper_splits_its_30_tasks_into_10_held_out_and_20_with_examples() -> None:
    queries = [e.query for e in TASK_EXAMPLES]
    assert len(HELD_OUT_INSTRUCTIONS) == 10 and len(queries) == 20
    assert len(set(queries) | set(HELD_OUT_INSTRUCTIONS)) == PAPER_APPENDIX_TASKS
    registered = {t.instruction for t in TASKS.values()}
    held_out_registered = registered & set(HELD_OUT_INSTRUCTIONS)
    assert held_out_registered, "the registry holds some held-out tasks to test against"
    assert registered <= set(queries) | set(HELD_OUT_INSTRUCTIONS)


@pytest.mark.parametrize("n", [0, 10, 20])
def test_no_selection_includes_a_held_out_task(n: int) -> None:
    chosen = task_examples(n)
    assert len(chosen) == n and len({e.query for e in chosen}) == n
    for example in (*BASE_EXAMPLES, *chosen):
        assert example.query not in HELD_OUT_INSTRUCTIONS
        assert example.task not in HELD_OUT_INSTRUCTIONS
        text = f"{example.query}\n{example.code}".lower()
        leaked = [
            w for w in HELD_OUT_WORDS if re.search(rf"(?<![a-z]){re.escape(w)}(?![a-z])", text)
        ]
        assert not leaked, f"example {example.query!r} mentions {leaked}"


def test_base_examples_are_generic_not_benchmark_tasks() -> None:
    instructions = {t.instruction for t in TASKS.values()} | set(HELD_OUT_INSTRUCTIONS)
    assert not {e.query for e in BASE_EXAMPLES} & instructions
    assert all(e.task is None for e in BASE_EXAMPLES)


def test_every_example_is_code_the_sandbox_accepts_and_uses_only_the_api() -> None:
    api = {tool.name for tool in CAP_API}
    builtins = set(SAFE_BUILTIN_NAMES)
    for example in (*BASE_EXAMPLES, *TASK_EXAMPLES):
        tree = ast.parse(example.code)
        assert screen_code(example.code).allowed, example.query
        called = {n.func.id for n in ast.walk(tree) if isinstance(n, ast.Call)
                  and isinstance(n.func, ast.Name)}  # fmt: skip
        defined = {n.name for n in ast.walk(tree) if isinstance(n, ast.FunctionDef)}
        assert called <= api | builtins | defined, (example.query, called - api - builtins)
        assert "task_completed()" in example.code


# --- the prompt ------------------------------------------------------------------------
@pytest.fixture(scope="module")
def apple_env() -> Iterator[SimEnvironment]:
    """One place_apple_in_bowl world for the tests that move nothing."""
    task = get_task("place_apple_in_bowl")
    env = sim_environment(task, task.build_scene(episode_rng(task.id, 0, 0)),
                         EpisodeConfig(video=False, perception="ground-truth"))  # fmt: skip
    env.begin_attempt(0)
    yield env
    env.close()


def test_the_prompt_renders_preamble_api_and_examples(apple_env: SimEnvironment) -> None:
    facts = robot_facts(apple_env.robot)
    base = CAP_METHODS["cap"].prompts(MAIN, facts).system()
    full = CAP_METHODS["cap_20"].prompts(MAIN, facts).system()
    for tool in CAP_API:
        assert f"{tool.signature}\n" in base
    assert f"shorter than {facts.max_opening_m:.3f} m" in base
    assert "# put the blue block on the red bowl\npick('blue block')" in base
    assert "# place the apple in the bowl" not in base
    assert "# place the apple in the bowl\npick('apple')" in full
    assert not [h for h in HELD_OUT_INSTRUCTIONS if h in full]
    for prompt in (base, full):
        lower = prompt.lower()
        leaked = [
            w for w in HELD_OUT_WORDS if re.search(rf"(?<![a-z]){re.escape(w)}(?![a-z])", lower)
        ]
        assert not leaked, leaked
    assert "$" not in full.replace("$$", "")


def test_api_tools_and_handlers_have_the_same_names_and_parameters(
    apple_env: SimEnvironment,
) -> None:
    prims = CapPrimitives(apple_env)
    for tool in CAP_API:
        handler = tool.handler(prims)
        assert handler.__name__ == tool.name
        assert list(inspect.signature(handler).parameters) == [p.name for p in tool.params]


# --- ground truth from the simulator -----------------------------------------------------
def test_names_are_unique_and_boxes_match_the_scene() -> None:
    task = get_task("pick_rightmost_can")
    scene = task.build_scene(episode_rng(task.id, 0, 0))
    env = sim_environment(task, scene, EpisodeConfig(video=False, perception="ground-truth"))
    try:
        names = scene_names(env.world)
        assert len({n.name for n in names}) == len(names) == len(scene.objects)
        for n, spec in zip(names, scene.objects, strict=True):
            box = object_box(env.world, n.object_name)
            assert math.hypot(box.center[0] - spec.x, box.center[1] - spec.y) < 2e-3
            assert box.width == pytest.approx(0.066, abs=2e-3)
            assert box.top_z == pytest.approx(0.12, abs=2e-3)
    finally:
        env.close()


@pytest.mark.parametrize("robot", ["panda", "sawyer"])
def test_both_arms_are_told_the_same_facts_about_the_robot_and_the_table(robot: str) -> None:
    zero_shot = first_messages("main", "place_apple_in_bowl", robot=robot).system
    environment = zero_shot.split("ENVIRONMENT:")[1].split("COLLISION AVOIDANCE:")[0]
    facts = robot_facts_of(robot)
    cap = CAP_METHODS["cap"].prompts(MAIN, facts).system()
    preamble = cap.split("Functions:")[0]
    numbers = re.compile(r"-?\d+\.\d+|-?pi\b")
    assert sorted(numbers.findall(preamble)) == sorted(numbers.findall(environment))
    for told in ("right", "away from the robot", "anticlockwise", "clockwise", "open"):
        assert told in preamble and told in environment
    for untold in (facts.workspace.describe(), "reachable", "between consecutive poses",
                   f"{facts.workspace.max_step:.3f}", "workspace"):  # fmt: skip
        assert untold not in cap and untold not in zero_shot, untold


def robot_facts_of(robot: str) -> RobotFacts:
    from trajgen.sim import SceneSpec
    from trajgen.wiring.robots import build_sim_robot

    world, arm = build_sim_robot(robot, SceneSpec(()))
    try:
        return robot_facts(arm)
    finally:
        world.close()


# --- through the real loop ---------------------------------------------------------------
def test_pick_and_place_succeeds_through_the_loop_without_success_detection() -> None:
    reply = code("pick('apple')\nplace('bowl')\ntask_completed()")
    record, llm = run("place_apple_in_bowl", [reply])
    assert record.success_ground_truth is True
    # as the paper ran Code as Policies: the program's task_completed() ends the attempt,
    # nobody judges it (the model is asked once) and the record holds no model verdict
    assert len(llm.calls) == 1 and record.success_model is None
    judgement = record.attempts[0].judgement
    assert judgement is not None and judgement.reply.startswith(NO_DETECTION_LABEL)
    assert judgement.tokens.prompt == judgement.tokens.completion == 0
    assert verdict_lines(record.attempts[0])[0] == "model's verdict: not asked"
    system = llm.calls[0][0].content
    assert system.startswith("You write Python programs") and llm.calls[0][1].content == (
        "# place the apple in the bowl"
    )
    calls = [c.name for c in record.attempts[0].turns[0].blocks[0].calls]
    assert calls == ["pick", "place", "task_completed"]


def test_the_zero_shot_arm_still_judges_its_attempts() -> None:
    assert METHODS["zero_shot"].success_detection
    assert not any(m.success_detection for m in CAP_METHODS.values())


def test_a_bad_object_name_names_the_valid_ones_and_the_model_can_correct() -> None:
    replies = [
        code("pick('red apple')"),
        code("print(get_obj_names())\nx, y, z = get_obj_pos('apple')\nprint(round(z, 2))"),
        code("task_completed()"),
        COMPLETED,
    ]
    record, llm = run("place_apple_in_bowl", replies[:3])
    feedback = llm.calls[1][-1].content
    assert "ValueError" in feedback and "'red apple'" in feedback
    assert "Valid names: 'bowl', 'apple', 'orange', 'bowl rim'" in feedback
    assert "corrections left: 2" in feedback
    second = record.attempts[0].turns[1].blocks[0]
    assert second.error is None and second.output == "['bowl', 'apple', 'orange']\n0.04\n"
    assert "['bowl', 'apple', 'orange']" in llm.calls[2][-1].content
    assert record.success_ground_truth is False, "the apple never moved"


@pytest.mark.parametrize(
    ("snippet", "message"),
    [
        ("move_to([0.1, 0.4])", "move_to takes a list of 3 numbers or 4 numbers"),
        ("place('table')", "Valid names:"),
        ("pick(3)", "pick takes a list of 3 numbers"),
        ("move_to([0.0, 2.0, 0.2])", "pose"),
        ("move_along([])", "non-empty list of waypoints"),
    ],
)
def test_bad_primitive_arguments_are_clear_errors(
    apple_env: SimEnvironment, snippet: str, message: str
) -> None:
    handlers = bind(CAP_API, CapPrimitives(apple_env))
    match = re.fullmatch(r"(\w+)\((.*)\)", snippet)
    assert match is not None
    before = apple_env.robot.ee_pose()
    with pytest.raises(ValueError, match=re.escape(message)):
        handlers[match[1]](ast.literal_eval(match[2]))
    assert apple_env.robot.ee_pose() == before, "a refused call moves nothing"


def test_a_too_wide_object_says_to_pick_a_part(apple_env: SimEnvironment) -> None:
    prims = CapPrimitives(apple_env)
    with pytest.raises(ValueError, match="wider than the gripper opens"):
        prims.pick("bowl")
    assert prims.get_obj_parts("bowl") == ["bowl rim"]
    assert prims.get_obj_parts("apple") == []


# --- the task examples solve their own tasks (slow tier) ------------------------------------
_EXAMPLE_TASKS = [t.id for t in TASKS.values() if t.instruction in {e.query for e in TASK_EXAMPLES}]


@pytest.mark.slow
@pytest.mark.parametrize("task_id", _EXAMPLE_TASKS)
def test_a_task_example_solves_its_own_task(task_id: str) -> None:
    task = get_task(task_id)
    example = next(e for e in TASK_EXAMPLES if e.query == task.instruction)
    record, _ = run(task_id, [code(example.code)])
    errors = [b.error for t in record.attempts[0].turns for b in t.blocks if b.error]
    assert not errors
    assert record.success_ground_truth is True, record.attempts[0].ground_truth
