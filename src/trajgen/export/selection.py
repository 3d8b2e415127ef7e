"""Which episodes of a results database an export takes: the rows with a record and a
state log, success-only unless failures are asked for, of the tasks asked for."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from trajgen.agent import EpisodeRecord, load_record
from trajgen.bench import read_rows
from trajgen.bench.rows import EpisodeRow
from trajgen.environments.state_log import EpisodeStates, load_states, states_path
from trajgen.errors import UnknownNameError, UsageError

__all__ = ["ExportEpisode", "NothingToExportError", "Selection", "select_episodes"]


class NothingToExportError(UsageError):
    """The database holds no episode the export would take; the message says why."""


@dataclass(frozen=True)
class ExportEpisode:
    """One stored episode to export: its row, record and state log."""

    row: EpisodeRow
    record: EpisodeRecord
    states: EpisodeStates


@dataclass(frozen=True)
class Selection:
    """The episodes taken (in the database's order) and how many rows were passed over:
    failures (without include_failures), rows without a record (crashed episodes) and
    rows without a state log (written before episodes kept one)."""

    episodes: tuple[ExportEpisode, ...]
    failures_skipped: int
    without_record: int
    without_states: int


def _tasks_wanted(rows: Sequence[EpisodeRow], tasks: Sequence[str] | None, db: Path) -> set[str]:
    have = sorted({r.task_id for r in rows})
    if not tasks:
        return set(have)
    for task in tasks:
        if task not in have:
            raise UnknownNameError(
                f"task {task!r} has no episode in {db}; its tasks: {', '.join(have) or 'none'}"
            )
    return set(tasks)


def select_episodes(
    db: Path, *, include_failures: bool = False, tasks: Sequence[str] | None = None
) -> Selection:
    """The episodes of db to export. include_failures: keep episodes whose ground truth
    is not a success (labelled as such in the export); default success only. tasks: only
    these task ids (UnknownNameError names the database's own). NothingToExportError when
    nothing is left, saying what was there."""
    rows = read_rows(db)
    if not rows:
        raise NothingToExportError(f"{db} holds no episode")
    wanted = _tasks_wanted(rows, tasks, db)
    rows = [r for r in rows if r.task_id in wanted]
    kept = [r for r in rows if include_failures or r.success_ground_truth is True]
    failures = len(rows) - len(kept)
    if not kept:
        raise NothingToExportError(
            f"{db} has {len(rows)} episode(s) of {', '.join(sorted(wanted))} and none "
            "succeeded (ground truth); --all exports failed episodes too, labelled as failures"
        )
    out: list[ExportEpisode] = []
    no_record = no_states = 0
    for row in kept:
        if row.record_path is None:
            no_record += 1
            continue
        record_file = db.parent / row.record_path
        sidecar = states_path(record_file)
        if not sidecar.exists():
            no_states += 1
            continue
        states = load_states(sidecar)
        if not states.frames:  # an episode that never moved the world
            no_states += 1
            continue
        out.append(ExportEpisode(row, load_record(record_file), states))
    if not out:
        raise NothingToExportError(
            f"{db}: none of its {len(kept)} episode(s) to export has a record with a state "
            f"log ({no_record} without a record, {no_states} without a state log: run them "
            "again with this trajgen, which keeps one beside each record)"
        )
    return Selection(tuple(out), failures, no_record, no_states)
