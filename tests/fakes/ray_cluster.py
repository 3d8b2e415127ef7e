"""A Ray cluster of several nodes on this machine, for tests and benchmarks: a head and
nodes - 1 more, each a `ray start --block` in its own session on 127.0.0.1 with its own
free ports and `cpus` CPUs, all stopped (their process groups) when the block ends.

Ray's settings for such a private cluster are RAY_ENV; the driver (this process) must
have them in os.environ before its first ray.init (tests: monkeypatch.setenv), because
a ray.init() that starts a local instance with RAY_AUTH_MODE unset turns Ray's token
authentication on for the rest of the process (os.environ and Ray's cached config, both
kept after ray.shutdown()), and a driver in that state refuses the calls of a cluster
without authentication: Ray then reports the driver's own objects as OwnerDiedError.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

__all__ = ["RAY_ENV", "alive_nodes", "check_driver_auth", "local_cluster"]

RAY_ENV = {
    "RAY_AUTH_MODE": "disabled",  # a private cluster on 127.0.0.1 of its test or benchmark
    "RAY_USAGE_STATS_ENABLED": "0",
    "RAY_DISABLE_DOCKER_CPU_WARNING": "1",
}


def check_driver_auth() -> None:
    """Raise if this process has Ray's token authentication on (see the module's text)."""
    from ray._raylet import AuthenticationMode, get_authentication_mode

    if get_authentication_mode() != AuthenticationMode.DISABLED:
        raise RuntimeError(
            "this process has Ray's token authentication on (an earlier ray.init() started "
            "a local instance without RAY_AUTH_MODE=disabled; Ray keeps the mode after "
            "ray.shutdown()), so its driver would refuse the cluster's calls"
        )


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


@contextlib.contextmanager
def local_cluster(nodes: int = 2, cpus: int = 1) -> Iterator[str]:
    """Start the cluster; yields the head's address ("127.0.0.1:PORT"). The nodes may
    still be joining: alive_nodes waits for them."""
    if nodes < 1 or cpus < 1:
        raise ValueError(f"a cluster needs nodes >= 1 and cpus >= 1; got {nodes}, {cpus}")
    ray_cli = shutil.which("ray") or str(Path(sys.executable).with_name("ray"))
    env = {**os.environ, **RAY_ENV}
    temp = tempfile.mkdtemp(prefix="trj-ray-")  # short: Ray's socket paths have a limit
    port = _free_port()
    common = ["--block", "--node-ip-address=127.0.0.1", f"--num-cpus={cpus}",
              "--disable-usage-stats"]  # fmt: skip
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
            for _ in range(nodes - 1):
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


def alive_nodes(ray: Any, want: int, timeout_s: float) -> int:
    """The cluster's live nodes, once want of them are (or timeout_s has passed)."""
    deadline = time.monotonic() + timeout_s
    alive = 0
    while time.monotonic() < deadline:
        alive = sum(1 for n in ray.nodes() if n["Alive"])
        if alive >= want:
            break
        time.sleep(1.0)
    return alive
