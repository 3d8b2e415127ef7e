"""Where the report reads its rows: the results database of trajgen.bench.

The only module that knows the database's layout; everything else takes EpisodeRow values.
"""

from __future__ import annotations

import sqlite3
from dataclasses import fields
from pathlib import Path
from typing import Any

from trajgen.bench.rows import EpisodeRow

__all__ = ["load_rows"]

_BOOLS = {"scripted_reference", "replanning", "executable", "git_dirty",
          "success_ground_truth", "success_model"}  # fmt: skip


def _row(record: sqlite3.Row, names: list[str]) -> EpisodeRow:
    data: dict[str, Any] = {}
    for n in names:
        v = record[n]
        data[n] = bool(v) if n in _BOOLS and v is not None else v
    return EpisodeRow(**data)


def load_rows(db: Path) -> list[EpisodeRow]:
    """Every episode row of the results database db (read only), in a stable order."""
    if not db.is_file():
        raise FileNotFoundError(f"no results database at {db}: give the file `trajgen bench` wrote")
    names = [f.name for f in fields(EpisodeRow)]
    con = sqlite3.connect(f"{db.resolve().as_uri()}?mode=ro", uri=True)
    try:
        con.row_factory = sqlite3.Row
        tables = {r[0] for r in con.execute("SELECT name FROM sqlite_master WHERE type='table'")}
        if "episodes" not in tables:
            raise ValueError(f"{db} has no 'episodes' table (tables: {', '.join(sorted(tables))})")
        cursor = con.execute(
            f"SELECT {', '.join(names)} FROM episodes "
            "ORDER BY experiment, variant, task_id, trial, seed"
        )
        return [_row(r, names) for r in cursor]
    finally:
        con.close()
