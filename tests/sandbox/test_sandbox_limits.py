"""Limits the parent holds a block to, with real workers: the block's own time (never the
time inside its API calls, so a slowed simulator changes no outcome), call counts,
bounded records, untrusted frames, per-call output, and no worker or directory
outliving its parent."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import tempfile
import textwrap
import threading
import time
from pathlib import Path
from typing import Any

import pytest

from fakes.processes import alive
from trajgen.sandbox import (
    BlockLimitError,
    Sandbox,
    SandboxLimits,
    clean_stale_dirs,
    current_budget,
)
from trajgen.sandbox.protocol import ProtocolError, check_call, check_done

pytestmark = pytest.mark.usefixtures("worker_start")  # template and cold

LIMITS = SandboxLimits(timeout_s=1.0, memory_bytes=768 << 20)


def slowed_handler(delay_s: float, steps: list[int]) -> Any:
    """A handler shaped like a simulated trajectory on a slow machine: many steps, each
    taking delay_s of wall time, bounded by its own budget (n steps), not by a clock."""

    def execute(n: int) -> str:
        for i in range(n):
            time.sleep(delay_s)
            steps.append(i)
        return f"ran {n}"

    return execute


EPISODE = [
    "plan = []\nfor i in range(3):\n    plan.append(execute(5))\nprint(plan)",
    "print(execute(20), len(plan))",
    "for i in range(4):\n    execute(3)\nprint('moved')",
]


def run_episode(delay_s: float) -> list[tuple[str, str | None, bool, int]]:
    steps: list[int] = []
    with Sandbox({"execute": slowed_handler(delay_s, steps)}, LIMITS) as sb:
        results = [sb.run(code) for code in EPISODE]
    if delay_s:  # every block spent more than its own limit inside the slowed calls
        assert min(r.meta["handlers_s"] for r in results) > LIMITS.timeout_s
    return [(r.output, r.error, r.restarted, len(r.calls)) for r in results] + [
        ("steps", None, False, len(steps))
    ]


def test_an_episode_under_a_slowed_simulator_ends_as_on_an_idle_one() -> None:
    idle = run_episode(0.0)
    assert all(error is None for _, error, _, _ in idle), idle
    assert run_episode(0.12) == idle


@pytest.mark.slow
def test_a_block_whose_calls_take_minutes_on_a_slow_machine_ends_as_on_an_idle_one() -> None:
    """With the default limits: the calls of one block take more than twice the block's
    own wall limit (SandboxLimits().timeout_s), and the block ends as on an idle machine."""
    code = "for i in range(10):\n    execute(1)\nprint('done', i)"
    slow_s = 2.5
    assert 10 * slow_s > 2 * SandboxLimits().timeout_s
    outcomes = []
    for delay_s in (0.0, slow_s):
        steps: list[int] = []
        with Sandbox({"execute": slowed_handler(delay_s, steps)}) as sb:
            result = sb.run(code)
            after = sb.run("print(i + 1)")
        outcomes.append((result.output, result.error, result.restarted, after.output, steps))
    assert outcomes[0] == outcomes[1] == ("done 9\n", None, False, "10\n", [0] * 10)


def test_a_long_handler_is_not_cut_by_the_blocks_own_limit_and_the_namespace_survives() -> None:
    with Sandbox({"execute": slowed_handler(0.5, [])}, LIMITS) as sb:
        assert sb.run("kept = 1").ok
        result = sb.run("print(execute(5))")
        assert result.ok, result.error
        assert result.output == "ran 5\n"
        assert result.meta["handlers_s"] > LIMITS.timeout_s
        assert sb.run("print(kept)").output == "1\n"


def test_the_blocks_own_time_still_ends_a_block_between_slow_calls() -> None:
    with Sandbox({"execute": slowed_handler(0.2, [])}, LIMITS) as sb:
        result = sb.run("execute(5)\nwhile True:\n    pass\n")
    assert result.error_type == "TimeoutError" and result.restarted
    assert "stopped after running for 1 s" in (result.error or "")
    assert "time inside API calls is not counted" in (result.error or "")
    assert [c.result for c in result.calls] == ["'ran 5'"]


def test_a_block_on_a_saturated_cpu_ends_as_on_an_idle_one() -> None:
    """Twelve busy processes share the worker's CPU, so its block takes many times its
    CPU time in wall time: the time it waited for the CPU is not its own."""
    cpu = min(os.sched_getaffinity(0))
    hog = f"import os\nos.sched_setaffinity(0, {{{cpu}}})\nprint(flush=True)\nwhile 1:\n    pass"
    code = "s = 0\nfor i in range(3_000_000):\n    s += i\nprint(s)"
    with Sandbox({}, LIMITS, prestart=False) as sb:
        sb.start(wait=True)
        assert sb.worker_pid is not None
        idle = sb.run(code)
        assert idle.ok, idle.error
        os.sched_setaffinity(sb.worker_pid, {cpu})
        # each in a session of its own, as the worker is: the scheduler shares a CPU
        # between sessions first
        hogs = [
            subprocess.Popen(
                [sys.executable, "-c", hog], stdout=subprocess.PIPE, start_new_session=True
            )
            for _ in range(12)
        ]
        try:
            for proc in hogs:  # each is spinning on the worker's CPU
                assert proc.stdout is not None and proc.stdout.readline() == b"\n"
            loaded = [sb.run(code) for _ in range(2)]
        finally:
            for proc in hogs:
                proc.kill()
                proc.wait()
    for result in loaded:
        assert (result.output, result.error, result.restarted) == (idle.output, None, False)
    # the machine did hold it back: by wall time alone it ran past its limit
    assert max(r.duration_s for r in loaded) > LIMITS.timeout_s, [r.meta for r in loaded]


def test_handlers_see_which_block_they_serve() -> None:
    seen: list[int] = []

    def probe() -> None:
        budget = current_budget()
        assert budget is not None
        seen.append(budget.block)

    with Sandbox({"probe": probe}, LIMITS) as sb:
        sb.run("probe()\nprobe()")
        sb.run("probe()")
    assert seen == [1, 1, 2]
    assert current_budget() is None


def test_call_records_are_bounded_per_block() -> None:
    def take(poses: list[list[float]]) -> int:
        return len(poses)

    limits = SandboxLimits(max_record_items=50_000)
    with Sandbox({"take": take}, limits) as sb:
        result = sb.run("for i in range(40):\n    take([[0.0, 0.5, 0.1, 0.0]] * 5000)\n")
    assert result.ok, result.error
    assert len(result.calls) == 40
    full = [c for c in result.calls if isinstance(c.args[0], list)]
    summarized = [c for c in result.calls if isinstance(c.args[0], str)]
    assert 1 <= len(full) <= 2 and len(summarized) >= 38
    assert "list of 5000 lists of 4" in summarized[0].args[0]
    assert all(c.result == "5000" for c in result.calls)


def test_handler_prints_are_captured_per_call_not_process_wide(
    capsys: pytest.CaptureFixture[str],
) -> None:
    stop = threading.Event()

    def chatter() -> None:
        while not stop.is_set():
            print("host thread noise")
            time.sleep(0.001)

    def slow_report() -> None:
        print("from the handler")
        time.sleep(0.2)

    thread = threading.Thread(target=chatter)
    thread.start()
    try:
        with Sandbox({"report": slow_report}) as sb:
            result = sb.run("report()\nreport()")
    finally:
        stop.set()
        thread.join()
    assert result.output == "from the handler\nfrom the handler\n"
    assert "host thread noise" in capsys.readouterr().out


def test_wrong_arguments_are_reported_in_the_models_terms() -> None:
    class Host:
        def open_gripper(self) -> None:
            pass

    with Sandbox({"open_gripper": Host().open_gripper}) as sb:
        result = sb.run("open_gripper(1)")
        after = sb.run("open_gripper(**{'not an identifier': 2})")
    assert result.error_type == "TypeError"
    assert "open_gripper(): too many positional arguments" in (result.error or "")
    assert "Host" not in (result.error or "") and "self" not in (result.error or "")
    assert after.error_type == "TypeError" and not after.restarted
    assert "unexpected keyword argument 'not an identifier'" in (after.error or "")


FRAMES_OK_DONE = {
    "op": "done", "block": 3, "out": "", "dropped": 0, "error": None, "error_type": None,
    "worker_s": 0.1,
}  # fmt: skip


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"block": 2}, "for block 2 during block 3"),
        ({"block": "3"}, "for block '3'"),
        ({"dropped": -5}, "dropped count of -5"),
        ({"dropped": 1.5}, "dropped count of 1.5"),
        ({"error": "x" * 15_000_000, "error_type": "ValueError"}, "at most 8200 characters"),
        ({"error": "boom", "error_type": None}, "an error but no error type"),
        ({"error": "boom", "error_type": "not a name"}, "error type 'not a name'"),
        ({"out": ["list"]}, "output is not text"),
        ({"worker_s": -1.0}, "worker time -1.0"),
    ],
)
def test_forged_done_frames_are_refused(change: dict[str, Any], message: str) -> None:
    check_done(FRAMES_OK_DONE, 3)
    with pytest.raises(ProtocolError, match="a done frame") as info:
        check_done(FRAMES_OK_DONE | change, 3)
    assert message in str(info.value)


@pytest.mark.parametrize(
    ("frame", "message"),
    [
        ({"block": 1, "name": "move", "args": [], "kwargs": {}}, "during block 2"),
        ({"block": 2, "name": "rm", "args": [], "kwargs": {}}, "unknown function 'rm'"),
        ({"block": 2, "name": "move", "args": {}, "kwargs": {}}, "not a list and a dict"),
        ({"block": 2, "name": "move", "args": [], "kwargs": {}, "out": 5}, "not text"),
    ],
)
def test_forged_call_frames_are_refused(frame: dict[str, Any], message: str) -> None:
    check_call({"block": 2, "name": "move", "args": [], "kwargs": {}}, 2, {"move": print})
    with pytest.raises(ProtocolError, match=message):
        check_call(frame, 2, {"move": print})


_PARENT = textwrap.dedent(
    """
    import json, sys, time
    sys.path.insert(0, sys.argv[1])
    from trajgen.sandbox import Sandbox, SandboxLimits
    sb = Sandbox({}, SandboxLimits(timeout_s=600, cpu_s=600))
    sb.start(wait=True)
    print(json.dumps({"worker": sb.worker_pid}), flush=True)
    sb.run("while True:\\n    pass")
    """
)


def test_the_worker_dies_with_a_killed_parent_and_leaves_no_directory() -> None:
    src = str(Path(__file__).resolve().parents[2] / "src")
    parent = subprocess.Popen(
        [sys.executable, "-c", _PARENT, src], stdout=subprocess.PIPE, text=True,
        start_new_session=True,
    )  # fmt: skip
    try:
        assert parent.stdout is not None
        worker = json.loads(parent.stdout.readline())["worker"]
        time.sleep(0.5)  # the worker is busy in its endless block now
        assert alive(worker)
        # the directory the worker started in is gone while it still runs
        assert str(Path(f"/proc/{worker}/cwd").readlink()).endswith("(deleted)")
        parent.send_signal(signal.SIGKILL)
        parent.wait(timeout=10)
        deadline = time.monotonic() + 5.0
        while alive(worker) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not alive(worker), "the worker outlived its parent"
    finally:
        parent.kill()
        parent.wait()


def test_stale_directories_are_cleaned_when_a_sandbox_starts(tmp_path: Path) -> None:
    stale = tmp_path / "trajgen-sandbox-left-by-a-killed-parent"
    fresh = tmp_path / "trajgen-sandbox-just-made"
    other = tmp_path / "someone-else"
    for d in (stale, fresh, other):
        d.mkdir()
    old = time.time() - 3600
    os.utime(stale, (old, old))
    os.utime(other, (old, old))
    assert clean_stale_dirs(str(tmp_path)) == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([fresh.name, other.name])


def test_a_sandbox_start_removes_stale_directories_in_the_temp_dir() -> None:
    stale = Path(tempfile.mkdtemp(prefix="trajgen-sandbox-"))
    old = time.time() - 3600
    os.utime(stale, (old, old))
    with Sandbox({}) as sb:
        sb.start(wait=True)
        assert not stale.exists()


def test_block_limit_error_is_a_timeout_error() -> None:
    assert issubclass(BlockLimitError, TimeoutError)
