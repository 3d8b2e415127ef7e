"""The parent survives anything its worker does on the pipe.

The worker is replaced by a native-code stand-in (native_worker.py): confined as
a worker is, it then acts through raw libc calls as escaped code could (closes
its pipes, writes garbage, floods, forges frames, signals the parent, dies in
the middle of a message). For each: the block ends as a WorkerCrash or a
TimeoutError with a fresh worker, the parent's memory of the block stays
bounded, and the next block of the episode runs.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

from trajgen.sandbox import Sandbox, SandboxLimits

STAND_IN = (sys.executable, "-I", "-S", str(Path(__file__).with_name("native_worker.py")))
LIMITS = SandboxLimits(timeout_s=1.0, cpu_s=3, memory_bytes=768 << 20, max_output_chars=4000)

# behaviour -> (error type of the block, words its error must contain)
BEHAVIOURS = {
    "close_pipes": ("WorkerCrash", "closed its pipe"),
    "oversized_header": ("WorkerCrash", "larger than the limit"),
    "garbage": ("WorkerCrash", "does not accept"),
    "flood": ("WorkerCrash", "does not accept"),
    "flood_calls": ("WorkerCrash", "does not accept"),
    "forged_frame": ("WorkerCrash", "unexpected message 'ready'"),
    "wrong_block": ("WorkerCrash", "for block 9 during block 2"),
    "die_mid_message": ("WorkerCrash", "exited unexpectedly (status 0)"),
    "crash": ("WorkerCrash", "memory fault (SIGSEGV)"),
    "silent": ("TimeoutError", "stopped after running for 1 s"),
}


@pytest.fixture
def stand_in() -> Sandbox:
    return Sandbox({"ping": lambda: None}, LIMITS, worker_command=STAND_IN)


@pytest.mark.parametrize("behaviour", sorted(BEHAVIOURS))
def test_the_parent_survives_a_misbehaving_worker_and_the_episode_goes_on(
    behaviour: str, stand_in: Sandbox
) -> None:
    error_type, words = BEHAVIOURS[behaviour]
    with stand_in as sb:
        assert sb.run("ok").output == "ok\n"
        first = sb.worker_pid
        result = sb.run(behaviour)
        assert result.error_type == error_type, result.error
        assert result.error is not None and words in result.error, result.error
        assert result.restarted
        assert len(result.output) <= LIMITS.max_output_chars + 200
        assert sb.run("ok").output == "ok\n"
        assert sb.worker_pid != first
    assert first is not None
    with pytest.raises(ProcessLookupError):
        os.kill(first, 0)  # the misbehaving worker is gone, not left running


def test_signals_and_async_io_aimed_at_the_parent_are_refused(stand_in: Sandbox) -> None:
    with stand_in as sb:
        result = sb.run("signal_parent")
        assert result.ok, result.error
        lines = dict(line.split(": ", 1) for line in result.output.splitlines())
        assert set(lines) == {
            "kill", "kill_group", "kill_all", "tgkill", "setown", "setsig", "o_async", "fioasync",
        }  # fmt: skip
        assert set(lines.values()) == {os.strerror(1)}, lines  # EPERM, each one
        assert sb.run("ok").output == "ok\n"  # and the parent is still here to ask


@pytest.mark.usefixtures("worker_start")
def test_a_stand_in_worker_is_confined_like_the_real_one(stand_in: Sandbox) -> None:
    with stand_in as sb:
        conf = sb.confinement
    with Sandbox({}, LIMITS, prestart=False) as real:
        assert real.confinement == conf
