"""--executor ray: a clear error without Ray; with Ray, the same episodes on a local instance."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

from trajgen.bench import Experiment, ResultStore, Variant, run_experiment
from trajgen.bench.executors import execute
from trajgen.bench.runner import RunSettings

HAVE_RAY = importlib.util.find_spec("ray") is not None


def test_missing_ray_says_how_to_install_it(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "ray", None)  # what an absent package looks like to import
    exp = Experiment("r", ("push_can_right",), 1, (Variant(),))
    with pytest.raises(ImportError, match=r"trajgen\[ray\]"):
        next(iter(execute(exp.episodes(), RunSettings(), workers=1, executor="ray")))


def test_unknown_executor_names_the_valid_ones() -> None:
    with pytest.raises(ValueError, match="local, ray"):
        execute([], RunSettings(), workers=1, executor="dask")


@pytest.mark.slow
@pytest.mark.skipif(not HAVE_RAY, reason="Ray is not installed (pip install 'trajgen[ray]')")
def test_ray_runs_the_same_episodes_as_local_workers(tmp_path: Path) -> None:
    import ray

    exp = Experiment("r", ("push_can_right",), 1, (Variant(),))
    try:
        on_ray = run_experiment(exp, tmp_path / "ray.db", workers=1, executor="ray")
    finally:
        ray.shutdown()
    assert (on_ray.ran, on_ray.episodes, on_ray.errors) == (1, 1, 0)
    local = run_experiment(exp, tmp_path / "local.db", workers=1)
    (a,) = ResultStore(tmp_path / "ray.db").rows("r")
    (b,) = ResultStore(tmp_path / "local.db").rows("r")
    assert (a.success_ground_truth, a.turns, a.end_reason) == (
        b.success_ground_truth, b.turns, b.end_reason,
    )  # fmt: skip
    assert on_ray.per_task == local.per_task
    assert run_experiment(exp, tmp_path / "ray.db", workers=1, executor="ray").ran == 0
