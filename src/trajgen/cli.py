"""The `trajgen` command."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Annotated

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("PYOPENGL_PLATFORM", "egl")

import typer

from trajgen import __version__

app = typer.Typer(
    help="Language models as zero-shot trajectory generators, in simulation.",
    no_args_is_help=True,
    add_completion=False,
)


@app.callback()
def _root() -> None:
    """Language models as zero-shot trajectory generators, in simulation."""


@app.command()
def version() -> None:
    """Print the trajgen version."""
    typer.echo(__version__)


_DEMO_OUT = Path("out")


@app.command()
def demo(
    json_out: Annotated[
        bool, typer.Option("--json", help="Print one JSON line of results.")
    ] = False,
    out: Annotated[Path, typer.Option("--out", help="Directory for demo.mp4.")] = _DEMO_OUT,
) -> None:
    """A simulated Panda grasps a can among two distractors, lifts it 10 cm and holds it 1 s."""
    import json

    from trajgen.sim.demo import run_demo

    result = run_demo(out)
    if json_out:
        typer.echo(
            json.dumps(
                {
                    "lifted_m": round(result.lifted_m, 5),
                    "slip_m": round(result.slip_m, 5),
                    "video": str(result.video) if result.video else None,
                    "sim_time_s": round(result.sim_time_s, 3),
                    "wall_time_s": round(result.wall_time_s, 3),
                }
            )
        )
        return
    from rich.console import Console

    console = Console()
    for step in result.steps:
        console.print(f"[green]✓[/green] {step}")
    ok = result.lifted_m > 0.09
    verdict = "[bold green]lifted[/bold green]" if ok else "[bold red]not lifted[/bold red]"
    console.print(
        f"{verdict}: {result.lifted_m * 100:.2f} cm in {result.sim_time_s:.1f} s simulated, "
        f"{result.wall_time_s:.1f} s wall time"
    )


@app.command("tasks")
def tasks_command(
    tag: Annotated[str | None, typer.Option(help="Only tasks with this tag.")] = None,
    json_out: Annotated[bool, typer.Option("--json", help="One JSON line per task.")] = False,
) -> None:
    """List the benchmark tasks with their tags and success criteria."""
    import json

    from trajgen.tasks import TASKS

    chosen = [t for t in TASKS.values() if tag is None or tag in t.tags]
    if tag is not None and not chosen:
        tags = sorted({g for t in TASKS.values() for g in t.tags})
        raise typer.BadParameter(f"no task has tag {tag!r}; tags: {', '.join(tags)}")
    if json_out:
        for t in chosen:
            row = {"id": t.id, "instruction": t.instruction, "tags": list(t.tags)}
            typer.echo(json.dumps({**row, "criterion": t.criterion}))
        return
    from rich.console import Console
    from rich.table import Table

    table = Table(title=f"{len(chosen)} tasks", show_lines=False)
    table.add_column("id", no_wrap=True)
    for column in ("instruction", "tags", "success criterion"):
        table.add_column(column, overflow="fold")
    for t in chosen:
        table.add_row(t.id, t.instruction, ", ".join(t.tags), t.criterion)
    Console().print(table)


@app.command()
def run(
    task: Annotated[str, typer.Option("--task", help="Task id (see `trajgen tasks`).")],
    llm: Annotated[
        str | None,
        typer.Option(
            help="Backend and model, e.g. openai:gpt-4o, anthropic:claude-sonnet-4-5, "
            "ollama:llama3.1, reference. Default: chosen from the environment."
        ),
    ] = None,
    base_url: Annotated[str | None, typer.Option(help="Any OpenAI-compatible endpoint.")] = None,
    record: Annotated[
        Path, typer.Option(help="Directory for the episode record and video.")
    ] = Path("runs"),
    cache: Annotated[
        Path | None, typer.Option(help="Response cache directory (record/replay).")
    ] = None,
    cache_mode: Annotated[
        str, typer.Option(help="record, replay or off (with --cache).")
    ] = "record",
    trial: Annotated[int, typer.Option(help="Trial number: picks the scene.")] = 0,
    seed: Annotated[int, typer.Option(help="Experiment seed: picks the scene.")] = 0,
    variant: Annotated[str, typer.Option(help="Prompt variant (main, ...).")] = "main",
    attempts: Annotated[int, typer.Option(help="Attempts incl. re-plans (1 = off).")] = 3,
    video: Annotated[bool, typer.Option(help="Write an mp4 of the episode.")] = True,
    json_out: Annotated[bool, typer.Option("--json", help="Print a one-line summary.")] = False,
    quiet: Annotated[bool, typer.Option(help="Do not show the conversation.")] = False,
) -> None:
    """Run one episode: the model (or the scripted reference) acts; both verdicts at the end."""
    from trajgen.commands import run_command

    code = run_command(
        task=task, llm=llm, base_url=base_url, record_dir=record, cache_dir=cache,
        cache_mode=cache_mode, trial=trial, seed=seed, variant=variant, attempts=attempts,
        video=video, json_out=json_out, quiet=quiet,
    )  # fmt: skip
    raise typer.Exit(code)


@app.command()
def report(
    db: Annotated[Path, typer.Argument(help="The results database `trajgen bench` wrote.")],
    out: Annotated[
        Path | None, typer.Option("--out", help="Report directory (default: <db dir>/report).")
    ] = None,
) -> None:
    """Tables, plots and an HTML page (linking every number to its episodes) from a results db."""
    from trajgen.report import write_report

    try:
        written = write_report(db, out)
    except (FileNotFoundError, ValueError) as exc:
        typer.echo(f"trajgen report: {exc}", err=True)
        raise typer.Exit(2) from None
    typer.echo(
        f"{written.model_rows} model and {written.reference_rows} scripted-reference episodes: "
        f"{len(written.tables)} tables, {len(written.plots)} plots, "
        f"{len(written.episode_pages)} episode pages\n{written.index}"
    )


@app.command()
def bench(
    tasks: Annotated[str, typer.Option(help="all, tag:<tag> or comma-separated task ids.")] = "all",
    trials: Annotated[
        int | None, typer.Option(help="Trials per task and variant (default 5).")
    ] = None,
    llm: Annotated[
        list[str] | None,
        typer.Option(help="Backend(s); repeat or comma-separate. Default: reference."),
    ] = None,
    preset: Annotated[
        str | None, typer.Option(help="A paper experiment by name (see --list-presets).")
    ] = None,
    db: Annotated[Path, typer.Option(help="Results database (SQLite).")] = Path("results/bench.db"),
    workers: Annotated[int | None, typer.Option(help="Worker processes (default: cores).")] = None,
    per_worker: Annotated[
        int, typer.Option(help="Episodes each worker runs at once (they wait on the model).")
    ] = 1,
    executor: Annotated[str, typer.Option(help="local or ray.")] = "local",
    ray_address: Annotated[str | None, typer.Option(help="Ray cluster to join.")] = None,
    experiment: Annotated[
        str | None, typer.Option(help="Experiment name in the db (default: preset or 'sweep').")
    ] = None,
    variant: Annotated[str, typer.Option(help="Prompt variant without a preset.")] = "main",
    attempts: Annotated[int, typer.Option(help="Attempts incl. re-plans (1 = off).")] = 3,
    seed: Annotated[int, typer.Option(help="Experiment seed: picks the scenes.")] = 0,
    video: Annotated[bool, typer.Option(help="Keep an mp4 per episode.")] = False,
    retry_errors: Annotated[
        bool, typer.Option(help="Run crashed episodes again instead of skipping them.")
    ] = False,
    cache: Annotated[
        Path | None, typer.Option(help="Response cache directory (record/replay).")
    ] = None,
    cache_mode: Annotated[str, typer.Option(help="record, replay or off.")] = "record",
    base_url: Annotated[str | None, typer.Option(help="Any OpenAI-compatible endpoint.")] = None,
    list_presets: Annotated[bool, typer.Option(help="List the presets and exit.")] = False,
    json_out: Annotated[bool, typer.Option("--json", help="Print one JSON summary line.")] = False,
) -> None:
    """Run an experiment (tasks x trials x variants) into a results database; resumable."""
    from trajgen.bench.cli import bench_command

    code = bench_command(
        tasks=tasks, trials=trials, llms=llm or [], preset=preset, db=db, workers=workers,
        per_worker=per_worker, executor=executor, ray_address=ray_address, experiment=experiment,
        variant=variant,
        attempts=attempts, seed=seed, video=video, retry_errors=retry_errors, cache=cache,
        cache_mode=cache_mode, base_url=base_url, list_presets=list_presets, json_out=json_out,
    )  # fmt: skip
    raise typer.Exit(code)


def main() -> None:
    app()
