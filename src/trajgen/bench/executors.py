"""Where episodes run: local worker processes (default) or a Ray cluster (optional extra).

An executor takes episode specs and yields events as they happen: Started (a worker
took the episode), Finished (its result), Retried (its worker died; it runs again).
Only the caller writes to the database, so a worker that dies loses only the episodes
it was running, never a finished one.

Local workers are fresh interpreters (no forked MuJoCo or rendering state, and no
re-import of the caller's main module), each running up to per_worker episodes at once
in threads (an episode mostly waits for its model, and MuJoCo steps without holding the
GIL; every episode has its own world, renderers and sandbox worker), asked to die with
their parent (PR_SET_PDEATHSIG), in their own session so Ctrl-C at the terminal reaches
only the parent, which decides what stops. A worker that dies mid-episode is
replaced and its episodes retried; after MAX_WORKER_DEATHS deaths on the same episode
it is stored as crashed with error class "WorkerDiedError".
"""

from __future__ import annotations

import contextlib
import ctypes
import importlib
import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from collections import deque
from collections.abc import Iterator, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from multiprocessing.connection import Connection, wait
from pathlib import Path
from typing import Any

from trajgen.bench.experiment import BenchEpisode
from trajgen.bench.runner import EpisodeResult, RunSettings, crashed_row, run_spec
from trajgen.errors import HarnessError, InvalidValueError

__all__ = [
    "EXECUTORS",
    "MAX_WORKER_DEATHS",
    "Event",
    "Finished",
    "Retried",
    "Started",
    "execute",
]

EXECUTORS = ("local", "ray")
MAX_WORKER_DEATHS = 2
_PR_SET_PDEATHSIG = 1


@dataclass(frozen=True)
class Started:
    spec: BenchEpisode


@dataclass(frozen=True)
class Finished:
    result: EpisodeResult


@dataclass(frozen=True)
class Retried:
    spec: BenchEpisode
    reason: str


Event = Started | Finished | Retried


class WorkerDiedError(HarnessError, RuntimeError):
    """A worker process ended while running an episode."""


def _die_with_parent() -> None:
    with contextlib.suppress(OSError, AttributeError):
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)


def worker_main(fd: int, parent_pid: int, concurrency: int = 1) -> None:
    """A local worker: receive (spec, settings) pairs, run up to concurrency of them at
    once (threads: an episode mostly waits for its model, and MuJoCo steps without the
    GIL), send each result when it is done; after None or EOF, finish the running ones."""
    _die_with_parent()
    if os.getppid() != parent_pid:
        return
    conn = Connection(fd)
    sending = threading.Lock()

    def run(spec: BenchEpisode, settings: RunSettings) -> None:
        result = run_spec(spec, settings)
        with sending, contextlib.suppress(OSError):
            conn.send(result)

    with ThreadPoolExecutor(max_workers=concurrency, thread_name_prefix="episode") as pool:
        while True:
            try:
                message = conn.recv()
            except (EOFError, OSError):
                return
            if message is None:
                break
            pool.submit(run, *message)


_BOOTSTRAP = (
    "import json, sys; sys.path[:0] = json.loads(sys.argv[1]); "
    "from trajgen.bench.executors import worker_main; "
    "worker_main(int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4]))"
)


@dataclass
class _Worker:
    proc: subprocess.Popen[bytes]
    conn: Connection
    running: list[BenchEpisode] = field(default_factory=list)


def _start_worker(concurrency: int) -> _Worker:
    """A fresh interpreter in its own session (Ctrl-C at the terminal does not reach it)."""
    ours, theirs = socket.socketpair()
    paths = [p for p in sys.path if p and Path(p).is_dir()]
    try:
        proc = subprocess.Popen(
            [
                sys.executable,
                "-c",
                _BOOTSTRAP,
                json.dumps(paths),
                str(theirs.fileno()),
                str(os.getpid()),
                str(concurrency),
            ],
            pass_fds=(theirs.fileno(),),
            stdin=subprocess.DEVNULL,
            start_new_session=True,
        )
    finally:
        theirs.close()
    return _Worker(proc, Connection(ours.detach()))


def _stop(workers: Sequence[_Worker], *, graceful: bool) -> None:
    if graceful:
        for w in workers:
            with contextlib.suppress(OSError):
                w.conn.send(None)
        deadline = time.monotonic() + 5.0
        for w in workers:
            with contextlib.suppress(subprocess.TimeoutExpired):
                w.proc.wait(max(0.0, deadline - time.monotonic()))
    for w in workers:
        if w.proc.poll() is None:
            w.proc.kill()
            w.proc.wait(5.0)
        w.conn.close()


def _died(spec: BenchEpisode, reason: str) -> EpisodeResult:
    exc = WorkerDiedError(reason)
    return EpisodeResult(spec, crashed_row(spec, exc, 0.0), None, None, reason)


def local_events(
    specs: Sequence[BenchEpisode], settings: RunSettings, workers: int, per_worker: int = 1
) -> Iterator[Event]:
    """Run specs on `workers` local processes, each running up to per_worker episodes at
    once; yields events until all have finished. A worker that dies takes its running
    episodes with it: each is retried (or stored as crashed after MAX_WORKER_DEATHS)."""
    todo: deque[BenchEpisode] = deque(specs)
    deaths: dict[tuple[str, str, str, int, int], int] = {}
    n_procs = min(workers, -(-len(todo) // per_worker))
    pool = [_start_worker(per_worker) for _ in range(n_procs)]
    remaining = len(todo)
    graceful = False
    try:
        while remaining:
            for w in pool:
                while len(w.running) < per_worker and todo:
                    spec = todo.popleft()
                    w.running.append(spec)
                    with contextlib.suppress(OSError):  # a dead worker is handled below
                        w.conn.send((spec, settings))
                    yield Started(spec)
            ready = wait([w.conn for w in pool])
            for i, w in enumerate(list(pool)):
                if w.conn not in ready:
                    continue
                try:
                    result: EpisodeResult | None = w.conn.recv()
                except (EOFError, OSError):
                    result = None
                if result is not None:
                    w.running = [s for s in w.running if s.key != result.spec.key]
                    remaining -= 1
                    yield Finished(result)
                    continue
                with contextlib.suppress(subprocess.TimeoutExpired):
                    w.proc.wait(5.0)
                code = w.proc.poll()
                w.conn.close()
                pool[i] = _start_worker(per_worker)
                reason = f"worker process ended with exit code {code} during the episode"
                for spec in reversed(w.running):
                    deaths[spec.key] = deaths.get(spec.key, 0) + 1
                    if deaths[spec.key] >= MAX_WORKER_DEATHS:
                        remaining -= 1
                        yield Finished(_died(spec, reason))
                    else:
                        todo.appendleft(spec)
                        yield Retried(spec, reason)
        graceful = True
    finally:
        _stop(pool, graceful=graceful)


def _import_ray() -> Any:
    try:
        ray = importlib.import_module("ray")
    except ImportError:
        raise ImportError(
            "--executor ray needs Ray: pip install 'trajgen[ray]' (or pip install ray); "
            "the default --executor local needs nothing extra"
        ) from None
    return ray


def ray_events(
    specs: Sequence[BenchEpisode],
    settings: RunSettings,
    workers: int,
    address: str | None = None,
    per_worker: int = 1,
) -> Iterator[Event]:
    """Run specs as Ray tasks on the cluster at address (None = start a local one, or join
    RAY_ADDRESS), each asking 1 / per_worker CPU (so per_worker episodes share a core while
    they wait for the model). Results come back to this process, which writes them.

    A local instance started here with RAY_AUTH_MODE unset turns Ray's token
    authentication on for the rest of this process (Ray keeps it after ray.shutdown()):
    in a later run in the same process on a cluster without authentication, this driver
    refuses the cluster's calls and Ray reports the episodes' results as OwnerDiedError.
    Set RAY_AUTH_MODE before the first run, or run each cluster's sweep in its own
    process."""
    ray = _import_ray()
    if not ray.is_initialized():
        ray.init(
            address=address,
            include_dashboard=False,
            log_to_driver=False,
            **({} if address else {"num_cpus": workers}),
        )
    task = ray.remote(num_cpus=1 / per_worker, max_retries=MAX_WORKER_DEATHS - 1)(run_spec)
    pending = {task.remote(s, settings): s for s in specs}
    slots = workers * per_worker
    for s in list(pending.values())[:slots]:
        yield Started(s)
    started = min(slots, len(pending))
    order = list(pending.values())
    try:
        while pending:
            done, _ = ray.wait(list(pending), num_returns=1)
            for ref in done:
                spec = pending.pop(ref)
                try:
                    result = ray.get(ref)
                except ray.exceptions.RayError as exc:
                    result = _died(spec, f"the Ray task failed: {type(exc).__name__}: {exc}")
                yield Finished(result)
                if started < len(order):
                    yield Started(order[started])
                    started += 1
    finally:
        for ref in pending:
            with contextlib.suppress(Exception):
                ray.cancel(ref, force=True)


def execute(
    specs: Sequence[BenchEpisode],
    settings: RunSettings,
    *,
    workers: int,
    executor: str = "local",
    ray_address: str | None = None,
    per_worker: int = 1,
) -> Iterator[Event]:
    """Events of running specs on the chosen executor ("local" or "ray"); per_worker:
    episodes each worker (process, or Ray CPU) runs at once."""
    if workers < 1:
        raise InvalidValueError(f"workers must be >= 1; got {workers}")
    if per_worker < 1:
        raise InvalidValueError(f"episodes per worker must be >= 1; got {per_worker}")
    if executor == "local":
        return local_events(specs, settings, workers, per_worker)
    if executor == "ray":
        return ray_events(specs, settings, workers, ray_address, per_worker)
    raise InvalidValueError(f"unknown executor {executor!r}; valid: {', '.join(EXECUTORS)}")
