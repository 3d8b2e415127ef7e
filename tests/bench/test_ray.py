"""--executor ray: a clear error without Ray; with Ray, the same episodes on a local instance
and on a two-node cluster the test starts (a head and a second node on 127.0.0.1)."""

from __future__ import annotations

import importlib.util
import itertools
import sys
import time
import warnings
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from fakes.ray_cluster import RAY_ENV, alive_nodes, check_driver_auth, local_cluster
from trajgen.bench import Experiment, ResultStore, Variant, run_experiment
from trajgen.bench.executors import execute
from trajgen.bench.runner import RunSettings
from trajgen.llm.limits import RateLimits, SharedLimiter

HAVE_RAY = importlib.util.find_spec("ray") is not None


def _private_ray(monkeypatch: pytest.MonkeyPatch) -> None:
    """Ray's settings for a test's own instance, set before any ray.init of the test: so
    that no test leaves Ray's token authentication on in the process (fakes.ray_cluster
    says how that loses a later driver's objects)."""
    for k, v in RAY_ENV.items():
        monkeypatch.setenv(k, v)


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
def test_ray_runs_the_same_episodes_as_local_workers(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import ray

    _private_ray(monkeypatch)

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


@pytest.fixture(scope="module")
def two_node_cluster() -> Iterator[str]:
    """A Ray head and a second node with one CPU each on 127.0.0.1, shared by this module's
    tests (starting one takes 20-40 s); stopped whatever happens."""
    with pytest.MonkeyPatch.context() as mp:
        _private_ray(mp)
        check_driver_auth()
        with local_cluster(nodes=2, cpus=1) as address:
            yield address


@pytest.mark.slow
@pytest.mark.skipif(not HAVE_RAY, reason="Ray is not installed (pip install 'trajgen[ray]')")
def test_a_two_node_ray_cluster_gives_the_rows_of_local_workers(
    two_node_cluster: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import ray

    _private_ray(monkeypatch)

    def node_after_a_while() -> str:  # defined here: sent by value, not imported by name
        time.sleep(2.0)
        return str(ray.get_runtime_context().get_node_id())

    exp = Experiment("r2", ("push_can_right", "pick_rightmost_can"), 1, (Variant(),))
    ray.init(address=two_node_cluster, log_to_driver=False, include_dashboard=False)
    try:
        assert alive_nodes(ray, 2, 180.0) == 2
        assert sum(n["Resources"].get("CPU", 0) for n in ray.nodes() if n["Alive"]) == 2
        # two one-CPU tasks at once can only run on two different nodes
        where = ray.remote(num_cpus=1)(node_after_a_while)
        assert len(set(ray.get([where.remote(), where.remote()]))) == 2
        on_ray = run_experiment(
            exp, tmp_path / "ray.db", workers=2, executor="ray", ray_address=two_node_cluster
        )
        died = [p.read_text() for p in (tmp_path / "ray-artifacts").rglob("*.error.txt")]
        # the driver is alive, so its objects cannot have lost their owner: a bug, not load
        assert not any("OwnerDiedError" in d for d in died), died
        if on_ray.errors:  # a node declared dead (starved of CPU by other work) loses its
            # task: resume, as a user would (--retry-errors); an error of the code's recurs
            warnings.warn(f"a Ray task was lost, resumed: {died}", stacklevel=1)
            on_ray = run_experiment(
                exp, tmp_path / "ray.db", workers=2, executor="ray",
                ray_address=two_node_cluster, retry_errors=True,
            )  # fmt: skip
    finally:
        ray.shutdown()
    stored = ResultStore(tmp_path / "ray.db").rows("r2")
    assert (on_ray.episodes, on_ray.errors) == (2, 0), [  # what went wrong, and before
        (r.task_id, r.end_reason, r.error_class, r.record_path) for r in stored
    ] + died
    local = run_experiment(exp, tmp_path / "local.db", workers=2)
    rows = {
        name: {(r.task_id, r.trial): r for r in ResultStore(tmp_path / f"{name}.db").rows("r2")}
        for name in ("ray", "local")
    }
    assert sorted(rows["ray"]) == sorted(rows["local"]) and len(rows["ray"]) == 2
    for key, a in rows["ray"].items():
        b = rows["local"][key]
        assert (a.success_ground_truth, a.success_model, a.turns, a.end_reason) == (
            b.success_ground_truth, b.success_model, b.turns, b.end_reason,
        )  # fmt: skip
    assert on_ray.per_task == local.per_task


Spans = list[tuple[float, float, int]]
"""Per request: when its permit was granted and when it was released (time.time(), s),
and the tokens it settled."""


def _two_nodes_take(ray: Any, path: Path, key: str, limits: RateLimits, used: int) -> Spans:
    """Five requests from each of two one-CPU Ray tasks at once (so on the two nodes), all
    through one SharedLimiter file; their spans, sorted by grant."""

    def take(n: int) -> tuple[str, Spans]:  # defined here: sent by value, not imported by name
        limiter = SharedLimiter(path, key, limits)
        spans = []
        for _ in range(n):
            with limiter.request(estimate_tokens=0) as permit:
                granted = time.time()
                time.sleep(0.1)
                permit.settle(used)
                spans.append((granted, time.time(), used))
        return str(ray.get_runtime_context().get_node_id()), spans

    task = ray.remote(num_cpus=1)(take)
    (node_a, a), (node_b, b) = ray.get([task.remote(5), task.remote(5)])
    assert node_a != node_b
    return sorted(a + b)


@pytest.mark.slow
@pytest.mark.skipif(not HAVE_RAY, reason="Ray is not installed (pip install 'trajgen[ray]')")
def test_the_shared_rate_limits_hold_across_two_nodes(
    two_node_cluster: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The limits file of a sweep (beside its database; the nodes of one machine share its
    file system) holds requests in flight, requests per minute and tokens per minute for
    the two nodes together; limits kept per node would let both send at once."""
    import ray

    _private_ray(monkeypatch)
    path = tmp_path / "limits.sqlite"
    ray.init(address=two_node_cluster, log_to_driver=False, include_dashboard=False)
    try:
        assert alive_nodes(ray, 2, 180.0) == 2
        # one in flight, 120 a minute: none overlaps, 2 a second at most
        rpm = _two_nodes_take(ray, path, "rpm", RateLimits(1, 120.0), used=0)
        # 600 tokens a minute (10 a s; the bucket holds 10 s worth): 18 tokens each
        tpm = _two_nodes_take(ray, path, "tpm", RateLimits(tokens_per_minute=600.0), used=18)
    finally:
        ray.shutdown()
    for (_, released, _), (granted, _, _) in itertools.pairwise(rpm):
        assert granted > released  # the next request starts after the last one ended
    starts = [g for g, _, _ in rpm]
    # the bucket holds one second's worth (2): grant k waits for k - 1 refills of 0.5 s
    # from the bucket's first take, just before grant 0 (one refill of slack for that)
    for k in range(1, len(starts)):
        assert starts[k] - starts[0] >= (k - 2) * 0.5, [round(t - starts[0], 2) for t in starts]
    # a grant needs the bucket's 100 tokens plus 10 a s to cover what the earlier ones
    # used, less the one the other node may not have settled yet
    for k in range(1, len(tpm)):
        need_s = (sum(u for _, _, u in tpm[:k]) - 18 - 100) / 10.0
        assert tpm[k][0] - tpm[0][0] >= need_s - 0.5, [round(g - tpm[0][0], 2) for g, *_ in tpm]
