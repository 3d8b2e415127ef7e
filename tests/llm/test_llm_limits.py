"""Rate limits shared by threads and processes: spacing, token budget, pauses, concurrency."""

from __future__ import annotations

import itertools
import json
import os
import signal
import sqlite3
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import pytest

from fakes import FakeError, FakeLLMServer, RecordedRequest
from trajgen.llm import (
    CallSettings,
    GenerationParams,
    Message,
    RateLimits,
    RetryPolicy,
    SharedLimiter,
    make_llm,
)

PARAMS = GenerationParams(max_tokens=32)


class FakeClock:
    """Time that only moves when someone sleeps."""

    def __init__(self) -> None:
        self.now = 1000.0

    def __call__(self) -> float:
        return self.now

    def sleep(self, s: float) -> None:
        self.now += s


def _limiter(tmp_path: Path, limits: RateLimits, clock: FakeClock) -> SharedLimiter:
    return SharedLimiter(
        tmp_path / "limits.sqlite", "k", limits, clock=clock, sleep=clock.sleep, poll_s=0.01
    )


def _grants(limiter: SharedLimiter, clock: FakeClock, n: int, tokens: int = 0) -> list[float]:
    times = []
    for _ in range(n):
        with limiter.request(tokens) as permit:
            times.append(clock.now)
            permit.settle(tokens)
    return times


def test_requests_are_spread_at_the_configured_rate(tmp_path: Path) -> None:
    clock = FakeClock()
    times = _grants(_limiter(tmp_path, RateLimits(requests_per_minute=60), clock), clock, 5)
    gaps = [b - a for a, b in itertools.pairwise(times)]
    assert times[0] == 1000.0
    assert all(g == pytest.approx(1.0) for g in gaps)


def test_tokens_used_beyond_the_estimate_hold_later_requests_back(tmp_path: Path) -> None:
    clock = FakeClock()
    limiter = _limiter(tmp_path, RateLimits(tokens_per_minute=600), clock)  # 10 tokens/s
    with limiter.request(50) as permit:  # the bucket holds 100 (10 s worth)
        permit.settle(200)  # used 150 more than estimated: the bucket is at -100
    start = clock.now
    with limiter.request(50):
        waited = clock.now - start
    assert waited == pytest.approx(15.0, abs=1.0)  # from -100 up to 50 at 10 tokens/s


def _most_in_a_window(times: list[float], weights: list[float], window_s: float) -> float:
    """The most weight of the times in any [t, t + window_s) that starts at one of them."""
    return max(
        sum(w for u, w in zip(times, weights, strict=True) if t <= u < t + window_s) for t in times
    )


def test_no_minute_holds_more_requests_than_the_limit(tmp_path: Path) -> None:
    clock = FakeClock()  # 120 a minute: the bucket holds 2, and refills 2 a second
    times = _grants(_limiter(tmp_path, RateLimits(requests_per_minute=120), clock), clock, 250)
    # the buckets alone let a minute hold 122 (the 2 it held first); the window adds 1 s
    assert _most_in_a_window(times, [1.0] * len(times), 61.0) == 120
    assert times[-1] - times[0] < 3 * 61.0  # and the rate is kept: 250 in about 2 minutes


def test_no_minute_holds_more_tokens_than_the_limit(tmp_path: Path) -> None:
    clock = FakeClock()  # 600 a minute, 50 a request: the bucket alone would let 700 through
    times = _grants(_limiter(tmp_path, RateLimits(tokens_per_minute=600), clock), clock, 40, 50)
    assert _most_in_a_window(times, [50.0] * len(times), 61.0) <= 600


def test_a_pause_holds_every_client_of_the_backend(tmp_path: Path) -> None:
    clock = FakeClock()
    first = _limiter(tmp_path, RateLimits(requests_per_minute=6000), clock)
    other = _limiter(tmp_path, RateLimits(requests_per_minute=6000), clock)
    first.pause(2.5)
    with other.request():
        assert clock.now >= 1002.5


def test_a_limiter_starts_while_another_process_commits_to_the_file(tmp_path: Path) -> None:
    # the WAL switch reads the file, then waits for a writer; when the writer commits,
    # SQLite fails the switch at once (a deadlock otherwise) instead of waiting: a sweep's
    # workers starting while others record their requests
    path = tmp_path / "l.sqlite"
    writer = sqlite3.connect(path, isolation_level=None, timeout=10, check_same_thread=False)
    writer.execute("CREATE TABLE t (x)")
    writer.execute("BEGIN")
    writer.execute("INSERT INTO t VALUES (1)")
    made: list[SharedLimiter | BaseException] = []

    def start() -> None:
        try:
            made.append(SharedLimiter(path, "k", RateLimits(max_concurrent=1)))
        except BaseException as exc:
            made.append(exc)

    starter = threading.Thread(target=start)
    starter.start()
    time.sleep(0.3)  # the starter waits for the writer
    writer.execute("COMMIT")
    starter.join()
    writer.close()
    limiter = made[0]
    assert isinstance(limiter, SharedLimiter), limiter
    with limiter.request(0):
        pass
    assert sqlite3.connect(path).execute("PRAGMA journal_mode").fetchone()[0] == "wal"


def test_concurrency_holds_across_threads(tmp_path: Path) -> None:
    limiter = SharedLimiter(tmp_path / "l.sqlite", "k", RateLimits(max_concurrent=2), poll_s=0.005)
    lock = threading.Lock()
    state = {"now": 0, "max": 0}
    paired = threading.Event()  # two held a slot at once: the limit let the second in

    def work() -> None:
        for _ in range(5):
            with limiter.request():
                with lock:
                    state["now"] += 1
                    state["max"] = max(state["max"], state["now"])
                    if state["now"] == 2:
                        paired.set()
                # hold the slot until a second holder has come (however slowly the threads
                # are scheduled), then long enough that a third would overlap if let in
                paired.wait(30)
                time.sleep(0.05)
                with lock:
                    state["now"] -= 1

    threads = [threading.Thread(target=work) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert state["max"] == 2
    assert limiter.in_flight() == 0


def test_a_holder_killed_mid_request_frees_its_slot(tmp_path: Path) -> None:
    path = tmp_path / "l.sqlite"
    code = textwrap.dedent(
        f"""
        import time
        from pathlib import Path
        from trajgen.llm import RateLimits, SharedLimiter
        lim = SharedLimiter(Path({str(path)!r}), "k", RateLimits(max_concurrent=1))
        with lim.request():
            print("holding", flush=True)
            time.sleep(60)
        """
    )
    proc = subprocess.Popen(
        [sys.executable, "-c", code], stdout=subprocess.PIPE, env=_env(), text=True
    )
    try:
        assert proc.stdout is not None and proc.stdout.readline().strip() == "holding"
        limiter = SharedLimiter(path, "k", RateLimits(max_concurrent=1))
        assert limiter.in_flight() == 1
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(10)
        with limiter.request():
            assert limiter.in_flight() == 1  # only this one: the dead holder's row is gone
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(10)


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in sys.path if p)
    return env


_CLIENT = """
import sys
from pathlib import Path
from trajgen.llm import CallSettings, GenerationParams, Message, make_llm
url, key, path, n, rpm, concurrent = sys.argv[1:7]
calls = CallSettings(requests_per_minute=float(rpm), max_concurrent=int(concurrent) or None,
                     limits_file=Path(path))
llm = make_llm("openai:test-model", base_url=url, env={"OPENAI_API_KEY": key}, calls=calls)
for i in range(int(n)):
    llm.complete([Message("user", f"{sys.argv[7]} {i}")], params=GenerationParams(max_tokens=8))
"""


def test_two_processes_share_one_rate_and_one_concurrency_limit(tmp_path: Path) -> None:
    def slow(req: RecordedRequest) -> str:
        time.sleep(0.05)  # long enough that unlimited clients would overlap
        return "ok"

    rpm, n = 120.0, 6  # 2 requests/s for both processes together; the bucket holds 2
    with FakeLLMServer(default=slow) as srv:
        args = [srv.openai_base_url, srv.api_key or "", str(tmp_path / "limits.sqlite")]
        args += [str(n), str(rpm), "1"]
        procs = [
            subprocess.Popen([sys.executable, "-c", _CLIENT, *args, name], env=_env())
            for name in ("a", "b")
        ]
        for p in procs:
            assert p.wait(120) == 0
        arrivals = sorted(srv.arrivals)
        assert srv.max_in_flight == 1
    assert len(arrivals) == 2 * n
    # a lower bound: 12 grants need (12 - 2 in the bucket) / 2 per s = 5 s. Arrivals lag
    # their grants (a first request also opens its connection), hence 0.5 s of slack; two
    # limiters of their own would have let it all through in about 2 s
    assert arrivals[-1] - arrivals[0] >= (2 * n - 2) * 60.0 / rpm - 0.5, arrivals


def test_a_429_pauses_the_other_clients_for_its_retry_after(tmp_path: Path) -> None:
    path = tmp_path / "limits.sqlite"
    calls = CallSettings(requests_per_minute=60_000, limits_file=path)
    retry = RetryPolicy(max_retries=2, base_delay_s=0.01, max_delay_s=2.0)
    with FakeLLMServer([FakeError(429, retry_after_s=1.0), "a", "b"]) as srv:
        env = {"OPENAI_API_KEY": srv.api_key or ""}
        one = make_llm("openai:test-model", base_url=srv.openai_base_url, env=env, calls=calls,
                       retry=retry)  # fmt: skip
        two = make_llm("openai:test-model", base_url=srv.openai_base_url, env=env, calls=calls,
                       retry=retry)  # fmt: skip
        assert one.complete([Message("user", "x")], params=PARAMS).retries == 1
        two.complete([Message("user", "y")], params=PARAMS)
        first_429, *later = srv.arrivals
    assert all(t - first_429 >= 1.0 for t in later)


def test_cli_overrides_replace_the_preset_limits() -> None:
    preset = RateLimits(requests_per_minute=500, tokens_per_minute=30_000)
    calls = CallSettings(requests_per_minute=0, max_concurrent=3)
    assert calls.limits(preset) == RateLimits(max_concurrent=3, tokens_per_minute=30_000)
    with pytest.raises(ValueError, match="0 = no limit"):
        CallSettings(tokens_per_minute=-1)
    assert json.dumps(RateLimits(max_concurrent=1).describe()) == '"1 at once"'
