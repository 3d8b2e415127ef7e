"""Presets reproduce the paper's experiments and name what is not implemented."""

from __future__ import annotations

import importlib.util

import pytest

from trajgen.bench import BENCH_PRESETS, build_experiment, get_preset, select_tasks
from trajgen.bench.presets import ALL_TASKS, PAPER_FIGURES, paper_robot, resolve_instructions
from trajgen.prompts import ABLATIONS
from trajgen.tasks import TASKS, tasks_with_tag
from trajgen.wiring.methods import METHODS


@pytest.mark.parametrize("name", list(BENCH_PRESETS))
def test_no_task_or_method_is_dropped_silently(name: str) -> None:
    preset = get_preset(name)
    exp = build_experiment(name)
    assert len(exp.task_ids) + len(exp.missing_tasks) == len(preset.tasks)
    registered = {t.instruction for t in TASKS.values()}
    assert set(exp.missing_tasks) == set(preset.tasks) - registered
    assert all(m not in METHODS for m in exp.missing_methods)
    assert {v.method for v in exp.variants} - set(METHODS) == set(exp.missing_methods)
    assert exp.trials == 5


def test_full_prompt_covers_all_thirty_paper_tasks() -> None:
    assert len(set(ALL_TASKS)) == 30
    found, missing = resolve_instructions(ALL_TASKS)
    assert set(found) == set(TASKS), "a registered task's instruction is not the paper's"
    assert len(found) + len(missing) == 30


def test_ablation_preset_has_the_main_prompt_and_all_twelve_columns() -> None:
    exp = build_experiment("prompt-ablations", llms=["ollama:llama3.1"])
    assert [v.prompt_variant for v in exp.variants] == ["main", *ABLATIONS]
    assert len(get_preset("prompt-ablations").tasks) == 5


def test_llm_comparison_has_one_variant_per_backend() -> None:
    exp = build_experiment("llm-comparison", llms=["openai:gpt-4o", "ollama:llama3.1"])
    assert [v.llm for v in exp.variants] == ["openai:gpt-4o", "ollama:llama3.1"]


def test_cap_presets_run_both_arms_on_ground_truth_perception() -> None:
    seen = build_experiment("cap-seen")
    assert {(v.method, v.perception) for v in seen.variants} == {
        ("zero_shot", "ground-truth"), ("cap", "ground-truth"),
    }  # fmt: skip
    unseen = build_experiment("cap-unseen")
    assert [v.method for v in unseen.variants] == ["zero_shot", "cap", "cap_10", "cap_20"]
    assert {v.perception for v in unseen.variants} == {"ground-truth"}
    assert len(get_preset("cap-unseen").tasks) == 10


def test_replanning_preset_compares_on_and_off() -> None:
    exp = build_experiment("replanning")
    assert [v.max_attempts for v in exp.variants] == [3, 1]


def test_task_subset_of_a_preset() -> None:
    exp = build_experiment("full", tasks=["push_can_right"], trials=2)
    assert exp.task_ids == ("push_can_right",) and exp.trials == 2
    with pytest.raises(KeyError, match="not in preset"):
        build_experiment("prompt-ablations", tasks=["push_can_right"])


def test_unknown_preset_names_the_valid_ones() -> None:
    with pytest.raises(KeyError, match="cap-unseen"):
        get_preset("nope")


def test_select_tasks() -> None:
    assert select_tasks("all") == tuple(TASKS)
    assert select_tasks("tag:push") == tuple(t.id for t in tasks_with_tag("push"))
    assert select_tasks("push_can_right, pick_up_bowl,push_can_right") == (
        "push_can_right", "pick_up_bowl",
    )  # fmt: skip
    with pytest.raises(KeyError, match="valid tasks"):
        select_tasks("no_such_task")
    with pytest.raises(KeyError, match="tags:"):
        select_tasks("tag:no-such-tag")


# --- the paper's protocol: first try, its loop and table, its arm ---------------------------


@pytest.mark.parametrize("name", list(BENCH_PRESETS))
def test_every_preset_runs_the_paper_protocol_first_try(name: str) -> None:
    exp = build_experiment(name, llms=["ollama:llama3.1"])
    for v in exp.variants:
        assert (v.loop, v.track, v.between_attempts) == ("paper", "paper", "arm-home")
        assert v.robot == paper_robot()
        on = v.label == "replanning on"
        assert v.max_attempts == (3 if on else 1), (name, v.name)
    assert any(v.label == "replanning on" for v in exp.variants) == (
        name in ("replanning", "paper")
    )


def test_attempts_override_a_first_try_preset_and_the_notes_say_so() -> None:
    exp = build_experiment("full", attempts=3)
    assert {v.max_attempts for v in exp.variants} == {3}
    assert any("--attempts 3" in n and "first-try" in n for n in exp.notes)
    assert not [n for n in build_experiment("full", attempts=1).notes if "--attempts" in n]
    on, off = build_experiment("replanning", attempts=5).variants
    assert (on.max_attempts, off.max_attempts) == (5, 1)


@pytest.mark.parametrize(
    ("preset", "attempts", "why"),
    [
        ("replanning", 1, "both arms the same: give 2 or more"),
        ("cap-seen", 3, "without success detection or re-planning; --attempts can only be 1"),
        ("cap-unseen", 2, "can only be 1"),
        ("paper", 1, "sets each figure's attempts"),
        ("full", 0, "1 or more"),
    ],
)
def test_contradicting_attempts_are_refused_saying_why(
    preset: str, attempts: int, why: str
) -> None:
    with pytest.raises(ValueError, match=why):
        build_experiment(preset, attempts=attempts)


def test_presets_run_on_the_sawyer_where_its_model_is_installed_else_the_panda(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    installed = importlib.util.find_spec("robosuite") is not None
    assert paper_robot() == ("sawyer" if installed else "panda")
    real = importlib.util.find_spec

    def without_robosuite(name: str, *args: object) -> object:
        return None if name == "robosuite" else real(name, *args)  # type: ignore[arg-type]

    monkeypatch.setattr(importlib.util, "find_spec", without_robosuite)
    assert paper_robot() == "panda"
    assert {v.robot for v in build_experiment("full").variants} == {"panda"}
    assert {v.robot for v in build_experiment("full", robot="sawyer").variants} == {"sawyer"}
    assert not any("sawyer" in n for n in build_experiment("full").notes)
    on_sawyer = build_experiment("full", robot="sawyer").notes
    assert any("push_left_bottle_to_orange" in n for n in on_sawyer)


def test_the_paper_preset_runs_each_shared_episode_once() -> None:
    paper = build_experiment("paper", llms=["openai:gpt-4o", "ollama:llama3.1"])
    episodes = paper.episodes()
    keys = [(e.variant.name, e.task_id, e.trial) for e in episodes]
    assert len(set(keys)) == len(keys)
    wanted: set[tuple[str, str, int]] = set()
    read = 0
    for figure in PAPER_FIGURES:
        llms = (
            ["openai:gpt-4o", "ollama:llama3.1"]
            if figure == "llm-comparison"
            else ["openai:gpt-4o"]
        )
        exp = build_experiment(figure, llms=llms)
        own = {(e.variant.name, e.task_id, e.trial) for e in exp.episodes()}
        read += len(own)
        wanted |= own
        (fig,) = [f for f in paper.figures if f.name == figure]
        assert set(fig.variants) == {v.name for v in exp.variants}
        assert fig.task_ids == exp.task_ids
    assert set(keys) == wanted
    assert len(keys) < read
    # the main prompt's first tries serve the task, ablation, output, gripper and LLM
    # figures and are the re-planning figure's "off" arm
    full_main = build_experiment("full", llms=["openai:gpt-4o"]).variants[0].name
    assert [f.name for f in paper.figures if full_main in f.variants] == [
        "full", "prompt-ablations", "output-modes", "gripper-modes", "llm-comparison",
        "replanning",
    ]  # fmt: skip
