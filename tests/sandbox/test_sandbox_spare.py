"""The pre-started worker: a Sandbox takes the one its thread started when the last
Sandbox closed, once, with a fresh namespace and the same confinement as a worker
started cold; while a Sandbox runs, its thread holds no spare."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import textwrap
import threading
from pathlib import Path

from fakes.processes import alive, wait_gone
from trajgen.sandbox import Sandbox, SandboxLimits, discard_spare
from trajgen.sandbox.sandbox import _slot

FAST_LIMITS = SandboxLimits(timeout_s=1.0, cpu_s=3, memory_bytes=768 << 20)


def _spare_pids() -> list[int]:
    return [w.proc.pid for w in _slot().held]


def test_the_next_sandbox_takes_the_spare_with_a_fresh_namespace() -> None:
    discard_spare()
    with Sandbox({}, FAST_LIMITS) as first:
        assert first.run("secret = 41").error is None
        assert _spare_pids() == []  # a running Sandbox holds one worker, no spare
        cold = first.confinement
        first_pid = first.worker_pid
    spares = _spare_pids()
    assert len(spares) == 1 and spares[0] != first_pid
    with Sandbox({}, FAST_LIMITS) as second:
        second.start(wait=True)
        assert second.worker_pid == spares[0]
        assert second.confinement == cold
        result = second.run("print(secret)")
        assert result.error is not None and "NameError" in result.error
        assert _spare_pids() == []
    assert _spare_pids() not in ([], spares)  # the next spare is a new process
    discard_spare()


def test_episodes_in_flight_hold_one_worker_each() -> None:
    discard_spare()
    sandboxes = [Sandbox({}, FAST_LIMITS) for _ in range(3)]
    try:
        for sb in sandboxes:
            sb.start(wait=True)
        assert _spare_pids() == []
    finally:
        for sb in sandboxes:
            sb.close()
    assert len(_spare_pids()) == 1  # the first close pre-starts one; the others find it
    discard_spare()


def test_a_collected_sandbox_starts_no_spare() -> None:
    discard_spare()
    sb = Sandbox({}, FAST_LIMITS)
    sb.start(wait=True)
    pid = sb.worker_pid
    assert pid is not None
    del sb
    assert wait_gone(pid)
    assert _spare_pids() == []


def test_a_spare_is_used_once_even_after_a_restart() -> None:
    seen: set[int] = set()
    with Sandbox({}, FAST_LIMITS) as sb:
        for _ in range(3):
            sb.start(wait=True)
            pid = sb.worker_pid
            assert pid is not None and pid not in seen
            seen.add(pid)
            assert sb.run("x = 1").error is None
            sb.restart()
            assert wait_gone(pid)
    discard_spare()


def test_a_spare_of_another_thread_is_not_taken_and_dies_with_its_thread() -> None:
    theirs: list[int] = []

    def other() -> None:
        with Sandbox({}, FAST_LIMITS) as sb:
            sb.start(wait=True)
        theirs.extend(_spare_pids())  # pre-started when sb closed

    thread = threading.Thread(target=other)
    thread.start()
    thread.join()
    assert len(theirs) == 1
    discard_spare()
    with Sandbox({}, FAST_LIMITS) as mine:
        mine.start(wait=True)
        assert mine.worker_pid != theirs[0]
    discard_spare()
    assert wait_gone(theirs[0]), "the spare outlived the thread that started it"


def test_prestart_off_leaves_no_spare() -> None:
    discard_spare()
    with Sandbox({}, FAST_LIMITS, prestart=False) as sb:
        sb.start(wait=True)
        assert _spare_pids() == []


_PARENT = textwrap.dedent(
    """
    import json, sys, threading, time
    sys.path.insert(0, sys.argv[1])
    from trajgen.sandbox import Sandbox
    from trajgen.sandbox.sandbox import _slot
    with Sandbox({}) as done:
        done.start(wait=True)
    spare = _slot().held[0].proc.pid  # pre-started as done closed
    running = []
    def run():  # a running Sandbox on a thread of its own, which stays alive
        sb = Sandbox({})
        sb.start(wait=True)
        running.append(sb)
        time.sleep(600)
    threading.Thread(target=run, daemon=True).start()
    while not running:
        time.sleep(0.05)
    print(json.dumps({"worker": running[0].worker_pid, "spare": spare}), flush=True)
    time.sleep(600)
    """
)


def test_a_spare_dies_with_a_killed_parent() -> None:
    src = str(Path(__file__).resolve().parents[2] / "src")
    parent = subprocess.Popen(
        [sys.executable, "-c", _PARENT, src], stdout=subprocess.PIPE, text=True,
        start_new_session=True,
    )  # fmt: skip
    try:
        assert parent.stdout is not None
        pids = json.loads(parent.stdout.readline())
        assert alive(pids["spare"]) and alive(pids["worker"])
        parent.send_signal(signal.SIGKILL)
        parent.wait(timeout=10)
        assert wait_gone(pids["worker"]), "the worker outlived its parent"
        assert wait_gone(pids["spare"]), "the spare outlived its parent"
    finally:
        parent.kill()
        parent.wait()
