"""The paper's experiments by name, and task selection for ad-hoc sweeps.

A preset names its tasks by the paper's instructions (its appendix), not by our ids,
so a task is found whatever id it is registered under; an instruction no registered
task carries is reported as missing, and a method that is not registered (e.g. the
Code-as-Policies baseline before it lands) is reported as missing with its variants.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

from trajgen.agent.config import JUDGE_MODES, VISION_MODES
from trajgen.bench.experiment import Experiment, Variant, unique
from trajgen.prompts import ABLATIONS, GRIPPER_BINARY, OUTPUT_NUMBERS
from trajgen.tasks import TASKS, get_task, tasks_with_tag
from trajgen.tasks.paper import ABLATION_TASKS, ALL_TASKS, OUTPUT_TASKS, UNSEEN_TASKS
from trajgen.wiring import METHODS

__all__ = [
    "ALL_TASKS",
    "BENCH_PRESETS",
    "BenchPreset",
    "build_experiment",
    "get_preset",
    "resolve_instructions",
    "select_tasks",
]

DEFAULT_LLM_COMPARISON: tuple[str, ...] = (
    "openai:gpt-4o",
    "anthropic:claude-sonnet-4-5",
    "gemini:gemini-2.5-pro",
)
"""Backends compared when none are given (the paper's five models are retired)."""

CAP_METHODS = ("cap", "cap_10", "cap_20")
"""The CaP-style baseline with 0, 10 and 20 extra in-context examples."""


VariantsFn = Callable[[Sequence[str]], tuple[Variant, ...]]


@dataclass(frozen=True)
class BenchPreset:
    """A named experiment of the paper.

    tasks: the paper's instructions. trials: per task and variant (the paper: 5).
    variants: the chosen backends -> the experiment's variants. default_llms: used
    when no backend is given. paper: what the paper reports, for comparison.
    """

    name: str
    description: str
    tasks: tuple[str, ...]
    variants: VariantsFn
    trials: int = 5
    default_llms: tuple[str, ...] = ("reference",)
    paper: str = ""


def _each(llms: Sequence[str], **fields: object) -> tuple[Variant, ...]:
    return tuple(Variant(llm=llm, **fields) for llm in llms)  # type: ignore[arg-type]


def _full(llms: Sequence[str]) -> tuple[Variant, ...]:
    return _each(llms)


def _ablations(llms: Sequence[str]) -> tuple[Variant, ...]:
    return tuple(
        Variant(llm=llm, prompt_variant=name, label=name)
        for llm in llms
        for name in ("main", *ABLATIONS)
    )


def _output_modes(llms: Sequence[str]) -> tuple[Variant, ...]:
    return tuple(
        Variant(llm=llm, prompt_variant=name, label=name)
        for llm in llms
        for name in ("main", OUTPUT_NUMBERS.name)
    )


def _gripper_modes(llms: Sequence[str]) -> tuple[Variant, ...]:
    return tuple(
        Variant(llm=llm, prompt_variant=name, label=name)
        for llm in llms
        for name in ("main", GRIPPER_BINARY.name)
    )


def _replanning(llms: Sequence[str]) -> tuple[Variant, ...]:
    return tuple(
        Variant(llm=llm, replanning=on, label="replanning on" if on else "replanning off")
        for llm in llms
        for on in (True, False)
    )


def _cap_seen(llms: Sequence[str]) -> tuple[Variant, ...]:
    return tuple(
        v
        for llm in llms
        for v in (
            Variant(llm=llm, perception="ground-truth", label="zero-shot"),
            Variant(llm=llm, method="cap", perception="ground-truth", label="CaP"),
        )
    )


def _cap_unseen(llms: Sequence[str]) -> tuple[Variant, ...]:
    return tuple(
        v
        for llm in llms
        for v in (
            Variant(llm=llm, perception="ground-truth", label="zero-shot"),
            *(
                Variant(llm=llm, method=m, perception="ground-truth", label=f"CaP ({n})")
                for m, n in zip(CAP_METHODS, (0, 10, 20), strict=True)
            ),
        )
    )


def _vision_planning(llms: Sequence[str]) -> tuple[Variant, ...]:
    return tuple(
        Variant(llm=llm, vision=mode, label=f"vision {mode}")
        for llm in llms
        for mode in VISION_MODES
    )


def _vision_judging(llms: Sequence[str]) -> tuple[Variant, ...]:
    return tuple(
        Variant(llm=llm, judge=mode, label=f"judge {mode}") for llm in llms for mode in JUDGE_MODES
    )


BENCH_PRESETS: dict[str, BenchPreset] = {
    p.name: p
    for p in (
        BenchPreset(
            "full",
            "the full prompt over all 30 tasks",
            ALL_TASKS,
            _full,
            paper="per-task rates in its task figure",
        ),
        BenchPreset(
            "prompt-ablations",
            "the full prompt and each of its 12 ablation columns on the 5 ablation tasks",
            ABLATION_TASKS,
            _ablations,
            paper="step-by-step parts matter most; the whole collision section less than "
            "the 'clear objects and the tabletop' phrase",
        ),
        BenchPreset(
            "output-modes",
            "poses from code vs poses as numbers between <trajectory> tags, on 7 tasks",
            OUTPUT_TASKS,
            _output_modes,
            paper="drawing tasks 60% (code) vs 10% (numbers); code executable 100%",
        ),
        BenchPreset(
            "gripper-modes",
            "open_gripper()/close_gripper() vs a binary fifth pose value, on 7 tasks",
            OUTPUT_TASKS,
            _gripper_modes,
            paper="functions better; the binary value led to hard-coded gripper states",
        ),
        BenchPreset(
            "llm-comparison",
            "the full prompt with each given backend on the 5 ablation tasks",
            ABLATION_TASKS,
            _full,
            default_llms=DEFAULT_LLM_COMPARISON,
            paper="executable: GPT-4 100%, Claude 3 Opus 100%, Gemini 1.0 Pro 88%, "
            "Claude 2 68%, Llama 2 70B 36%",
        ),
        BenchPreset(
            "replanning",
            "failure detection and re-planning on (3 attempts) vs off (1), all 30 tasks",
            ALL_TASKS,
            _replanning,
            paper="a small overall gain; pick up the bowl 0% -> 20%",
        ),
        BenchPreset(
            "cap-seen",
            "Code-as-Policies-style baseline vs zero-shot, both with ground-truth perception, "
            "30 tasks",
            ALL_TASKS,
            _cap_seen,
            paper="22.0% (CaP) vs 57.3% (zero-shot)",
        ),
        BenchPreset(
            "cap-unseen",
            "the 10 held-out tasks: CaP-style with 0, 10 or 20 extra examples vs zero-shot, "
            "both with ground-truth perception",
            UNSEEN_TASKS,
            _cap_unseen,
            paper="best CaP 34.0% vs zero-shot 46.0%",
        ),
        BenchPreset(
            "vision-planning",
            "camera images for planning: none (numbers only) vs the top-down image at the "
            "start vs an image with boxes drawn at every detection, on the 5 ablation tasks",
            ABLATION_TASKS,
            _vision_planning,
            paper="not in the paper (numbers only, as vision none)",
        ),
        BenchPreset(
            "vision-judging",
            "success detection from the track table vs from time-stamped camera frames vs "
            "both, all 30 tasks",
            ALL_TASKS,
            _vision_judging,
            paper="not in the paper (the track table only, as judge tracks)",
        ),
    )
}


def get_preset(name: str) -> BenchPreset:
    """The preset called name; KeyError naming the valid ones."""
    try:
        return BENCH_PRESETS[name]
    except KeyError:
        raise KeyError(
            f"unknown preset {name!r}; valid presets: {', '.join(BENCH_PRESETS)}"
        ) from None


def _normal(text: str) -> str:
    return " ".join(text.lower().split())


def resolve_instructions(instructions: Sequence[str]) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """(registered task ids, instructions no registered task carries), in the given order."""
    by_instruction = {_normal(t.instruction): t.id for t in TASKS.values()}
    found: list[str] = []
    missing: list[str] = []
    for text in instructions:
        task_id = by_instruction.get(_normal(text))
        (found if task_id else missing).append(task_id or text)
    return unique(found), unique(missing)


def select_tasks(selection: str) -> tuple[str, ...]:
    """Task ids for "all", "tag:<tag>" or comma-separated ids; KeyError naming valid ones."""
    text = selection.strip()
    if text == "all":
        return tuple(TASKS)
    if text.startswith("tag:"):
        tag = text[4:]
        chosen = tuple(t.id for t in tasks_with_tag(tag))
        if not chosen:
            tags = sorted({g for t in TASKS.values() for g in t.tags})
            raise KeyError(f"no task has tag {tag!r}; tags: {', '.join(tags)}")
        return chosen
    ids = [part.strip() for part in text.split(",") if part.strip()]
    if not ids:
        raise KeyError("no tasks given; write all, tag:<tag> or comma-separated task ids")
    return unique([get_task(i).id for i in ids])


def build_experiment(
    preset: str,
    *,
    llms: Sequence[str] = (),
    trials: int | None = None,
    seed: int = 0,
    name: str | None = None,
    video: str = "none",
    tasks: Sequence[str] | None = None,
) -> Experiment:
    """The experiment of a preset with the given backends (default: the preset's).

    tasks: registered task ids to keep (a subset of the preset's); the rest of the
    preset's tasks then count as deselected, not missing.
    """
    p = get_preset(preset)
    found, missing = resolve_instructions(p.tasks)
    if tasks is not None:
        keep = set(tasks)
        unknown = sorted(keep - set(found))
        if unknown:
            raise KeyError(
                f"tasks {', '.join(unknown)} are not in preset {preset!r}; "
                f"its registered tasks: {', '.join(found)}"
            )
        found = tuple(t for t in found if t in keep)
        missing = ()
    variants = p.variants(tuple(llms) or p.default_llms)
    missing_methods = unique([v.method for v in variants if v.method not in METHODS])
    return Experiment(
        name=name or preset,
        task_ids=found,
        trials=p.trials if trials is None else trials,
        variants=variants,
        seed=seed,
        missing_tasks=missing,
        missing_methods=missing_methods,
        description=p.description,
        video=video,
    )
