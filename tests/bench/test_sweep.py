"""Real reference episodes through the local workers into the database, resumed on rerun."""

from __future__ import annotations

from pathlib import Path

import pytest

from trajgen.agent import load_record
from trajgen.bench import Experiment, ResultStore, Variant, run_experiment
from trajgen.bench.failures import printed_boxes

TASKS = ("pick_rightmost_can", "push_can_right")


def test_sweep_stores_rows_and_records_then_skips_them(tmp_path: Path) -> None:
    db = tmp_path / "bench.db"
    exp = Experiment("smoke", TASKS, 1, (Variant(),))
    first = run_experiment(exp, db, workers=2)
    assert (first.ran, first.skipped, first.episodes, first.expected) == (2, 0, 2, 2)
    with ResultStore(db) as store:
        rows = store.rows("smoke")
    assert sorted(r.task_id for r in rows) == sorted(TASKS)
    for row in rows:
        assert row.scripted_reference and row.llm == f"reference:{row.task_id}"
        assert row.success_ground_truth is True and row.failure_category is None
        assert row.error_class is None and row.executable and row.turns >= 1
        assert row.cost_usd == 0.0 and row.wall_s > 0 and row.git_commit
        assert row.record_path is not None and row.video_path is None
        record = load_record(db.parent / row.record_path)
        assert (record.task_id, record.trial, record.seed) == (row.task_id, 0, 0)
        outputs = [b.output for t in record.attempts[-1].turns for b in t.blocks]
        assert any(printed_boxes(o) for o in outputs)
    second = run_experiment(exp, db, workers=2)
    assert (second.ran, second.skipped, second.episodes) == (0, 2, 2)
    assert second.per_task_variant == first.per_task_variant
    with ResultStore(db) as store:
        assert store.rows("smoke") == rows


def test_a_crashing_episode_is_stored_with_its_error_class_as_not_run(tmp_path: Path) -> None:
    db = tmp_path / "bench.db"
    exp = Experiment("crash", ("no_such_task",), 1, (Variant(),))
    summary = run_experiment(exp, db, workers=1)
    # it crashed before the model answered: not run, so no failure of the model
    assert (summary.episodes, summary.failed, summary.errors, summary.not_run) == (1, 0, 1, 1)
    assert summary.scripted_success_rate is None
    (row,) = ResultStore(db).rows("crash")
    assert row.error_class == "UnknownNameError" and row.success_ground_truth is None
    assert row.failure_category == "unclassifiable" and row.record_path is None
    error_files = list((tmp_path / "bench-artifacts").rglob("*.error.txt"))
    assert len(error_files) == 1 and "valid tasks" in error_files[0].read_text()
    assert run_experiment(exp, db, workers=1).ran == 0
    assert run_experiment(exp, db, workers=1, retry_errors=True).ran == 1


class _StopAfterOneRow:
    """An observer that presses Ctrl-C once the first row is stored."""

    def begin(self, experiment: Experiment, total: int, skipped: int) -> None:
        self.rows = 0

    def event(self, event: object) -> None:
        pass

    def stored(self, row: object) -> None:
        self.rows += 1
        raise KeyboardInterrupt

    def end(self) -> None:
        pass


def test_ctrl_c_keeps_the_stored_rows_counted_and_a_rerun_runs_the_rest(tmp_path: Path) -> None:
    db = tmp_path / "bench.db"
    exp = Experiment("stop", ("no_such_task", "no_such_task_either"), 1, (Variant(),))
    stopped = run_experiment(exp, db, workers=1, observer=_StopAfterOneRow())
    assert stopped.interrupted and stopped.ran == 1
    assert len(ResultStore(db).rows("stop")) == 1
    again = run_experiment(exp, db, workers=1)
    assert (again.interrupted, again.ran, again.skipped) == (False, 1, 1)


@pytest.mark.slow
def test_episodes_sharing_a_worker_give_the_same_rows_and_records(tmp_path: Path) -> None:
    tasks = ("pick_rightmost_can", "push_can_right", "place_apple_in_bowl")
    exp = Experiment("shared", tasks, 1, (Variant(),))
    alone = run_experiment(exp, tmp_path / "alone.db", workers=3)
    shared = run_experiment(exp, tmp_path / "shared.db", workers=1, per_worker=3)
    assert (shared.ran, shared.episodes, shared.errors) == (3, 3, 0)
    assert shared.per_task_variant == alone.per_task_variant
    with ResultStore(tmp_path / "alone.db") as a, ResultStore(tmp_path / "shared.db") as b:
        rows_a = {r.task_id: r for r in a.rows("shared")}
        rows_b = {r.task_id: r for r in b.rows("shared")}
    assert sorted(rows_b) == sorted(tasks)
    for task in tasks:
        ra, rb = rows_a[task], rows_b[task]
        assert (ra.success_ground_truth, ra.turns, ra.end_reason, ra.failure_category) == (
            rb.success_ground_truth, rb.turns, rb.end_reason, rb.failure_category,
        )  # fmt: skip
        assert ra.record_path is not None and rb.record_path is not None
        ga = load_record(tmp_path / ra.record_path).attempts[-1].ground_truth
        gb = load_record(tmp_path / rb.record_path).attempts[-1].ground_truth
        assert ga is not None and gb is not None
        assert (ga.success, ga.reason, ga.measured) == (gb.success, gb.reason, gb.measured)
