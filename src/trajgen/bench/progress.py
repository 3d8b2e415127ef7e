"""Live progress of a sweep (done, failed, running, ETA) and its summary table, with rich."""

from __future__ import annotations

import time

from rich.console import Console
from rich.markup import escape
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TaskID, TextColumn
from rich.table import Table

from trajgen.bench.executors import Event, Finished, Retried, Started
from trajgen.bench.experiment import Experiment
from trajgen.bench.rows import EpisodeRow, not_run
from trajgen.bench.sweep import BenchSummary
from trajgen.text import shown

__all__ = ["RichProgress", "headline", "print_summary", "summary_table"]


def _text(text: str) -> str:
    """Text from outside (a task, an experiment's name, an error) inside this module's
    markup: shown as written (trajgen.text.shown), never read as markup."""
    return escape(shown(text))


def _eta(seconds: float | None) -> str:
    if seconds is None:
        return "-"
    m, s = divmod(int(seconds + 0.5), 60)
    return f"{m}:{s:02d}"


class RichProgress:
    """A rich progress bar over the episodes still to run; one line per crash or episode run again.

    ETA: the mean wall time per finished episode of this run times those left (episodes
    run in parallel, so this is measured throughput, not per-episode time).
    """

    def __init__(self, console: Console) -> None:
        self.console = console
        self.progress = Progress(
            TextColumn("[bold]{task.description}"),
            BarColumn(),
            MofNCompleteColumn(),
            TextColumn("{task.fields[stats]}"),
            console=console,
            transient=False,
        )
        self.task: TaskID | None = None
        self.total = self.done = self.failed = self.running = 0
        self.t0 = time.perf_counter()

    def begin(self, experiment: Experiment, total: int, skipped: int) -> None:
        for text in experiment.missing_tasks:
            self.console.print(
                f"[bold red]missing task (not implemented):[/bold red] {_text(text)}"
            )
        for name in experiment.missing_methods:
            self.console.print(
                f"[bold red]missing method (not registered), its variants are not run:"
                f"[/bold red] {_text(name)}"
            )
        if skipped:
            self.console.print(f"{skipped} episode(s) already stored: skipped")
        self.total = total
        self.t0 = time.perf_counter()
        self.progress.start()
        self.task = self.progress.add_task(_text(experiment.name), total=total, stats=self._stats())

    def _stats(self) -> str:
        elapsed = time.perf_counter() - self.t0
        left = self.total - self.done
        eta = elapsed / self.done * left if self.done else None
        return (
            f"[green]done {self.done}[/green]  [red]failed {self.failed}[/red]  "
            f"running {self.running}  ETA {_eta(eta)}"
        )

    def event(self, event: Event) -> None:
        if isinstance(event, Started):
            self.running += 1
        elif isinstance(event, Retried):
            self.running -= 1
            s = event.spec
            self.console.print(
                f"[yellow]run again[/yellow] {_text(s.task_id)} trial {s.trial}: "
                f"{_text(event.reason)}"
            )
        elif isinstance(event, Finished):
            self.running -= 1
        self._refresh()

    def stored(self, row: EpisodeRow) -> None:
        self.done += 1
        if not row.success_ground_truth and not not_run(row):
            self.failed += 1
        if row.error_class is not None:
            self.console.print(
                f"[red]crashed[/red] {_text(row.task_id)} trial {row.trial} "
                f"({_text(row.variant)}): {_text(str(row.error_class))}"
            )
        elif row.end_reason == "llm_error":
            self.console.print(
                f"[yellow]model unreachable[/yellow] {row.task_id} trial {row.trial} "
                f"({row.variant}): stored as llm_error (its record says why)"
            )
        self._refresh()

    def _refresh(self) -> None:
        if self.task is not None:
            self.progress.update(self.task, completed=self.done, stats=self._stats())

    def end(self) -> None:
        self._refresh()
        self.progress.stop()


def _pct(rate: float | None) -> str:
    return "-" if rate is None else f"{rate * 100:.0f}%"


def headline(summary: BenchSummary) -> list[str]:
    """The sweep's totals, one line per population (language model, scripted): no line
    pools them, and episodes that never reached the model count in neither rate."""
    lines = []
    if summary.model_episodes:
        first = f" (first try {_pct(summary.first_try_rate)})" if summary.success_by_attempt else ""
        lines.append(
            f"language model: success {_pct(summary.success_rate)}{first} over "
            f"{summary.model_episodes} episodes, verdict agreement "
            f"{_pct(summary.verdict_agreement)}"
        )
    if summary.scripted_episodes:
        lines.append(
            f"scripted reference and controls (not a model): success "
            f"{_pct(summary.scripted_success_rate)} over {summary.scripted_episodes} "
            f"episodes, table-only judge agreement {_pct(summary.scripted_verdict_agreement)}"
        )
    if summary.not_run:
        lines.append(
            f"not run: {summary.not_run} episode(s) ended before the model answered once "
            "(in no rate)"
        )
    return lines


def summary_table(summary: BenchSummary) -> Table:
    """Success rate per task (rows) and variant (columns), with per-variant totals; the
    title counts episodes only (the rates of each population are in headline())."""
    table = Table(
        title=f"{summary.experiment}: {summary.episodes}/{summary.expected} episodes",
        caption=(
            f"ran {summary.ran}, skipped {summary.skipped}, failed {summary.failed}, "
            f"crashed {summary.errors}, model unreachable {summary.llm_errors}, "
            f"not run {summary.not_run}; {summary.wall_s:.0f} s on {summary.workers} "
            f"{summary.executor} worker(s)" + (" — interrupted" if summary.interrupted else "")
        ),
    )
    table.add_column("task", no_wrap=True)
    for i in range(len(summary.variants)):
        table.add_column(f"v{i + 1}", justify="right")
    for t in summary.tasks:
        keys = (f"{t}|{v}" for v in summary.variants)
        rates = summary.per_task_variant
        table.add_row(t, *(_pct(rates[k]) if k in rates else "" for k in keys))
    table.add_section()
    table.add_row("all", *(_pct(summary.per_variant[v]) for v in summary.variants))
    for text in summary.missing_tasks:
        table.add_row(f"[red]missing: {text}[/red]", *("n/a" for _ in summary.variants))
    return table


def print_summary(console: Console, summary: BenchSummary) -> None:
    """The summary table, the totals per population, the variant legend, success by
    attempt, the figures' rates and the failure breakdown."""
    console.print(summary_table(summary))
    for line in headline(summary):
        console.print(line)
    for i, v in enumerate(summary.variants):
        console.print(f"  v{i + 1} = {v}")
        by = summary.success_by_attempt.get(v)
        if by:
            parts = ", ".join(f"{k} {_pct(r)}" for k, r in enumerate(by, 1))
            console.print(f"       success within k attempts: {parts} (1 = first try)")
    for figure, rates in summary.per_figure.items():
        shown = ", ".join(f"v{summary.variants.index(v) + 1} {_pct(r)}" for v, r in rates.items())
        console.print(f"figure {figure}: {shown}")
    if summary.failure_categories:
        parts = ", ".join(f"{k} {n}" for k, n in summary.failure_categories.items())
        console.print(f"failures: {parts} (by {summary.failure_categories_by})")
    for note in summary.notes:
        console.print(f"[yellow]note: {note}[/yellow]")
    for name in summary.missing_methods:
        console.print(f"[bold red]missing method:[/bold red] {name} (its variants did not run)")
