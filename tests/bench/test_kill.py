"""SIGKILL a real `trajgen bench` mid-run, rerun it: nothing lost, nothing counted twice."""

from __future__ import annotations

import json
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest

TASKS = "pick_rightmost_can,push_can_right"


def _bench(db: Path, workers: int) -> list[str]:
    return [
        sys.executable, "-c", "from trajgen.cli import main; main()", "bench", "--tasks", TASKS,
        "--trials", "1", "--llm", "reference", "--db", str(db), "--workers", str(workers),
        "--json", "--video", "none",
    ]  # fmt: skip


def _rows(db: Path) -> int:
    if not db.exists():
        return 0
    conn = sqlite3.connect(db, timeout=10)
    try:
        return int(conn.execute("SELECT count(*) FROM episodes").fetchone()[0])
    except sqlite3.OperationalError:
        return 0
    finally:
        conn.close()


def _descendants(pid: int) -> set[int]:
    found: set[int] = set()
    for path in Path(f"/proc/{pid}/task").glob("*/children"):
        for child in path.read_text().split():
            found |= {int(child), *_descendants(int(child))}
    return found


@pytest.mark.slow
def test_sigkill_mid_run_then_rerun_gives_one_row_per_episode(tmp_path: Path) -> None:
    db = tmp_path / "bench.db"
    proc = subprocess.Popen(_bench(db, 1), stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 120
    while _rows(db) < 1 and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.2)
    assert _rows(db) == 1, "the first episode never finished"
    children = _descendants(proc.pid)
    assert children, "the bench had no worker running"
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    gone_by = time.monotonic() + 15
    while any(Path(f"/proc/{c}").exists() for c in children) and time.monotonic() < gone_by:
        time.sleep(0.2)
    alive = [c for c in children if Path(f"/proc/{c}").exists()]
    for c in alive:
        os.kill(c, signal.SIGKILL)
    assert not alive, "workers outlived the killed bench"

    rerun = subprocess.run(_bench(db, 2), capture_output=True, text=True, timeout=180, check=True)
    summary = json.loads(rerun.stdout)
    assert (summary["skipped"], summary["ran"], summary["episodes"]) == (1, 1, 2)
    conn = sqlite3.connect(db)
    keys = conn.execute("SELECT experiment, variant, task_id, trial, seed FROM episodes").fetchall()
    assert len(keys) == len(set(keys)) == 2
    paths = [p for (p,) in conn.execute("SELECT record_path FROM episodes")]
    assert all((db.parent / p).is_file() for p in paths)
    conn.close()

    again = json.loads(
        subprocess.run(_bench(db, 2), capture_output=True, text=True, check=True).stdout
    )
    assert again["ran"] == 0 and again["per_task_variant"] == summary["per_task_variant"]
    assert all(rate == 1.0 for rate in again["per_task"].values())
