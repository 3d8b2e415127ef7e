"""The results database: one row per key, round trips, WAL, migration of older files."""

from __future__ import annotations

import dataclasses
import sqlite3
from pathlib import Path

import pytest

from trajgen.bench import EpisodeRow, ResultStore, artifacts_dir, read_rows
from trajgen.bench.store import write_atomic


def _row(**changes: object) -> EpisodeRow:
    row = EpisodeRow(
        experiment="e", variant="v", task_id="push_can_right", trial=0, seed=0,
        llm="reference:push_can_right", scripted_reference=True, method="zero_shot",
        prompt_variant="main", replanning=True, success_ground_truth=True, success_model=None,
        executable=True, failure_category=None, end_reason="model_judged_success", attempts=1,
        turns=2, prompt_tokens=10, cached_tokens=3, completion_tokens=5, cost_usd=None,
        wall_s=1.5, error_class=None, git_commit="abc", git_dirty=False,
        record_path="x.json", video_path=None,
    )  # fmt: skip
    return dataclasses.replace(row, **changes)  # type: ignore[arg-type]


def test_insert_round_trips_and_a_key_counts_once(tmp_path: Path) -> None:
    db = tmp_path / "r.db"
    first = _row(success_model=False, git_dirty=None)
    with ResultStore(db) as store:
        assert store.insert(first)
        assert not store.insert(_row(success_ground_truth=False))
        assert store.insert(_row(trial=1, perception="ground-truth"))
        keys = {("e", "v", "push_can_right", t, 0) for t in (0, 1)}
        assert store.finished("e") == keys
        assert store.finished("other") == set()
    rows = read_rows(db)
    assert rows[0] == first
    assert rows[1].perception == "ground-truth"
    assert isinstance(rows[0].executable, bool)
    conn = sqlite3.connect(db)
    assert conn.execute("PRAGMA journal_mode").fetchone()[0] == "wal"


def test_delete_errors_only_forgets_crashed_rows(tmp_path: Path) -> None:
    with ResultStore(tmp_path / "r.db") as store:
        store.insert(_row())
        store.insert(_row(trial=1, error_class="KeyError", success_ground_truth=None))
        assert store.delete_errors("e") == 1
        assert [r.trial for r in store.rows("e")] == [0]


def test_a_database_without_newer_columns_gains_them(tmp_path: Path) -> None:
    db = tmp_path / "old.db"
    with ResultStore(db) as store:
        store.insert(_row())
    conn = sqlite3.connect(db)
    conn.execute("ALTER TABLE episodes DROP COLUMN perception")
    conn.commit()
    conn.close()
    assert read_rows(db)[0].perception == "camera"


def test_missing_database_is_an_error_not_an_empty_one(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError):
        read_rows(tmp_path / "none.db")
    assert not (tmp_path / "none.db").exists()


def test_artifacts_live_beside_the_database(tmp_path: Path) -> None:
    assert artifacts_dir(tmp_path / "bench.db") == tmp_path / "bench-artifacts"
    target = tmp_path / "a" / "b.json"
    write_atomic(target, b"{}")
    write_atomic(target, b"[1]")
    assert target.read_bytes() == b"[1]"
    assert [p.name for p in target.parent.iterdir()] == ["b.json"]
