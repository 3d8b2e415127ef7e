"""Sweeps that wait in parallel (not a test): episodes per minute against a model that
answers after a delay, 1 episode at a time vs N at once, and memory per running episode.

The stand-in model is the tests' fake OpenAI-compatible server (127.0.0.1) answering
every request after --delay s with a reply that only calls task_completed() (so each
episode is two model calls: the attempt and the judge). The two configurations run
alternately, --rounds times each; the headline is the ratio of their episodes/min.
Each sweep also reports the most requests the server saw at once; a last sweep runs
the N at once under a shared limit of --limit requests at once (the run's
--max-concurrent), whose most-at-once must not exceed it.

python benchmarks/concurrency.py [--json] [--delay 2] [--concurrent 8] [--rounds 2]
    [--limit 4]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
import threading
import time
from pathlib import Path

from measure import machine  # first: pins thread pools before numpy loads

# isort: split

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from fakes.llm_server import FakeLLMServer
from trajgen.bench import Experiment, Variant, run_experiment
from trajgen.bench.runner import RunSettings
from trajgen.llm.limits import CallSettings

REPLY = "I am done.\n```python\ntask_completed()\n```"
TASKS = ("push_can_right", "pick_rightmost_can", "move_can_to_bottom", "pick_left_chip_bag")


def _tree_rss_mb(root: int) -> float:
    """MB resident in root's descendants (workers and their sandbox processes)."""
    total = 0
    todo = [root]
    seen: set[int] = set()
    while todo:
        pid = todo.pop()
        for child in Path(f"/proc/{pid}/task").glob("*/children"):
            try:
                kids = [int(c) for c in child.read_text().split()]
            except OSError:
                continue
            for k in kids:
                if k not in seen:
                    seen.add(k)
                    todo.append(k)
    for pid in seen:
        try:
            for line in Path(f"/proc/{pid}/status").read_text().splitlines():
                if line.startswith("VmRSS:"):
                    total += int(line.split()[1])
        except OSError:
            continue
    return total / 1024


def sweep(
    srv: FakeLLMServer, episodes: int, workers: int, per_worker: int, tag: str,
    max_concurrent: int | None = None,
) -> dict[str, float | int]:  # fmt: skip
    trials = -(-episodes // len(TASKS))
    exp = Experiment(tag, TASKS, trials, (Variant(llm="openai:test-model", attempts=1),))
    peak = [0.0]
    done = threading.Event()

    def watch() -> None:
        while not done.wait(0.5):
            peak[0] = max(peak[0], _tree_rss_mb(os.getpid()))

    watcher = threading.Thread(target=watch, daemon=True)
    watcher.start()
    srv.max_in_flight = 0
    calls = CallSettings(max_concurrent=max_concurrent)
    with tempfile.TemporaryDirectory(prefix="trajgen-conc-") as tmp:
        t0 = time.perf_counter()
        summary = run_experiment(
            exp, Path(tmp) / "c.db", workers=workers, per_worker=per_worker,
            settings=RunSettings(base_url=srv.openai_base_url, cache_mode="off", calls=calls),
        )  # fmt: skip
        wall = time.perf_counter() - t0
        crashes = [p.read_text() for p in sorted(Path(tmp).rglob("*.error.txt"))]
    done.set()
    watcher.join()
    if summary.errors:
        first = crashes[0] if crashes else "(no traceback written)"
        raise RuntimeError(f"{summary.errors} episodes crashed in {tag}; the first:\n{first}")
    return {
        "episodes": summary.episodes,
        "wall_s": round(wall, 2),
        "episodes_per_min": round(summary.episodes / wall * 60, 2),
        "peak_rss_mb": round(peak[0], 1),
        "server_max_in_flight": srv.max_in_flight,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--delay", type=float, default=2.0, help="s per model reply")
    ap.add_argument("--concurrent", type=int, default=8, help="episodes at once")
    ap.add_argument("--workers", type=int, default=2, help="processes sharing them")
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--limit", type=int, default=4, help="requests at once, last sweep")
    args = ap.parse_args()
    per = max(1, args.concurrent // args.workers)
    serial: list[dict[str, float | int]] = []
    parallel: list[dict[str, float | int]] = []
    with FakeLLMServer(default=REPLY, delay_s=args.delay, api_key=None) as srv:
        os.environ.setdefault("OPENAI_API_KEY", "stand-in")
        for r in range(args.rounds):
            serial.append(sweep(srv, 4, 1, 1, f"serial{r}"))
            parallel.append(sweep(srv, 4 * args.concurrent, args.workers, per, f"par{r}"))
        limited = sweep(srv, 2 * args.concurrent, args.workers, per, "limited", args.limit)
    if int(limited["server_max_in_flight"]) > args.limit:
        raise RuntimeError(f"the limit of {args.limit} requests at once was exceeded: {limited}")
    ratios = [
        float(p["episodes_per_min"]) / float(s["episodes_per_min"])
        for s, p in zip(serial, parallel, strict=True)
    ]
    one = statistics.median(float(s["peak_rss_mb"]) for s in serial)
    many = statistics.median(float(p["peak_rss_mb"]) for p in parallel)
    out = {
        **machine(),
        "model_delay_s": args.delay,
        "concurrent": args.workers * per,
        "workers": args.workers,
        "per_worker": per,
        "serial": serial,
        "parallel": parallel,
        "limited": limited | {"limit": args.limit},
        "speedup_median": round(statistics.median(ratios), 2),
        "speedup_min": round(min(ratios), 2),
        "speedup_max": round(max(ratios), 2),
        "rss_mb_one_episode": round(one, 1),
        "rss_mb_per_concurrent_episode": round(many / (args.workers * per), 1),
    }
    if args.json:
        print(json.dumps(out))
    else:
        for k, v in out.items():
            print(f"{k:32s} {v}")


if __name__ == "__main__":
    main()
