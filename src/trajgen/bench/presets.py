"""The paper's experiments by name, and task selection for ad-hoc sweeps.

A preset names its tasks by the paper's instructions (its appendix), not by our ids,
so a task is found whatever id it is registered under; an instruction no registered
task carries is reported as missing, and a method that is not registered (e.g. the
Code-as-Policies baseline before it lands) is reported as missing with its variants.

Every preset runs the paper's protocol (bench.experiment.paper_protocol: the authors'
loop, their judge's table, the arm sent home between attempts) on the paper's arm
where it can be simulated here (paper_robot), with the paper's attempts: one (first
try), except `replanning`, which compares re-planning on with off. `--attempts N`
overrides them where that keeps the experiment what it is (attempts_override says
which). Preset `paper` is every figure's experiment in one sweep: an episode two
figures share (same variant, task, trial and seed) runs once.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from typing import Any, Literal

from trajgen.agent.config import JUDGE_MODES, VISION_MODES
from trajgen.bench.experiment import (
    DEFAULT_ATTEMPTS,
    Experiment,
    Figure,
    Variant,
    paper_protocol,
    unique,
)
from trajgen.errors import InvalidValueError, UnknownNameError
from trajgen.prompts import ABLATIONS, GRIPPER_BINARY, OUTPUT_NUMBERS
from trajgen.robots import ROBOTS
from trajgen.sim.assets import AssetError, sawyer_xml
from trajgen.tasks import TASKS, get_task, tasks_with_tag
from trajgen.tasks.paper import ABLATION_TASKS, ALL_TASKS, OUTPUT_TASKS, UNSEEN_TASKS
from trajgen.wiring import METHODS

__all__ = [
    "ALL_TASKS",
    "BENCH_PRESETS",
    "PAPER_FIGURES",
    "BenchPreset",
    "apply_attempts",
    "build_experiment",
    "get_preset",
    "paper_robot",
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

AttemptsRule = Literal["override", "on-off", "first-try"]
"""What --attempts N may do to a preset. override: every variant gets N (the paper's
experiment is first-try; N > 1 turns re-planning on, and the notes say so). on-off: the
preset compares re-planning on with off; N (>= 2) is the "on" arm's. first-try: the
paper ran it without re-planning (the CaP comparison); only N = 1."""


@dataclass(frozen=True)
class BenchPreset:
    """A named experiment of the paper.

    tasks: the paper's instructions. trials: per task and variant (the paper: 5).
    variants: the chosen backends -> the experiment's variants (built first-try unless
    the preset is about re-planning). default_llms: used when no backend is given.
    paper: what the paper reports, for comparison. attempts: the rule for --attempts.
    figures: for a combined preset, the presets it runs together (tasks and variants
    then come from them).
    """

    name: str
    description: str
    tasks: tuple[str, ...]
    variants: VariantsFn
    trials: int = 5
    default_llms: tuple[str, ...] = ("reference",)
    paper: str = ""
    attempts: AttemptsRule = "override"
    figures: tuple[str, ...] = ()


def _first_try(llm: str, **fields: Any) -> Variant:
    """A variant of the paper's protocol, one attempt."""
    return paper_protocol(Variant(llm=llm, replanning=False, attempts=1, **fields))


def _full(llms: Sequence[str]) -> tuple[Variant, ...]:
    return tuple(_first_try(llm) for llm in llms)


def _ablations(llms: Sequence[str]) -> tuple[Variant, ...]:
    return tuple(
        _first_try(llm, prompt_variant=name, label=name)
        for llm in llms
        for name in ("main", *ABLATIONS)
    )


def _output_modes(llms: Sequence[str]) -> tuple[Variant, ...]:
    return tuple(
        _first_try(llm, prompt_variant=name, label=name)
        for llm in llms
        for name in ("main", OUTPUT_NUMBERS.name)
    )


def _gripper_modes(llms: Sequence[str]) -> tuple[Variant, ...]:
    return tuple(
        _first_try(llm, prompt_variant=name, label=name)
        for llm in llms
        for name in ("main", GRIPPER_BINARY.name)
    )


def _replanning(llms: Sequence[str]) -> tuple[Variant, ...]:
    return tuple(
        v
        for llm in llms
        for v in (
            paper_protocol(Variant(llm=llm, attempts=DEFAULT_ATTEMPTS, label="replanning on")),
            _first_try(llm, label="replanning off"),
        )
    )


def _cap_seen(llms: Sequence[str]) -> tuple[Variant, ...]:
    return tuple(
        v
        for llm in llms
        for v in (
            _first_try(llm, perception="ground-truth", label="zero-shot"),
            _first_try(llm, method="cap", perception="ground-truth", label="CaP"),
        )
    )


def _cap_unseen(llms: Sequence[str]) -> tuple[Variant, ...]:
    return tuple(
        v
        for llm in llms
        for v in (
            _first_try(llm, perception="ground-truth", label="zero-shot"),
            *(
                _first_try(llm, method=m, perception="ground-truth", label=f"CaP ({n})")
                for m, n in zip(CAP_METHODS, (0, 10, 20), strict=True)
            ),
        )
    )


def _vision_planning(llms: Sequence[str]) -> tuple[Variant, ...]:
    return tuple(
        _first_try(llm, vision=mode, label=f"vision {mode}")
        for llm in llms
        for mode in VISION_MODES
    )


def _vision_judging(llms: Sequence[str]) -> tuple[Variant, ...]:
    return tuple(
        _first_try(llm, judge=mode, label=f"judge {mode}") for llm in llms for mode in JUDGE_MODES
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
            attempts="on-off",
        ),
        BenchPreset(
            "cap-seen",
            "Code-as-Policies-style baseline vs zero-shot, both with ground-truth perception, "
            "30 tasks",
            ALL_TASKS,
            _cap_seen,
            paper="22.0% (CaP) vs 57.3% (zero-shot)",
            attempts="first-try",
        ),
        BenchPreset(
            "cap-unseen",
            "the 10 held-out tasks: CaP-style with 0, 10 or 20 extra examples vs zero-shot, "
            "both with ground-truth perception",
            UNSEEN_TASKS,
            _cap_unseen,
            paper="best CaP 34.0% vs zero-shot 46.0%",
            attempts="first-try",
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
        BenchPreset(
            "paper",
            "every figure's experiment of the paper in one resumable sweep (episodes that "
            "figures share run once)",
            ALL_TASKS,
            _full,
            paper="each figure's result (see the other presets)",
            attempts="first-try",
            figures=(
                "full",
                "prompt-ablations",
                "output-modes",
                "gripper-modes",
                "llm-comparison",
                "replanning",
                "cap-seen",
                "cap-unseen",
            ),
        ),
    )
}

PAPER_FIGURES = BENCH_PRESETS["paper"].figures
"""The presets preset "paper" runs together (the failure-mode figure reads "full")."""


def paper_robot() -> str:
    """The robot the presets run on: the paper's Sawyer with a Robotiq 2F-85 where its
    model files are installed, else the Panda."""
    try:
        sawyer_xml()
    except AssetError:
        return "panda"
    return "sawyer"


def get_preset(name: str) -> BenchPreset:
    """The preset called name; KeyError naming the valid ones."""
    try:
        return BENCH_PRESETS[name]
    except KeyError:
        raise UnknownNameError(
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
            raise UnknownNameError(f"no task has tag {tag!r}; tags: {', '.join(tags)}")
        return chosen
    ids = [part.strip() for part in text.split(",") if part.strip()]
    if not ids:
        raise UnknownNameError("no tasks given; write all, tag:<tag> or comma-separated task ids")
    return unique([get_task(i).id for i in ids])


def apply_attempts(preset: BenchPreset, variants: Sequence[Variant], attempts: int) -> tuple[
    tuple[Variant, ...], str
]:  # fmt: skip
    """variants with --attempts N applied by the preset's rule, and the note that says so;
    ValueError (saying why, naming what is valid) where N contradicts the preset."""
    if attempts < 1:
        raise InvalidValueError(f"--attempts must be 1 or more (1 = first try); got {attempts}")
    if preset.figures:
        raise InvalidValueError(
            f"preset {preset.name!r} sets each figure's attempts (1, first try; the "
            f"replanning figure {DEFAULT_ATTEMPTS} vs 1); leave --attempts out, or run one "
            f"figure's preset ({', '.join(preset.figures)}) with it"
        )
    if preset.attempts == "first-try":
        if attempts != 1:
            raise InvalidValueError(
                f"preset {preset.name!r} compares first tries: the paper ran Code as Policies "
                "without success detection or re-planning; --attempts can only be 1 here "
                "(or leave it out)"
            )
        return tuple(variants), ""
    if preset.attempts == "on-off":
        if attempts == 1:
            raise InvalidValueError(
                f"preset {preset.name!r} compares re-planning on ({DEFAULT_ATTEMPTS} attempts) "
                "with off (1); --attempts 1 would make both arms the same: give 2 or more "
                "(the 'on' arm's attempts) or leave it out"
            )
        changed = tuple(replace(v, attempts=attempts) if v.replanning else v for v in variants)
        return changed, (
            f"--attempts {attempts}: the re-planning arm allows {attempts} attempts "
            f"(the preset's: {DEFAULT_ATTEMPTS})"
        )
    changed = tuple(replace(v, replanning=attempts > 1, attempts=attempts) for v in variants)
    if attempts == 1:
        return changed, ""
    return changed, (
        f"--attempts {attempts}: every variant allows {attempts} attempts (re-planning on); "
        "the paper's result for this preset is first-try (1 attempt)"
    )


def _arm_notes(robot: str, task_ids: Sequence[str]) -> list[str]:
    """What a reader must know about the arm: tasks whose scripted reference does not
    succeed on it (measured by benchmarks/arm_references.py), so no harness check."""
    entry = ROBOTS.get(robot)
    weak = [t for t in task_ids if entry is not None and t in entry.unsupported_tasks]
    if not weak:
        return []
    return [
        f"on the {robot}, the scripted reference does not succeed on {', '.join(weak)} "
        f"(trajgen.robots.ROBOTS[{robot!r}].unsupported_tasks says why)"
    ]


def _selected(p: BenchPreset, tasks: Sequence[str] | None) -> tuple[
    tuple[str, ...], tuple[str, ...]
]:  # fmt: skip
    found, missing = resolve_instructions(p.tasks)
    if tasks is None:
        return found, missing
    keep = set(tasks)
    unknown = sorted(keep - set(found))
    if unknown:
        raise UnknownNameError(
            f"tasks {', '.join(unknown)} are not in preset {p.name!r}; "
            f"its registered tasks: {', '.join(found)}"
        )
    return tuple(t for t in found if t in keep), ()


def build_experiment(
    preset: str,
    *,
    llms: Sequence[str] = (),
    trials: int | None = None,
    seed: int = 0,
    name: str | None = None,
    video: str = "none",
    tasks: Sequence[str] | None = None,
    attempts: int | None = None,
    robot: str | None = None,
) -> Experiment:
    """The experiment of a preset with the given backends (default: the preset's).

    tasks: registered task ids to keep (a subset of the preset's); the rest of the
    preset's tasks then count as deselected, not missing. attempts: --attempts N, applied
    by the preset's rule (apply_attempts; None keeps the preset's). robot: the catalogue
    robot every variant runs on (None: paper_robot()).
    """
    p = get_preset(preset)
    if p.figures:
        if attempts is not None:
            apply_attempts(p, (), attempts)
        return _combined(
            p, llms=llms, trials=trials, seed=seed, name=name, video=video, tasks=tasks, robot=robot
        )
    found, missing = _selected(p, tasks)
    variants = p.variants(tuple(llms) or p.default_llms)
    notes: list[str] = []
    if attempts is not None:
        variants, note = apply_attempts(p, variants, attempts)
        notes += [note] if note else []
    arm = robot or paper_robot()
    variants = tuple(replace(v, robot=arm) for v in variants)
    notes += _arm_notes(arm, found)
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
        notes=tuple(notes),
    )


def _combined(
    p: BenchPreset,
    *,
    llms: Sequence[str],
    trials: int | None,
    seed: int,
    name: str | None,
    video: str,
    tasks: Sequence[str] | None,
    robot: str | None,
) -> Experiment:
    """Preset p's figures as one experiment: each figure's variants on its own tasks, an
    identical variant (same name) kept once with the union of its figures' tasks. The
    first backend runs every figure; llm-comparison compares all those given."""
    given = tuple(llms)
    keep = None if tasks is None else set(tasks)
    variants: dict[str, Variant] = {}
    tasks_of: dict[str, list[str]] = {}
    figures: list[Figure] = []
    missing: list[str] = []
    notes: list[str] = []
    for figure in p.figures:
        fp = get_preset(figure)
        chosen = (given if figure == "llm-comparison" else given[:1]) or ("reference",)
        exp = build_experiment(figure, llms=chosen, trials=trials, seed=seed, robot=robot)
        ids = tuple(t for t in exp.task_ids if keep is None or t in keep)
        missing += exp.missing_tasks
        notes += [n for n in exp.notes if n not in notes]
        for v in exp.variants:
            variants.setdefault(v.name, v)
            tasks_of.setdefault(v.name, [])
            tasks_of[v.name] += [t for t in ids if t not in tasks_of[v.name]]
        figures.append(Figure(figure, tuple(v.name for v in exp.variants), ids, fp.paper))
    if keep is not None:
        unknown = sorted(keep - {t for ts in tasks_of.values() for t in ts})
        if unknown:
            raise UnknownNameError(f"tasks {', '.join(unknown)} are not in preset {p.name!r}")
    order, _ = resolve_instructions(ALL_TASKS)
    every = {t for ts in tasks_of.values() for t in ts}
    kept = tuple(v for v in variants.values() if tasks_of[v.name])
    missing_methods = unique([v.method for v in kept if v.method not in METHODS])
    return Experiment(
        name=name or p.name,
        task_ids=tuple(t for t in order if t in every),
        trials=p.trials if trials is None else trials,
        variants=kept,
        seed=seed,
        missing_tasks=() if keep is not None else unique(missing),
        missing_methods=missing_methods,
        description=p.description,
        video=video,
        tasks_of=tuple((v.name, tuple(tasks_of[v.name])) for v in kept),
        figures=tuple(figures),
        notes=tuple(notes),
    )
