"""Does the shared rate limiter hold its configured rate across processes?

Two (--procs) worker processes take permits from one SharedLimiter file as fast as they
can for --seconds each, under a requests-per-minute limit (phase "rpm") and then a
tokens-per-minute limit with requests that use more tokens than they estimated (phase
"tpm"). Every grant is timestamped; reported per phase: grants, the achieved rate per
minute over the steady part (after the bucket's initial burst) against the configured
one, the most grants (or tokens) in any 1 s window, and the median cost of one
uncontended check-and-take. Run: python benchmarks/llm_limits.py [--json]
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import platform
import statistics
import tempfile
import time
from pathlib import Path
from typing import TYPE_CHECKING

from trajgen.llm import RateLimits, SharedLimiter

if TYPE_CHECKING:
    from multiprocessing import Queue

    Grants = Queue[list[tuple[float, int]]]


def _worker(
    path: str, limits: RateLimits, seconds: float, estimate: int, used: int, q: Grants
) -> None:
    limiter = SharedLimiter(Path(path), "bench", limits)
    grants: list[tuple[float, int]] = []
    end = time.time() + seconds
    while time.time() < end:
        with limiter.request(estimate) as permit:
            grants.append((time.time(), used))
            permit.settle(used)
    q.put(grants)


def _phase(
    limits: RateLimits, procs: int, seconds: float, estimate: int, used: int
) -> dict[str, float]:
    with tempfile.TemporaryDirectory() as tmp:
        path = str(Path(tmp) / "limits.sqlite")
        SharedLimiter(Path(path), "bench", limits)  # create the file before the race
        q: Grants = mp.Queue()
        ps = [
            mp.Process(target=_worker, args=(path, limits, seconds, estimate, used, q))
            for _ in range(procs)
        ]
        for p in ps:
            p.start()
        grants = sorted(g for _ in ps for g in q.get())
        for p in ps:
            p.join()
    times = [t for t, _ in grants]
    by_tokens = limits.tokens_per_minute is not None
    weights = [n if by_tokens else 1 for _, n in grants]
    window_max = max(
        sum(w for (t2, _), w in zip(grants, weights, strict=True) if t <= t2 < t + 1.0)
        for t in times
    )
    # steady state: the second half of the run, past the bucket's initial burst
    half = times[0] + (times[-1] - times[0]) / 2
    steady = [(t, w) for t, w in zip(times, weights, strict=True) if t >= half]
    span = steady[-1][0] - steady[0][0]
    rate = 60.0 * sum(w for _, w in steady[:-1]) / span
    configured = limits.tokens_per_minute if by_tokens else limits.requests_per_minute
    return {
        "grants": len(grants),
        "configured_per_min": configured or 0.0,
        "achieved_per_min": round(rate, 1),
        "max_in_any_1s": window_max,
    }


def _overhead_ms(repeat: int = 200) -> float:
    with tempfile.TemporaryDirectory() as tmp:
        limiter = SharedLimiter(Path(tmp) / "l.sqlite", "k", RateLimits(max_concurrent=8))
        samples = []
        for _ in range(repeat):
            t0 = time.perf_counter()
            with limiter.request(10):
                pass
            samples.append((time.perf_counter() - t0) * 1000)
    return round(statistics.median(samples), 3)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--procs", type=int, default=2)
    parser.add_argument("--seconds", type=float, default=20.0)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    result = {
        "machine": f"{platform.machine()}, {mp.cpu_count()} cores",
        "procs": args.procs,
        "seconds": args.seconds,
        "rpm": _phase(RateLimits(requests_per_minute=240), args.procs, args.seconds, 0, 0),
        "tpm": _phase(RateLimits(tokens_per_minute=60_000), args.procs, args.seconds, 100, 250),
        "take_and_release_ms": _overhead_ms(),
    }
    print(json.dumps(result) if args.json else json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
