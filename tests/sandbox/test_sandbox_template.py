"""Workers forked from the template process: confined exactly as a worker started cold
(same report, only its pipes open, the template's empty environment, its own session,
the same limits), gone with a killed host, a crash reported by its signal, a dead or
broken template replaced, and a forked host process served by a template of its own."""

from __future__ import annotations

import json
import multiprocessing
import os
import resource
import signal
import subprocess
import sys
import textwrap
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from fakes.processes import alive, wait_gone
from trajgen.sandbox import Sandbox, SandboxError, SandboxLimits, discard_spare
from trajgen.sandbox.forking import (
    StartSpec,
    fork_worker,
    stop_template,
    template_cpu_s,
    template_pid,
)
from trajgen.sandbox.sandbox import TEMPLATE_SWITCH, WORKER_NAME, worker_environment

LIMITS = SandboxLimits(timeout_s=1.0, cpu_s=3, memory_bytes=768 << 20)
_STATUS_FIELDS = (
    "Uid", "Gid", "Groups", "CapInh", "CapPrm", "CapEff", "CapAmb", "NoNewPrivs", "Seccomp",
    "Seccomp_filters",
)  # fmt: skip


@pytest.fixture(autouse=True)
def _template_on(monkeypatch: pytest.MonkeyPatch) -> Iterator[None]:
    """The template, whatever the suite's switch (a test may turn it off), and no spare."""
    monkeypatch.setenv(TEMPLATE_SWITCH, "on")
    discard_spare()
    yield
    discard_spare()


def _ppid(pid: int) -> int:
    return int(Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[1])


def _process(pid: int) -> dict[str, Any]:
    """What the kernel says of a worker's confinement: descriptors, credentials and
    filters, limits (CPU time apart: it counts from the CPU already used), session,
    environment."""
    fds = {int(fd.name): str(fd.readlink()) for fd in Path(f"/proc/{pid}/fd").iterdir()}
    status = dict(
        line.split(":", 1) for line in Path(f"/proc/{pid}/status").read_text().splitlines()
    )
    limits = Path(f"/proc/{pid}/limits").read_text().splitlines()
    cpu = next(line.split()[3:5] for line in limits if line.startswith("Max cpu time"))
    return {
        "fds": sorted("pipe" if t.startswith("pipe:") else t for t in fds.values()),
        "std": [fds.get(fd) for fd in (0, 1, 2)],
        "status": {k: status[k].split() for k in _STATUS_FIELDS},
        "limits": [line for line in limits if not line.startswith("Max cpu time")],
        "cpu_soft_equals_hard": cpu[0] == cpu[1],
        "own_session": os.getsid(pid) == pid,
        "environ": Path(f"/proc/{pid}/environ").read_bytes(),
    }


def _ready_worker(sb: Sandbox) -> int:
    sb.start(wait=True)
    assert sb.run("x = 1").error is None  # it has run a block since its confinement
    pid = sb.worker_pid
    assert pid is not None
    return pid


def test_a_forked_worker_is_confined_as_a_cold_one_and_holds_only_its_pipes(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setenv(TEMPLATE_SWITCH, "off")
    with Sandbox({}, LIMITS, prestart=False) as cold:
        pid = _ready_worker(cold)
        assert _ppid(pid) == os.getpid()
        cold_conf, cold_process = cold.confinement, _process(pid)
    monkeypatch.setenv(TEMPLATE_SWITCH, "on")
    with Sandbox({}, LIMITS, prestart=False) as forked:
        pid = _ready_worker(forked)
        assert _ppid(pid) == template_pid() != os.getpid()
        forked_conf, forked_process = forked.confinement, _process(pid)
        argv = Path(f"/proc/{pid}/cmdline").read_bytes().split(b"\0")
    assert forked_conf == cold_conf
    assert forked_conf.seccomp
    assert forked_process == cold_process
    assert forked_process["fds"] == ["/dev/null"] * 3 + ["pipe"] * 2
    assert forked_process["std"] == ["/dev/null"] * 3
    assert forked_process["own_session"] and forked_process["cpu_soft_equals_hard"]
    env = dict(kv.split(b"=", 1) for kv in forked_process["environ"].split(b"\0") if kv)
    assert env == {k.encode(): v.encode() for k, v in worker_environment().items()}
    assert argv[0] in (WORKER_NAME.encode(), sys.executable.encode())


def test_the_switch_selects_cold_starts_and_refuses_other_values(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setenv(TEMPLATE_SWITCH, "off")
    with Sandbox({}, LIMITS) as sb:
        assert _ppid(_ready_worker(sb)) == os.getpid()
    monkeypatch.setenv(TEMPLATE_SWITCH, "maybe")
    with pytest.raises(SandboxError, match="TRAJGEN_SANDBOX_TEMPLATE must be 'on' or 'off'"):
        Sandbox({}, LIMITS, prestart=False).start()


@pytest.mark.parametrize("start", ["template", "cold"])
@pytest.mark.parametrize(
    ("sig", "words"),
    [(signal.SIGSEGV, "memory fault (SIGSEGV)"), (signal.SIGABRT, "aborted inside a library")],
)
def test_a_crashed_worker_is_reported_by_its_signal(
    start: str, sig: signal.Signals, words: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv(TEMPLATE_SWITCH, "on" if start == "template" else "off")
    pids: list[int] = []

    def crash() -> None:  # the worker waits for this reply when the signal lands
        os.kill(pids[0], sig)
        wait_gone(pids[0])

    with Sandbox({"crash": crash}, LIMITS, prestart=False) as sb:
        pids.append(_ready_worker(sb))
        result = sb.run("crash()")
        assert result.error_type == "WorkerCrash" and result.restarted
        assert result.error is not None and words in result.error, result.error
        assert sb.run("print('again')").output == "again\n"


_HOST = textwrap.dedent(
    """
    import json, sys, time
    sys.path.insert(0, sys.argv[1])
    from trajgen.sandbox import Sandbox
    from trajgen.sandbox.forking import template_pid
    from trajgen.sandbox.sandbox import _slot
    running = Sandbox({})
    running.start(wait=True)
    with Sandbox({}) as done:  # its close pre-starts the spare
        done.start(wait=True)
    out = {"worker": running.worker_pid, "spare": _slot().held[0].proc.pid,
           "template": template_pid()}
    print(json.dumps(out), flush=True)
    running.run("while True:\\n    pass")
    """
)


def test_a_killed_host_leaves_no_template_or_worker_alive() -> None:
    src = str(Path(__file__).resolve().parents[2] / "src")
    host = subprocess.Popen(
        [sys.executable, "-c", _HOST, src], stdout=subprocess.PIPE, text=True,
        start_new_session=True, env={**os.environ, TEMPLATE_SWITCH: "on"},
    )  # fmt: skip
    try:
        assert host.stdout is not None
        pids = json.loads(host.stdout.readline())
        assert all(alive(pid) for pid in pids.values()), pids
        assert _ppid(pids["worker"]) == _ppid(pids["spare"]) == pids["template"]
        host.send_signal(signal.SIGKILL)
        host.wait(timeout=10)
        for name, pid in pids.items():
            assert wait_gone(pid), f"the {name} outlived its host"
    finally:
        host.kill()
        host.wait()


def test_a_killed_template_is_replaced_and_the_episode_goes_on() -> None:
    with Sandbox({}, LIMITS, prestart=False) as sb:
        first = _ready_worker(sb)
        old = template_pid()
        assert old is not None and _ppid(first) == old
        os.kill(old, signal.SIGKILL)
        assert wait_gone(first), "the worker outlived its template"
        result = sb.run("print(x)")
        assert result.error_type == "WorkerCrash" and result.restarted
        assert sb.run("print('again')").output == "again\n"
        assert sb.worker_pid is not None and _ppid(sb.worker_pid) not in (old, 0)
    assert wait_gone(old)


def test_a_template_that_cannot_start_forks_nothing_and_the_next_need_restarts_it() -> None:
    stop_template()
    broken = StartSpec((sys.executable, "-I", "-S"), worker_environment(), (), "trajgen-sandbox-")
    r, w = os.pipe()
    try:
        assert fork_worker((r, w, 2), broken, timeout_s=60.0) is None  # no trajgen to import
    finally:
        os.close(r)
        os.close(w)
    with Sandbox({}, LIMITS, prestart=False) as sb:
        assert _ppid(_ready_worker(sb)) == template_pid() != os.getpid()


def _child_host(queue: Any) -> None:
    with Sandbox({}, LIMITS, prestart=False) as sb:
        pid = _ready_worker(sb)
        template = template_pid()
        assert template is not None
        queue.put({"worker_parent": _ppid(pid), "template": template, "its_parent": _ppid(template),
                   "me": os.getpid()})  # fmt: skip


def test_a_forked_host_process_starts_a_template_of_its_own() -> None:
    with Sandbox({}, LIMITS, prestart=False) as sb:
        _ready_worker(sb)
    ours = template_pid()
    context = multiprocessing.get_context("fork")
    queue = context.Queue()
    child = context.Process(target=_child_host, args=(queue,))
    child.start()
    seen = queue.get(timeout=120)
    child.join(timeout=60)
    assert seen["template"] not in (None, ours)
    assert seen["worker_parent"] == seen["template"]
    assert seen["its_parent"] == seen["me"]
    assert wait_gone(seen["template"]), "the child host's template outlived it"
    with Sandbox({}, LIMITS, prestart=False) as sb:  # ours is untouched
        assert _ppid(_ready_worker(sb)) == ours == template_pid()


def test_the_cpu_of_forked_workers_reaches_the_host_when_the_template_is_reaped() -> None:
    stop_template()
    burn_s = 0.3
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    with Sandbox({}, SandboxLimits(timeout_s=20.0, cpu_s=10), prestart=False) as sb:
        code = f"t = time.process_time()\nwhile time.process_time() - t < {burn_s}:\n    pass"
        assert sb.run("import time\n" + code).error is None
    assert template_cpu_s() >= burn_s  # reaped by the template, not yet by the host
    stop_template()
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    assert (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime) >= burn_s
    assert template_cpu_s() == 0.0


def test_each_forked_worker_seeds_its_generators_afresh() -> None:
    code = "import random\nprint(np.random.rand(), random.random())"
    seen = []
    for _ in range(2):
        with Sandbox({}, LIMITS, prestart=False) as sb:
            seen.append(sb.run(code).output.split())
    numpy_draws, random_draws = zip(*seen, strict=True)
    assert len(set(numpy_draws)) == len(set(random_draws)) == 2, seen
