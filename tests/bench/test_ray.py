"""--executor ray: a clear error without Ray; with Ray, the same episodes on a local instance
and on a two-node cluster the test starts (a head and a second node on 127.0.0.1)."""

from __future__ import annotations

import contextlib
import importlib.util
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import warnings
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from trajgen.bench import Experiment, ResultStore, Variant, run_experiment
from trajgen.bench.executors import execute
from trajgen.bench.runner import RunSettings

HAVE_RAY = importlib.util.find_spec("ray") is not None

_RAY_ENV = {
    "RAY_AUTH_MODE": "disabled",  # private instances on 127.0.0.1 of these tests only
    "RAY_USAGE_STATS_ENABLED": "0",
    "RAY_DISABLE_DOCKER_CPU_WARNING": "1",
}


def _private_ray(monkeypatch: pytest.MonkeyPatch) -> None:
    """Ray's settings for a test's own instance, set before any ray.init of the test.

    A ray.init() that starts a local instance with RAY_AUTH_MODE unset turns token
    authentication on for the rest of the process (os.environ and Ray's cached config,
    both kept after ray.shutdown()); a driver in that state that later joins a cluster
    without authentication refuses the cluster's calls to it, and Ray reports the
    driver's own objects as OwnerDiedError. Setting the mode first keeps it off."""
    for k, v in _RAY_ENV.items():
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


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _group_alive(pgid: int) -> bool:
    """Whether a live (not zombie) process of process group pgid is left."""
    for stat in Path("/proc").glob("[0-9]*/stat"):
        with contextlib.suppress(OSError, IndexError, ValueError):
            fields = stat.read_text().rsplit(")", 1)[1].split()
            if int(fields[2]) == pgid and fields[0] != "Z":
                return True
    return False


def _stop(proc: subprocess.Popen[bytes]) -> None:
    """End a `ray start --block` and every process it started (its own session)."""
    for sig, wait_s in ((signal.SIGTERM, 15.0), (signal.SIGKILL, 10.0)):
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(proc.pid, sig)
        deadline = time.monotonic() + wait_s
        while time.monotonic() < deadline:
            if not _group_alive(proc.pid):
                break
            time.sleep(0.2)
        else:
            continue
        break
    with contextlib.suppress(subprocess.TimeoutExpired):
        proc.wait(timeout=5.0)


@pytest.fixture
def two_node_cluster(monkeypatch: pytest.MonkeyPatch) -> Iterator[str]:
    """A Ray head and a second node, each in its own session with one CPU, on free
    ports of 127.0.0.1; both are stopped (their process groups) whatever happens."""
    from ray._raylet import AuthenticationMode, get_authentication_mode

    ray_cli = shutil.which("ray") or str(Path(sys.executable).with_name("ray"))
    _private_ray(monkeypatch)
    if get_authentication_mode() != AuthenticationMode.DISABLED:
        raise RuntimeError(
            "this process has Ray's token authentication on (an earlier ray.init() started "
            "a local instance without RAY_AUTH_MODE=disabled; Ray keeps the mode after "
            "ray.shutdown()), so its driver would refuse the cluster's calls"
        )
    env = dict(os.environ)
    temp = tempfile.mkdtemp(prefix="trj-ray-")  # short: Ray's socket paths have a limit
    port = _free_port()
    common = ["--block", "--node-ip-address=127.0.0.1", "--num-cpus=1", "--disable-usage-stats"]
    procs: list[subprocess.Popen[bytes]] = []
    logs = Path(temp) / "start.log"
    try:
        with logs.open("ab") as log:
            procs.append(subprocess.Popen(
                [ray_cli, "start", "--head", f"--port={port}", f"--temp-dir={temp}",
                 "--include-dashboard=false", f"--dashboard-port={_free_port()}",
                 f"--dashboard-agent-listen-port={_free_port()}", *common],
                env=env, stdout=log, stderr=log, start_new_session=True,
            ))  # fmt: skip
            _wait_for_port(port, 180.0, procs[0], logs)
            procs.append(subprocess.Popen(
                [ray_cli, "start", f"--address=127.0.0.1:{port}",
                 f"--dashboard-agent-listen-port={_free_port()}", *common],
                env=env, stdout=log, stderr=log, start_new_session=True,
            ))  # fmt: skip
        yield f"127.0.0.1:{port}"
    finally:
        for p in reversed(procs):
            _stop(p)
        shutil.rmtree(temp, ignore_errors=True)


def _wait_for_port(port: int, timeout_s: float, proc: subprocess.Popen[bytes], log: Path) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise RuntimeError(f"ray start exited ({proc.returncode}): {log.read_text()[-2000:]}")
        with socket.socket() as s:
            s.settimeout(1.0)
            if s.connect_ex(("127.0.0.1", port)) == 0:
                return
        time.sleep(0.5)
    raise RuntimeError(f"the Ray head did not listen on {port} within {timeout_s} s")


def _alive_nodes(ray: Any, want: int, timeout_s: float) -> int:
    deadline = time.monotonic() + timeout_s
    alive = 0
    while time.monotonic() < deadline:
        alive = sum(1 for n in ray.nodes() if n["Alive"])
        if alive >= want:
            break
        time.sleep(1.0)
    return alive


@pytest.mark.slow
@pytest.mark.skipif(not HAVE_RAY, reason="Ray is not installed (pip install 'trajgen[ray]')")
def test_a_two_node_ray_cluster_gives_the_rows_of_local_workers(
    two_node_cluster: str, tmp_path: Path
) -> None:
    import ray

    def node_after_a_while() -> str:  # defined here: sent by value, not imported by name
        time.sleep(2.0)
        return str(ray.get_runtime_context().get_node_id())

    exp = Experiment("r2", ("push_can_right", "pick_rightmost_can"), 1, (Variant(),))
    ray.init(address=two_node_cluster, log_to_driver=False, include_dashboard=False)
    try:
        assert _alive_nodes(ray, 2, 180.0) == 2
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
