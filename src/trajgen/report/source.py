"""Where the report reads its rows: the results database of trajgen.bench.

The only module that knows where rows come from; everything else takes EpisodeRow values.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from trajgen.bench import ResultStore, read_rows
from trajgen.bench.rows import EpisodeRow

__all__ = ["load_meta", "load_rows"]


def load_rows(db: Path) -> list[EpisodeRow]:
    """Every episode row of the results database db, sorted by experiment, variant, task,
    trial and seed (workers finish in any order; the report must not depend on it)."""
    rows = read_rows(db)
    return sorted(rows, key=lambda r: (r.experiment, r.variant, r.task_id, r.trial, r.seed))


def load_meta(db: Path) -> dict[str, dict[str, Any]]:
    """What the results database keeps about each experiment beside its rows (notes such
    as --attempts overriding a preset, the figures of preset paper), by experiment."""
    with ResultStore(db) as store:
        return store.meta()
