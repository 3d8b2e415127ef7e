"""The results database: SQLite in WAL mode, one row per finished episode.

Layout: `<name>.db` and, beside it, `<name>-artifacts/<experiment>/<variant slug>/`
holding each episode's record (`<task>-trial<N>-seed<S>.json`), its state log beside it
(`<task>-trial<N>-seed<S>.states.npz`: trajgen.environments.state_log), its stills
(`<task>-trial<N>-seed<S>.stills/`) and optional video.
Paths in rows are relative to the database's directory.

Durability: an artifact is written to a temporary file, fsynced and renamed before
its row is inserted, and the row goes in one transaction with
`synchronous=FULL`; a process killed at any moment leaves either no row (the episode
runs again on the next invocation, its files are overwritten) or a complete row
whose files exist. The unique key (experiment, variant, task_id, trial, seed)
makes a second insert of the same episode a no-op, so nothing is counted twice.
Table `experiments` keeps, per experiment, what its reader must know (set_meta: notes
such as attempts set by --attempts, the figures of preset paper) as JSON.
"""

from __future__ import annotations

import dataclasses
import json
import os
import sqlite3
import time
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from trajgen.bench.rows import EpisodeRow

__all__ = ["SCHEMA_VERSION", "ResultStore", "artifacts_dir", "read_rows", "write_atomic"]

SCHEMA_VERSION = 1
_FIELDS = [f.name for f in dataclasses.fields(EpisodeRow)]
_BOOL = {"scripted_reference", "replanning", "executable", "git_dirty"}
_BOOL_OR_NONE = {"success_ground_truth", "success_model", "git_dirty"}
_TYPES = {
    "trial": "INTEGER NOT NULL",
    "seed": "INTEGER NOT NULL",
    "attempts": "INTEGER NOT NULL",
    "turns": "INTEGER NOT NULL",
    "prompt_tokens": "INTEGER NOT NULL",
    "cached_tokens": "INTEGER NOT NULL",
    "completion_tokens": "INTEGER NOT NULL",
    "scripted_reference": "INTEGER NOT NULL",
    "replanning": "INTEGER NOT NULL",
    "executable": "INTEGER NOT NULL",
    "success_ground_truth": "INTEGER",
    "success_model": "INTEGER",
    "git_dirty": "INTEGER",
    "cost_usd": "REAL",
    "wall_s": "REAL NOT NULL",
    "failure_category": "TEXT",
    "error_class": "TEXT",
    "git_commit": "TEXT",
    "record_path": "TEXT",
    "video_path": "TEXT",
    "stills_path": "TEXT",
    "perception": "TEXT NOT NULL DEFAULT 'camera'",
    "llm_retries": "INTEGER NOT NULL DEFAULT 0",
    "vision": "TEXT NOT NULL DEFAULT 'none'",
    "judge": "TEXT NOT NULL DEFAULT 'tracks'",
    "robot": "TEXT NOT NULL DEFAULT 'panda'",
    "attempt_truths": "TEXT NOT NULL DEFAULT ''",
    "max_attempts": "INTEGER NOT NULL DEFAULT 0",
    "loop": "TEXT NOT NULL DEFAULT 'trajgen'",
    "track": "TEXT NOT NULL DEFAULT 'dense'",
    "between_attempts": "TEXT NOT NULL DEFAULT 'scene-reset'",
}
_KEY = ("experiment", "variant", "task_id", "trial", "seed")


def _column(name: str) -> str:
    return f"{name} {_TYPES.get(name, 'TEXT NOT NULL')}"


_SCHEMA = f"""
CREATE TABLE IF NOT EXISTS episodes (
    id INTEGER PRIMARY KEY,
    {", ".join(_column(n) for n in _FIELDS)},
    finished_at REAL NOT NULL,
    UNIQUE ({", ".join(_KEY)})
);
CREATE INDEX IF NOT EXISTS episodes_by_experiment ON episodes (experiment, variant, task_id);
CREATE TABLE IF NOT EXISTS experiments (
    name TEXT PRIMARY KEY,
    meta TEXT NOT NULL
);
"""


def artifacts_dir(db_path: Path) -> Path:
    """The directory beside the database that holds records, stills and videos."""
    return db_path.parent / f"{db_path.stem}-artifacts"


def write_atomic(path: Path, data: bytes) -> None:
    """Write data to path so that a crash leaves either the old file or the whole new one."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    with tmp.open("wb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())
    tmp.replace(path)
    fd = os.open(path.parent, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _to_row(values: sqlite3.Row) -> EpisodeRow:
    data = {name: values[name] for name in _FIELDS}
    for name in _BOOL | _BOOL_OR_NONE:
        if data[name] is not None:
            data[name] = bool(data[name])
    return EpisodeRow(**data)


class ResultStore:
    """One results database (created on first use). Use as a context manager or close()."""

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.conn = sqlite3.connect(self.path, timeout=30.0, isolation_level=None)
        self.conn.row_factory = sqlite3.Row
        self.conn.execute("PRAGMA journal_mode=WAL")
        self.conn.execute("PRAGMA synchronous=FULL")
        version = self.conn.execute("PRAGMA user_version").fetchone()[0]
        if version not in (0, SCHEMA_VERSION):
            raise RuntimeError(
                f"{self.path} has results schema {version}; this trajgen reads {SCHEMA_VERSION}"
            )
        self.conn.executescript(_SCHEMA)
        self.conn.execute(f"PRAGMA user_version={SCHEMA_VERSION}")
        self._migrate()

    def _migrate(self) -> None:
        have = {r["name"] for r in self.conn.execute("PRAGMA table_info(episodes)")}
        for name in _FIELDS:
            if name not in have:
                self.conn.execute(f"ALTER TABLE episodes ADD COLUMN {_column(name)}")

    @property
    def artifacts(self) -> Path:
        return artifacts_dir(self.path)

    @contextmanager
    def _transaction(self) -> Iterator[None]:
        self.conn.execute("BEGIN IMMEDIATE")
        try:
            yield
        except BaseException:
            self.conn.execute("ROLLBACK")
            raise
        self.conn.execute("COMMIT")

    def insert(self, row: EpisodeRow) -> bool:
        """Store a finished episode; False when its key is already stored (kept as it was)."""
        values = dataclasses.asdict(row)
        names = [*_FIELDS, "finished_at"]
        params = [values[n] for n in _FIELDS] + [time.time()]
        with self._transaction():
            cur = self.conn.execute(
                f"INSERT INTO episodes ({', '.join(names)}) VALUES "
                f"({', '.join('?' * len(names))}) ON CONFLICT DO NOTHING",
                params,
            )
        return cur.rowcount == 1

    def finished(self, experiment: str) -> set[tuple[str, str, str, int, int]]:
        """The keys of every stored episode of an experiment."""
        cur = self.conn.execute(
            f"SELECT {', '.join(_KEY)} FROM episodes WHERE experiment = ?", (experiment,)
        )
        return {(r[0], r[1], r[2], int(r[3]), int(r[4])) for r in cur}

    def delete_errors(self, experiment: str) -> int:
        """Forget the crashed episodes of an experiment, and those whose model call failed
        for good (end reason llm_error), so they run again; how many."""
        with self._transaction():
            cur = self.conn.execute(
                "DELETE FROM episodes WHERE experiment = ? "
                "AND (error_class IS NOT NULL OR end_reason = 'llm_error')",
                (experiment,),
            )
        return cur.rowcount

    def rows(self, experiment: str | None = None) -> list[EpisodeRow]:
        """Stored rows (of one experiment, or all), in insertion order."""
        if experiment is None:
            cur = self.conn.execute("SELECT * FROM episodes ORDER BY id")
        else:
            cur = self.conn.execute(
                "SELECT * FROM episodes WHERE experiment = ? ORDER BY id", (experiment,)
            )
        return [_to_row(r) for r in cur]

    def set_meta(self, experiment: str, meta: Mapping[str, Any]) -> None:
        """Store what a reader of the experiment's results must know (its notes, the
        figures of a combined experiment), replacing what was stored before."""
        with self._transaction():
            self.conn.execute(
                "INSERT INTO experiments (name, meta) VALUES (?, ?) "
                "ON CONFLICT (name) DO UPDATE SET meta = excluded.meta",
                (experiment, json.dumps(dict(meta), sort_keys=True)),
            )

    def meta(self) -> dict[str, dict[str, Any]]:
        """Each experiment's stored meta, by name ({} for experiments stored without)."""
        cur = self.conn.execute("SELECT name, meta FROM experiments")
        return {r["name"]: json.loads(r["meta"]) for r in cur}

    def close(self) -> None:
        self.conn.close()

    def __enter__(self) -> ResultStore:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def read_rows(db_path: Path, experiment: str | None = None) -> list[EpisodeRow]:
    """Every stored row of a results database (reports read it this way)."""
    if not Path(db_path).exists():
        raise FileNotFoundError(f"no results database at {db_path}")
    with ResultStore(db_path) as store:
        return store.rows(experiment)
