"""`trajgen bench --dry-run`: what an experiment would run, nothing run.

One line (or JSON object) per variant: its backend, method, prompt, attempts, loop,
track, perception, robot, tasks and trials (in JSON also its spec: the EpisodeSpec of its
first episode, which its others repeat but for task and trial); then the experiment's
episode count and the estimate of trajgen.bench.estimates (requests and tokens per
backend, wall time).
"""

from __future__ import annotations

import json
from typing import Any

import typer
from rich.console import Console
from rich.table import Table

from trajgen.bench.estimates import EpisodeFigures, Estimate, estimate
from trajgen.bench.experiment import BenchEpisode, Experiment
from trajgen.bench.runner import RunSettings
from trajgen.wiring import spec_kind

__all__ = ["plan_rows", "plan_total", "show_plan"]


def plan_rows(exp: Experiment, settings: RunSettings | None = None) -> list[dict[str, Any]]:
    """One dict per variant (runnable or not) of exp, with the figures that read it and
    the spec of its first episode over settings (None for a variant without tasks)."""
    rows = []
    settings = settings or RunSettings()
    for v in exp.variants:
        tasks = exp.tasks_for(v)
        first = BenchEpisode(exp.name, v, tasks[0], 0, exp.seed, exp.video) if tasks else None
        spec = None if first is None else json.loads(settings.spec(first).to_json())
        rows.append(
            {
                "kind": "variant",
                "experiment": exp.name,
                "variant": v.name,
                "label": v.label,
                "llm": v.llm,
                "backend": spec_kind(v.llm),
                "method": v.method,
                "prompt": v.prompt_variant,
                "attempts": v.max_attempts,
                "loop": v.loop,
                "track": v.track,
                "between_attempts": v.between_attempts,
                "perception": v.perception,
                "vision": v.vision,
                "judge": v.judge,
                "robot": v.robot,
                "tasks": len(tasks),
                "trials": exp.trials,
                "episodes": len(tasks) * exp.trials if v in exp.runnable_variants else 0,
                "figures": [f.name for f in exp.figures if v.name in f.variants],
                "runs": v.method not in exp.missing_methods,
                "spec": spec,
            }
        )
    return rows


def plan_total(exp: Experiment, est: Estimate) -> dict[str, Any]:
    """The experiment's totals: episodes (shared ones counted once), those its figures
    read (a shared episode once per figure), notes and the estimate."""
    read = sum(len(f.task_ids) * len(f.variants) * exp.trials for f in exp.figures)
    return {
        "kind": "total",
        "experiment": exp.name,
        "variants": len(exp.variants),
        "episodes": est.episodes,
        "episodes_read_by_figures": read or est.episodes,
        "missing_tasks": list(exp.missing_tasks),
        "missing_methods": list(exp.missing_methods),
        "notes": list(exp.notes),
        "estimate": est.as_json(),
    }


_SHARED = ("loop", "track", "between_attempts", "robot", "trials")
_COLUMNS = ("label", "llm", "method", "prompt", "attempts", "loop", "track", "perception",
            "robot", "tasks", "trials", "episodes")  # fmt: skip


def _table(rows: list[dict[str, Any]]) -> tuple[Table, str]:
    """The variants' table, without the columns every variant shares (those as a line)."""
    shared = [c for c in _SHARED if len({str(r[c]) for r in rows}) == 1]
    columns = [c for c in _COLUMNS if c not in shared]
    table = Table(title="variants (nothing is run)")
    for c in columns:
        table.add_column(c)
    for r in rows:
        table.add_row(*(str(r[c] if c != "label" else r[c] or r["prompt"]) for c in columns))
    line = ", ".join(f"{c.replace('_', ' ')} {rows[0][c]}" for c in shared) if rows else ""
    return table, f"every variant: {line}" if line else ""


def show_plan(
    exp: Experiment,
    *,
    concurrency: int,
    json_out: bool,
    figures: EpisodeFigures | None = None,
    settings: RunSettings | None = None,
) -> None:
    """Print exp's plan: JSON lines (variants with their specs, then the total) or
    tables. figures: the per-episode figures of the estimate (default: the assumed
    ones). settings: what the run's episodes share (their specs' base)."""
    est = estimate(exp, concurrency=concurrency, figures=figures)
    rows, total = plan_rows(exp, settings), plan_total(exp, est)
    if json_out:
        for r in [*rows, total]:
            typer.echo(json.dumps(r))
        return
    console = Console(highlight=False)
    table, shared = _table(rows)
    console.print(table)
    if shared:
        console.print(shared)
    console.print(
        f"{exp.name}: {est.episodes} episodes"
        + (f" ({total['episodes_read_by_figures']} read by its figures)" if exp.figures else "")
    )
    for b in est.backends:
        limit = "" if b.limit_min is None else f", {b.limit_min / 60:.1f} h at its rate limits"
        console.print(
            f"  {b.backend}: {b.episodes} episodes, ~{b.requests:,} requests, "
            f"~{b.prompt_tokens:,} prompt and ~{b.completion_tokens:,} completion tokens{limit}"
        )
    if not est.backends:
        console.print("  no language model: scripted episodes only, no requests")
    console.print(
        f"estimated wall time at {est.concurrency} episodes at once on {est.cores} cores: "
        f"~{est.wall_h:.1f} h (replies {est.waiting_h:.1f} h, CPU {est.cpu_h:.1f} h, "
        f"rate limits {est.rate_limit_h:.1f} h); every allowed attempt counted, "
        f"{est.figures.turns_per_attempt:g} turns of {est.figures.turn_s:g} s each"
        + (
            f", measured from {est.figures.measured_from} model episodes in the database"
            if est.figures.measured_from
            else " (assumed: no model episodes in the database to measure)"
        )
    )
    for note in exp.notes:
        console.print(f"[yellow]{note}[/yellow]")
