"""A sweep whose episodes in flight would not fit in memory is refused before it starts."""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from trajgen.bench.memory import EPISODE_MB, WORKER_MB, available_mb, check_memory, estimate_mb
from trajgen.cli.app import app
from trajgen.errors import InvalidValueError


def test_the_estimate_is_a_base_per_worker_and_a_share_per_episode() -> None:
    assert estimate_mb(2, 8) == 2 * WORKER_MB + 16 * EPISODE_MB
    assert estimate_mb(3, 1) < estimate_mb(3, 2)


def test_what_fits_passes_and_what_does_not_names_the_most_that_fits() -> None:
    check_memory(2, 4, available=estimate_mb(2, 4) / 0.9 + 1)
    with pytest.raises(InvalidValueError) as caught:
        check_memory(2, 100, available=16 * 1024)
    text = str(caught.value)
    most = int((0.9 * 16 * 1024 / 2 - WORKER_MB) // EPISODE_MB)
    assert "2 workers x 100 episodes" in text and f"--per-worker {most} fits" in text
    check_memory(2, most, available=16 * 1024)  # the advice holds
    with pytest.raises(InvalidValueError, match="fewer --workers"):
        check_memory(4, 1, available=1024)


def test_available_memory_is_read_from_the_kernel(tmp_path: Path) -> None:
    meminfo = tmp_path / "meminfo"
    meminfo.write_text("MemTotal:       24000000 kB\nMemAvailable:   2048000 kB\n")
    assert available_mb(meminfo) == 2000.0
    assert available_mb(tmp_path / "missing") is None
    assert (available_mb() or 0.0) > 0.0  # this machine's


def test_bench_refuses_a_per_worker_beyond_memory_before_running(tmp_path: Path) -> None:
    db = tmp_path / "b.db"
    result = CliRunner().invoke(
        app, ["bench", "--tasks", "push_can_right", "--trials", "1", "--llm", "reference",
              "--workers", "2", "--per-worker", "100000", "--db", str(db)],
    )  # fmt: skip
    assert result.exit_code == 2, result.output
    assert "--per-worker" in result.output and "GB" in result.output
    assert not db.exists()
