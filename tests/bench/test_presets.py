"""Presets reproduce the paper's experiments and name what is not implemented."""

from __future__ import annotations

import pytest

from trajgen.bench import BENCH_PRESETS, build_experiment, get_preset, select_tasks
from trajgen.bench.presets import ALL_TASKS, resolve_instructions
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
