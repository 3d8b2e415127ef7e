"""Run an experiment into a results database, skipping what is already stored."""

from __future__ import annotations

import time
from collections import defaultdict
from collections.abc import Iterable
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any, Protocol

from trajgen.bench.executors import Event, Finished, execute
from trajgen.bench.experiment import BenchEpisode, Experiment
from trajgen.bench.rows import EpisodeRow, not_run, success_within
from trajgen.bench.runner import RunSettings, finish_paths
from trajgen.bench.store import ResultStore, artifacts_dir, write_atomic
from trajgen.cpus import usable_cpus

__all__ = [
    "BenchSummary",
    "SweepObserver",
    "default_workers",
    "experiment_meta",
    "limits_file",
    "run_experiment",
    "summarize",
]


def limits_file(db: Path) -> Path:
    """Where a sweep's workers share the backends' rate limits: beside its database."""
    return db.with_name(f"{db.stem}-limits.sqlite")


def default_workers() -> int:
    """One worker per core this process may use."""
    return usable_cpus()


class SweepObserver(Protocol):
    """Told what a sweep does (trajgen.bench.progress shows it live)."""

    def begin(self, experiment: Experiment, total: int, skipped: int) -> None: ...

    def event(self, event: Event) -> None: ...

    def stored(self, row: EpisodeRow) -> None: ...

    def end(self) -> None: ...


FAILURE_RULES = (
    "rules over the record (trajgen.bench.failures); the paper's categories were assigned "
    "by people, so their shares (e.g. 48.3% gripper pose, 25.9% task planning) are not "
    "comparable"
)
"""How failure categories are assigned here, said wherever they are shown."""


@dataclass(frozen=True)
class BenchSummary:
    """What a sweep's selection holds in the database after the run.

    Language-model rows and scripted rows (the reference policy, the controls) are two
    populations: no rate pools them. Episodes that never reached the model (not_run:
    its backend unreachable, or a crash before its first reply) count in no rate.

    episodes: stored rows of the selection; expected: how many the selection has; ran /
    skipped: this invocation's. failed: run episodes whose ground truth is not success
    (both populations). errors: crashed episodes. llm_errors: episodes whose model call
    failed for good (end reason llm_error; --retry-errors runs them again). not_run: of
    those two, the ones that ended before the model answered once.
    success_rate: model rows' successes / their run episodes (None if none);
    scripted_success_rate: the same over the scripted rows. first_try_rate: the model
    rows' success on their first attempt (bench.rows.success_within(row, 1)).
    verdict_agreement: of the model rows with both verdicts, the share where the model's
    verdict equals the ground truth; scripted_verdict_agreement: the same for the
    scripted rows (their verdict is the table-only judge's).
    per_task, per_variant: success rates (a variant is one population; a task's rate is
    over model rows, or over scripted rows when it has no model row);
    per_task_variant: "task|variant" -> rate. success_by_attempt: per variant allowing
    more than one attempt, the success rate had it been allowed 1, 2, ... attempts (the
    first entry is first-try). per_figure: for a combined experiment, figure -> variant ->
    rate. executable_rate: run episodes whose output always ran. llm_retries: HTTP
    retries of the selection's model calls. tokens: totals; cost_usd: summed over rows
    with a price (None when none has one). wall_s: this run. notes: the experiment's.
    """

    experiment: str
    db: str
    tasks: list[str]
    trials: int
    variants: list[str]
    expected: int
    episodes: int
    ran: int
    skipped: int
    failed: int
    errors: int
    llm_errors: int
    llm_retries: int
    success_rate: float | None
    verdict_agreement: float | None
    executable_rate: float | None
    per_task: dict[str, float | None]
    per_variant: dict[str, float | None]
    per_task_variant: dict[str, float | None]
    failure_categories: dict[str, int]
    missing_tasks: list[str]
    missing_methods: list[str]
    tokens: dict[str, int]
    cost_usd: float | None
    wall_s: float
    workers: int
    executor: str
    interrupted: bool = False
    notes: list[str] = field(default_factory=list)
    not_run: int = 0
    model_episodes: int = 0
    scripted_episodes: int = 0
    scripted_success_rate: float | None = None
    scripted_verdict_agreement: float | None = None
    first_try_rate: float | None = None
    success_by_attempt: dict[str, list[float | None]] = field(default_factory=dict)
    per_figure: dict[str, dict[str, float | None]] = field(default_factory=dict)
    failure_categories_by: str = FAILURE_RULES

    def as_json(self) -> dict[str, Any]:
        return asdict(self)


def _rate(rows: list[EpisodeRow]) -> float | None:
    ran = [r for r in rows if not not_run(r)]
    if not ran:
        return None
    return round(sum(bool(r.success_ground_truth) for r in ran) / len(ran), 4)


def _within(rows: list[EpisodeRow], k: int) -> float | None:
    known = [w for r in rows if not not_run(r) if (w := success_within(r, k)) is not None]
    return round(sum(known) / len(known), 4) if known else None


def _agreement(rows: list[EpisodeRow]) -> float | None:
    """Share of the episodes with both verdicts (ground truth and the judge's) where they
    agree; None when no episode has both."""
    both = [r for r in rows if r.success_ground_truth is not None and r.success_model is not None]
    if not both:
        return None
    return round(sum(r.success_ground_truth == r.success_model for r in both) / len(both), 4)


def summarize(
    experiment: Experiment,
    rows: Iterable[EpisodeRow],
    *,
    db: Path,
    ran: int = 0,
    skipped: int = 0,
    wall_s: float = 0.0,
    workers: int = 1,
    executor: str = "local",
    interrupted: bool = False,
) -> BenchSummary:
    """The summary of an experiment's selection from its stored rows."""
    wanted = {s.key for s in experiment.episodes()}
    chosen = [r for r in rows if (r.experiment, r.variant, r.task_id, r.trial, r.seed) in wanted]
    model = [r for r in chosen if not r.scripted_reference]
    scripted = [r for r in chosen if r.scripted_reference]
    by_task: dict[str, list[EpisodeRow]] = defaultdict(list)
    by_variant: dict[str, list[EpisodeRow]] = defaultdict(list)
    by_both: dict[str, list[EpisodeRow]] = defaultdict(list)
    categories: dict[str, int] = defaultdict(int)
    model_tasks = {r.task_id for r in model}
    for r in chosen:
        if not r.scripted_reference or r.task_id not in model_tasks:
            by_task[r.task_id].append(r)
        by_variant[r.variant].append(r)
        by_both[f"{r.task_id}|{r.variant}"].append(r)
        if r.failure_category is not None and not not_run(r):
            categories[r.failure_category] += 1
    variants = [v.name for v in experiment.runnable_variants]
    allowed = {v.name: v.max_attempts for v in experiment.runnable_variants}
    run = [r for r in chosen if not not_run(r)]
    costs = [r.cost_usd for r in chosen if r.cost_usd is not None]
    return BenchSummary(
        experiment=experiment.name,
        db=str(db),
        tasks=list(experiment.task_ids),
        trials=experiment.trials,
        variants=variants,
        expected=len(wanted),
        episodes=len(chosen),
        ran=ran,
        skipped=skipped,
        failed=sum(not r.success_ground_truth for r in run),
        errors=sum(r.error_class is not None for r in chosen),
        llm_errors=sum(r.end_reason == "llm_error" for r in chosen),
        llm_retries=sum(r.llm_retries for r in chosen),
        success_rate=_rate(model),
        verdict_agreement=_agreement(model),
        executable_rate=round(sum(r.executable for r in run) / len(run), 4) if run else None,
        per_task={t: _rate(by_task[t]) for t in experiment.task_ids},
        per_variant={v: _rate(by_variant[v]) for v in variants},
        per_task_variant={
            f"{t}|{v}": _rate(by_both[f"{t}|{v}"])
            for v in variants
            for t in experiment.tasks_for(next(x for x in experiment.variants if x.name == v))
        },
        failure_categories=dict(sorted(categories.items())),
        missing_tasks=list(experiment.missing_tasks),
        missing_methods=list(experiment.missing_methods),
        tokens={
            "prompt": sum(r.prompt_tokens for r in chosen),
            "cached": sum(r.cached_tokens for r in chosen),
            "completion": sum(r.completion_tokens for r in chosen),
        },
        cost_usd=round(sum(costs), 6) if costs else None,
        wall_s=round(wall_s, 3),
        workers=workers,
        executor=executor,
        interrupted=interrupted,
        notes=list(experiment.notes),
        not_run=sum(not_run(r) for r in chosen),
        model_episodes=len(model),
        scripted_episodes=len(scripted),
        scripted_success_rate=_rate(scripted),
        scripted_verdict_agreement=_agreement(scripted),
        first_try_rate=_within(model, 1),
        success_by_attempt={
            v: [_within(by_variant[v], k) for k in range(1, allowed[v] + 1)]
            for v in variants
            if allowed[v] > 1
        },
        per_figure={
            f.name: {
                v: _rate([r for r in by_variant[v] if r.task_id in f.task_ids])
                for v in f.variants
                if v in allowed
            }
            for f in experiment.figures
        },
    )


def experiment_meta(experiment: Experiment) -> dict[str, Any]:
    """What the results database keeps about an experiment beside its rows."""
    return {
        "description": experiment.description,
        "notes": list(experiment.notes),
        "figures": [asdict(f) for f in experiment.figures],
    }


def _settings_for(db: Path, settings: RunSettings) -> RunSettings:
    """settings with the run's shared files beside db unless they name their own: the
    rate limits' file (limits_file) and the episodes' artifacts (artifacts_dir)."""
    if settings.calls.limits_file is None:
        settings = replace(settings, calls=replace(settings.calls, limits_file=limits_file(db)))
    if settings.artifacts is None:
        settings = replace(settings, artifacts=artifacts_dir(db))
    return settings


def _store_events(
    events: Iterable[Event], store: ResultStore, observer: SweepObserver | None
) -> tuple[int, bool]:
    """Pass each event to observer and store each finished episode (its artifacts
    written before its row); the number of rows inserted, and whether KeyboardInterrupt
    stopped it. The events are closed at the end, however it comes."""
    ran = 0
    try:
        for event in events:
            if observer:
                observer.event(event)
            if isinstance(event, Finished):
                row, files = finish_paths(event.result, store.artifacts)
                for path, data in files.items():
                    write_atomic(path, data)
                if store.insert(row):
                    ran += 1
                if observer:
                    observer.stored(row)
    except KeyboardInterrupt:
        return ran, True
    finally:
        close = getattr(events, "close", None)
        if close is not None:
            close()
    return ran, False


def run_experiment(
    experiment: Experiment,
    db: Path,
    *,
    workers: int | None = None,
    executor: str = "local",
    settings: RunSettings | None = None,
    observer: SweepObserver | None = None,
    retry_errors: bool = False,
    ray_address: str | None = None,
    per_worker: int = 1,
) -> BenchSummary:
    """Run every episode of experiment not yet stored in db; the summary of the selection.

    Each finished episode's artifacts are written (atomically) before its row is inserted
    (one transaction). KeyboardInterrupt stops the run: finished episodes stay stored,
    running ones are dropped and run on the next invocation; the summary says so.
    The backends' rate limits are shared by all workers through limits_file(db) unless
    settings name another file.
    per_worker: episodes each worker runs at once (see trajgen.bench.executors).
    """
    t0 = time.perf_counter()
    n_workers = workers or default_workers()
    settings = _settings_for(db, settings or RunSettings())
    with ResultStore(db) as store:
        store.set_meta(experiment.name, experiment_meta(experiment))
        if retry_errors:
            store.delete_errors(experiment.name)
        done = store.finished(experiment.name)
        every = experiment.episodes()
        todo: list[BenchEpisode] = [s for s in every if s.key not in done]
        skipped = len(every) - len(todo)
        if observer:
            observer.begin(experiment, len(todo), skipped)
        ran = 0
        interrupted = False
        try:
            if todo:
                events = execute(
                    todo,
                    settings,
                    workers=n_workers,
                    executor=executor,
                    ray_address=ray_address,
                    per_worker=per_worker,
                )
                ran, interrupted = _store_events(events, store, observer)
        except KeyboardInterrupt:
            interrupted = True
        finally:
            if observer:
                observer.end()
        return summarize(
            experiment,
            store.rows(experiment.name),
            db=db,
            ran=ran,
            skipped=skipped,
            wall_s=time.perf_counter() - t0,
            workers=n_workers,
            executor=executor,
            interrupted=interrupted,
        )
