"""What the `trajgen bench` command does, apart from parsing its options."""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

import typer
from rich.console import Console
from rich.table import Table

from trajgen.agent.spec import EpisodeSpec
from trajgen.bench.estimates import EpisodeFigures
from trajgen.bench.executors import EXECUTORS
from trajgen.bench.experiment import (
    EPISODE_FIELDS,
    VARIANT_FIELDS,
    Experiment,
    Variant,
    with_settings,
)
from trajgen.bench.memory import check_memory
from trajgen.bench.plan import show_plan
from trajgen.bench.presets import BENCH_PRESETS, build_experiment, select_tasks
from trajgen.bench.progress import RichProgress, print_summary
from trajgen.bench.runner import RunSettings
from trajgen.bench.store import artifacts_dir, read_rows
from trajgen.bench.sweep import default_workers, run_experiment
from trajgen.errors import InvalidValueError, UsageError
from trajgen.exitcodes import EXIT_HARNESS_ERROR, EXIT_INTERRUPTED, EXIT_MODEL_FAILED, EXIT_RAN
from trajgen.llm import LLMConfigError, choose_default_llm, parse_spec
from trajgen.llm.providers import model_image_support
from trajgen.perception.detectors import DetectorSetupError, make_segmenter
from trajgen.robots.catalog import ROBOTS
from trajgen.tasks import TASKS
from trajgen.wiring import RobotSetupError, check_robot, show_retries, spec_kind

__all__ = ["BENCH_VIDEO", "RUN_FIELDS", "bench_command", "make_experiment", "run_settings"]

DEFAULT_TRIALS = 5


def _split(values: Sequence[str]) -> list[str]:
    return [p.strip() for v in values for p in v.split(",") if p.strip()]


RUN_FIELDS = (
    "base_url", "cache", "cache_mode", "timeout_s", "max_concurrent", "requests_per_minute",
    "tokens_per_minute", "max_retries", "detector", "weights", "robot_host",
)  # fmt: skip
"""The spec fields every episode of a run shares (RunSettings), set once for the run."""
BENCH_VIDEO = "failures"
"""bench's video policy unless --video is given: every episode recorded, a success's
video dropped (the spec's own default, all, keeps every video)."""


def _refuse_what_presets_set(preset: str, fields: Mapping[str, Any]) -> None:
    """ValueError naming the options a preset sets itself, when any of them is given."""

    def flags(*names: str) -> list[str]:
        return [f"--{n.replace('_', '-')}" for n in names if n in fields]

    if images := flags("vision", "judge"):
        raise InvalidValueError(
            f"preset {preset!r} sets its own image settings; {', '.join(images)} are for runs "
            "without a preset (see the vision-planning and vision-judging presets)"
        )
    if flags("perception"):
        raise InvalidValueError(
            f"preset {preset!r} sets its own perception; --perception is for runs without a preset"
        )
    if given := flags("prompt_variant", "method"):
        raise InvalidValueError(
            f"preset {preset!r} sets its own prompt variants and methods; {', '.join(given)} "
            f"{'is' if len(given) == 1 else 'are'} for runs without a preset"
        )
    if given := flags("loop", "track", "between_attempts"):
        raise InvalidValueError(
            f"preset {preset!r} runs the paper's protocol (loop paper, track paper, between "
            f"attempts arm-home); {', '.join(given)} {'is' if len(given) == 1 else 'are'} for "
            "runs without a preset"
        )


def make_experiment(
    fields: Mapping[str, Any],
    *,
    tasks: str,
    trials: int | None,
    llms: Sequence[str],
    preset: str | None,
    experiment: str | None,
) -> Experiment:
    """The experiment the options describe: a preset (its protocol, attempts and robot
    unless --max-attempts / --robot override them), or tasks x trials x llms (attempts
    default 1, robot panda, the spec's defaults for the rest). fields: the EpisodeSpec
    fields given; those that are neither a variant's own, each episode's nor the run's
    become every variant's settings. ValueError / KeyError say what contradicts what and
    name the valid values."""
    specs = _split(llms)
    attempts = fields.get("max_attempts")
    seed, video = fields.get("seed", 0), fields.get("video", BENCH_VIDEO)
    settings = tuple(
        (k, v) for k, v in fields.items()
        if k not in VARIANT_FIELDS and k not in EPISODE_FIELDS and k not in RUN_FIELDS
    )  # fmt: skip
    if attempts is not None and attempts < 1:
        raise InvalidValueError(
            f"--attempts must be 1 or more (1 = first try, no re-planning); got {attempts}"
        )
    if preset is not None:
        _refuse_what_presets_set(preset, fields)
        subset = None if tasks == "all" else select_tasks(tasks)
        exp = build_experiment(
            preset, llms=specs, trials=trials, seed=seed, name=experiment, video=video,
            tasks=subset, attempts=attempts, robot=fields.get("robot"),
        )  # fmt: skip
        return with_settings(exp, settings)
    n = 1 if attempts is None else attempts
    own = {k: fields[k] for k in VARIANT_FIELDS if k in fields and k not in ("llm", "max_attempts")}
    variants = tuple(
        Variant(llm=s, replanning=n > 1, attempts=n, settings=settings, **own)
        for s in specs or ["reference"]
    )
    return Experiment(
        name=experiment or "sweep",
        task_ids=select_tasks(tasks),
        trials=DEFAULT_TRIALS if trials is None else trials,
        variants=variants,
        seed=seed,
        video=video,
    )


def _default_backend() -> str:
    """The backend of a sweep given no --llm: the environment's choice, as for `run`, when
    it is the scripted reference; a model is swept only when named (BadParameter)."""
    choice = choose_default_llm()
    if not choice.is_reference:
        raise typer.BadParameter(
            f"no --llm given: the environment names {choice.spec} ({choice.reason}), and a "
            f"sweep calls a model only when it is named: give --llm {choice.spec}, or --llm "
            "reference",
            param_hint="--llm",
        )
    return choice.spec


def run_settings(fields: Mapping[str, Any]) -> RunSettings:
    """The RunSettings of the run fields given (RUN_FIELDS); SpecError for a value the
    spec refuses."""
    given = {k: fields[k] for k in RUN_FIELDS if k in fields}
    spec = EpisodeSpec.from_fields(task="_", **given)  # validated as every episode's
    m = spec.model
    return RunSettings(
        cache_dir=m.cache, cache_mode=m.cache_mode, base_url=m.base_url, calls=m.calls(),
        detector=spec.segmenter.detector, weights=spec.segmenter.weights,
        robot_host=spec.real.robot_host,
    )  # fmt: skip


def check_variant_images(variants: Sequence[Variant]) -> None:
    """LLMConfigError before any episode when a variant sends images to a backend that
    takes none (the scripted reference and the controls ignore them)."""
    for v in variants:
        if (v.vision, v.judge) == ("none", "tracks"):
            continue
        if spec_kind(v.llm) != "model":
            continue
        spec = parse_spec(v.llm)
        support = model_image_support(spec.provider, spec.model)
        if support.accepts == "no":
            raise LLMConfigError(f"variant {v.name} sends camera images, but {support.reason}")


def _presets_table() -> Table:
    table = Table(title="bench presets (the paper's experiments)")
    for column in ("name", "experiment", "tasks", "paper"):
        table.add_column(column)
    for p in BENCH_PRESETS.values():
        table.add_row(p.name, p.description, str(len(p.tasks)), p.paper)
    table.caption = "every preset: first try (re-planning off) except replanning; see --dry-run"
    return table


def bench_command(
    fields: Mapping[str, Any],
    *,
    tasks: str,
    trials: int | None,
    llms: Sequence[str],
    preset: str | None,
    db: Path,
    workers: int | None,
    executor: str,
    per_worker: int = 1,
    ray_address: str | None,
    experiment: str | None,
    retry_errors: bool,
    list_presets: bool,
    json_out: bool,
    dry_run: bool = False,
) -> int:
    """Run `trajgen bench`; the exit code: 0 = every episode ran (whatever the success
    rate), 3 = some ended as llm_error, 4 = some crashed, 130 = interrupted. fields: the
    EpisodeSpec fields given (make_experiment, RunSettings). dry_run: print the
    experiment's variants, each one's spec, and estimates (trajgen.bench.plan); run
    nothing."""
    console = Console(stderr=json_out, highlight=False)
    show_retries(console)
    if list_presets:
        Console().print(_presets_table())
        return 0
    if executor not in EXECUTORS:
        raise typer.BadParameter(f"unknown executor {executor!r}; valid: {', '.join(EXECUTORS)}")
    if workers is not None and workers < 1:
        raise typer.BadParameter(f"--workers must be >= 1; got {workers}")
    if per_worker < 1:
        raise typer.BadParameter(f"--per-worker must be >= 1; got {per_worker}")
    robot, robot_host = fields.get("robot"), fields.get("robot_host")
    if robot is not None or robot_host is not None:
        try:
            entry = check_robot(robot or "panda", robot_host)
        except RobotSetupError as exc:
            raise typer.BadParameter(str(exc), param_hint="--robot") from None
        if entry.runs == "real":
            simulated = sorted(n for n, e in ROBOTS.items() if e.runs == "simulation")
            raise typer.BadParameter(
                f"bench sweeps the paper's tasks with their ground-truth checks, which need a "
                f"simulated robot ({', '.join(simulated)}); run a real robot with `trajgen run "
                f"--robot {robot} --robot-host HOST --camera ...`",
                param_hint="--robot",
            )
    if not llms and preset is None:
        llms = [_default_backend()]
    try:
        exp = make_experiment(
            fields, tasks=tasks, trials=trials, llms=llms, preset=preset, experiment=experiment
        )
        check_variant_images(exp.variants)
        settings = run_settings(fields)
    except UsageError as exc:
        raise typer.BadParameter(str(exc)) from None
    if dry_run:
        concurrency = (workers or default_workers()) * per_worker
        figures = EpisodeFigures.from_rows(read_rows(db)) if db.exists() else None
        settings = replace(settings, artifacts=artifacts_dir(db))
        show_plan(exp, concurrency=concurrency, json_out=json_out, figures=figures,
                  settings=settings)  # fmt: skip
        return 0
    unchecked = [t for t in exp.task_ids if t in TASKS and TASKS[t].check is None]
    if unchecked:
        raise typer.BadParameter(
            f"task(s) {', '.join(unchecked)} have no success check, so bench cannot score them; "
            "run them with `trajgen run` or `trajgen chat` (the model's verdict only)",
            param_hint="--tasks",
        )
    kinds = {spec_kind(v.llm) for v in exp.variants}
    if "reference" in kinds:
        console.print(
            "[yellow]the scripted reference policy is not a language model; its rows are "
            "marked and never count as a model's[/yellow]"
        )
    if "control" in kinds:
        console.print(
            "[yellow]the controls (null, near-miss) are scripted to fail, not language "
            "models; their rows are marked and never count as a model's[/yellow]"
        )
    if settings.detector != "sim":
        try:
            make_segmenter(settings.detector, settings.weights)
        except (DetectorSetupError, ImportError, FileNotFoundError) as exc:
            raise typer.BadParameter(str(exc), param_hint="--detector") from None
    if executor == "local":
        try:
            check_memory(workers or default_workers(), per_worker)
        except InvalidValueError as exc:
            raise typer.BadParameter(str(exc), param_hint="--per-worker") from None
    try:
        summary = run_experiment(
            exp, db, workers=workers, executor=executor, settings=settings, per_worker=per_worker,
            observer=RichProgress(console), retry_errors=retry_errors, ray_address=ray_address,
        )  # fmt: skip
    except ImportError as exc:
        raise typer.BadParameter(str(exc)) from None
    if json_out:
        typer.echo(json.dumps(summary.as_json()))
    else:
        print_summary(console, summary)
    if summary.interrupted:
        console.print("[yellow]interrupted: rerun the same command to resume[/yellow]")
        return EXIT_INTERRUPTED
    if summary.errors:
        console.print(f"[red]{summary.errors} episode(s) crashed: see their .error.txt[/red]")
        return EXIT_HARNESS_ERROR
    if summary.llm_errors:
        console.print(
            f"[red]{summary.llm_errors} episode(s) could not reach the model (llm_error); "
            "rerun with --retry-errors to run them again[/red]"
        )
        return EXIT_MODEL_FAILED
    return EXIT_RAN
