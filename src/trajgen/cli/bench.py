"""What the `trajgen bench` command does, apart from parsing its options: the checks
before any episode runs (each a usage error naming what would be valid), the sweep with
its progress, the summary and the exit code."""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import replace
from typing import Any

import typer
from rich.console import Console
from rich.table import Table

from trajgen.bench.cli import check_variant_images, make_experiment, run_settings
from trajgen.bench.estimates import EpisodeFigures
from trajgen.bench.executors import EXECUTORS
from trajgen.bench.experiment import Experiment
from trajgen.bench.memory import check_memory
from trajgen.bench.plan import show_plan
from trajgen.bench.presets import BENCH_PRESETS
from trajgen.bench.progress import RichProgress, print_summary
from trajgen.bench.runner import RunSettings
from trajgen.bench.store import artifacts_dir, read_rows
from trajgen.bench.sweep import BenchSummary, default_workers, run_experiment
from trajgen.cli.options import BenchOptions
from trajgen.errors import InvalidValueError, UsageError
from trajgen.exitcodes import EXIT_HARNESS_ERROR, EXIT_INTERRUPTED, EXIT_MODEL_FAILED, EXIT_RAN
from trajgen.llm import choose_default_llm
from trajgen.perception.detectors import DetectorSetupError, make_segmenter
from trajgen.robots.catalog import ROBOTS
from trajgen.tasks import TASKS
from trajgen.wiring import RobotSetupError, check_robot, show_retries, spec_kind

__all__ = ["bench_command"]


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


def _presets_table() -> Table:
    table = Table(title="bench presets (the paper's experiments)")
    for column in ("name", "experiment", "tasks", "paper"):
        table.add_column(column)
    for p in BENCH_PRESETS.values():
        table.add_row(p.name, p.description, str(len(p.tasks)), p.paper)
    table.caption = "every preset: first try (re-planning off) except replanning; see --dry-run"
    return table


def _check_run_options(options: BenchOptions) -> None:
    """BadParameter for an unknown executor or a count below 1, naming the valid values."""
    if options.executor not in EXECUTORS:
        raise typer.BadParameter(
            f"unknown executor {options.executor!r}; valid: {', '.join(EXECUTORS)}"
        )
    if options.workers is not None and options.workers < 1:
        raise typer.BadParameter(f"--workers must be >= 1; got {options.workers}")
    if options.per_worker < 1:
        raise typer.BadParameter(f"--per-worker must be >= 1; got {options.per_worker}")


def _check_simulated_robot(fields: Mapping[str, Any]) -> None:
    """BadParameter when --robot / --robot-host name no robot, or a real one: a sweep's
    ground-truth checks need a simulated robot."""
    robot, robot_host = fields.get("robot"), fields.get("robot_host")
    if robot is None and robot_host is None:
        return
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


def _plan(fields: Mapping[str, Any], options: BenchOptions) -> tuple[Experiment, RunSettings]:
    """The experiment and the run's settings the options describe; BadParameter for a
    usage error (naming the valid values)."""
    llms = options.llms or []
    if not llms and options.preset is None:
        llms = [_default_backend()]
    try:
        exp = make_experiment(
            fields,
            tasks=options.tasks,
            trials=options.trials,
            llms=llms,
            preset=options.preset,
            experiment=options.experiment,
        )
        check_variant_images(exp.variants)
        return exp, run_settings(fields)
    except UsageError as exc:
        raise typer.BadParameter(str(exc)) from None


def _show_dry_run(exp: Experiment, settings: RunSettings, options: BenchOptions) -> None:
    concurrency = (options.workers or default_workers()) * options.per_worker
    db = options.db
    figures = EpisodeFigures.from_rows(read_rows(db)) if db.exists() else None
    settings = replace(settings, artifacts=artifacts_dir(db))
    show_plan(
        exp, concurrency=concurrency, json_out=options.json_out, figures=figures, settings=settings
    )


def _check_ready(exp: Experiment, settings: RunSettings, options: BenchOptions) -> None:
    """BadParameter before any episode runs: a task without a success check, a detector
    that cannot be built, more episodes at once than the memory holds."""
    unchecked = [t for t in exp.task_ids if t in TASKS and TASKS[t].check is None]
    if unchecked:
        raise typer.BadParameter(
            f"task(s) {', '.join(unchecked)} have no success check, so bench cannot score them; "
            "run them with `trajgen run` or `trajgen chat` (the model's verdict only)",
            param_hint="--tasks",
        )
    if settings.detector != "sim":
        try:
            make_segmenter(settings.detector, settings.weights)
        except (DetectorSetupError, ImportError, FileNotFoundError) as exc:
            raise typer.BadParameter(str(exc), param_hint="--detector") from None
    if options.executor == "local":
        try:
            check_memory(options.workers or default_workers(), options.per_worker)
        except InvalidValueError as exc:
            raise typer.BadParameter(str(exc), param_hint="--per-worker") from None


def _say_what_is_not_a_model(console: Console, exp: Experiment) -> None:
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


def _exit_code(console: Console, summary: BenchSummary) -> int:
    """The exit code of a finished run (EXIT_*), and what to do about it."""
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


def bench_command(fields: Mapping[str, Any], options: BenchOptions) -> int:
    """Run `trajgen bench`; the exit code: 0 = every episode ran (whatever the success
    rate), 3 = some ended as llm_error, 4 = some crashed, 130 = interrupted. fields: the
    EpisodeSpec fields given (make_experiment, RunSettings). options.dry_run: print the
    experiment's variants, each one's spec, and estimates (trajgen.bench.plan); run
    nothing."""
    console = Console(stderr=options.json_out, highlight=False)
    show_retries(console)
    if options.list_presets:
        Console().print(_presets_table())
        return 0
    _check_run_options(options)
    _check_simulated_robot(fields)
    exp, settings = _plan(fields, options)
    if options.dry_run:
        _show_dry_run(exp, settings, options)
        return 0
    _check_ready(exp, settings, options)
    _say_what_is_not_a_model(console, exp)
    try:
        summary = run_experiment(
            exp,
            options.db,
            workers=options.workers,
            executor=options.executor,
            settings=settings,
            per_worker=options.per_worker,
            observer=RichProgress(console),
            retry_errors=options.retry_errors,
            ray_address=options.ray_address,
        )
    except ImportError as exc:
        raise typer.BadParameter(str(exc)) from None
    if options.json_out:
        typer.echo(json.dumps(summary.as_json()))
    else:
        print_summary(console, summary)
    return _exit_code(console, summary)
