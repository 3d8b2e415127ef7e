"""Real episodes in flight at once (not a test): episodes per minute, CPU and memory per
episode, and whether any outcome changes, at 1, 8, 16, 32, 64 and 100 episodes at once.

The stand-in model is the tests' fake OpenAI-compatible server on 127.0.0.1 answering each
request after --delay s (a model's latency) with the scripted reference's real multi-step
plan for the task the conversation names (detect, trajectories, gripper, task_completed)
and the reference judge's reply to each success check. Its episodes are harness
measurements, never a model's results. Tasks: a pick-and-place (place_apple_in_bowl), a
drawing (draw_star_with_pen), a cloth (hang_towel_on_rack) and an articulated one
(open_bottle_cap), trials 0.. of each, one attempt, through `trajgen bench`'s runner with
--workers and --per-worker set as a user would (in flight = workers x per worker).

Per level, one JSON object: episodes, wall s, episodes/min and the speedup against one at
a time; CPU s per episode (user + system of the worker processes and their sandboxes,
from the kernel's accounting of reaped children); PSS (proportional set size: a page
shared by n processes counts 1/n) of the whole process tree beside this one, peak and
steady (the median of samples over the middle half of the run), in total and per episode
in flight; and the outcomes (ground truth, verdict, end reason, turns) of the seeds the
one-at-a-time level also ran, compared with it. A level whose projected memory (the last
level's peak PSS per episode x episodes in flight) exceeds --mem-gb is not run, and says so.
--busy K starts K spinning processes beside the sweep (a saturated machine); its outcomes
must equal the quiet run's. The trivial-reply lower bound is benchmarks/concurrency.py.

python benchmarks/episode_concurrency.py [--json] [--delay 10] [--levels 1,8,16,32]
    [--workers 2] [--video none|failures] [--busy 0] [--mem-gb 20]
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import os
import resource
import statistics
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

from measure import machine  # first: pins thread pools before numpy loads

# isort: split

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from fakes.llm_server import FakeLLMServer
from fakes.reference_model import reference_replies
from trajgen.bench import Experiment, Variant, run_experiment
from trajgen.bench.runner import RunSettings
from trajgen.bench.store import ResultStore

TASKS = ("place_apple_in_bowl", "draw_star_with_pen", "hang_towel_on_rack", "open_bottle_cap")
MODEL = "test-model"


def _descendants(root: int) -> list[int]:
    todo, seen = [root], []
    while todo:
        pid = todo.pop()
        for children in Path(f"/proc/{pid}/task").glob("*/children"):
            try:
                kids = [int(c) for c in children.read_text().split()]
            except OSError:
                continue
            seen.extend(kids)
            todo.extend(kids)
    return seen


def tree_pss_mb(root: int, skip: frozenset[int] = frozenset()) -> float:
    """MB of PSS of root's descendants (workers, their sandboxes), less the pids in skip."""
    total_kb = 0
    for pid in _descendants(root):
        if pid in skip:
            continue
        try:
            for line in Path(f"/proc/{pid}/smaps_rollup").read_text().splitlines():
                if line.startswith("Pss:"):
                    total_kb += int(line.split()[1])
                    break
        except OSError:
            continue
    return total_kb / 1024


def _children_cpu_s() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def _spin() -> None:
    while True:
        pass


Outcome = tuple[bool | None, bool | None, str, int]


def level(
    srv: FakeLLMServer, in_flight: int, workers: int, video: str, skip: frozenset[int]
) -> tuple[dict[str, Any], dict[tuple[str, int], Outcome]]:
    """Run 2 x in_flight episodes (at least one per task) in_flight at once."""
    workers = min(workers, in_flight)
    per_worker = -(-in_flight // workers)
    trials = max(1, -(-2 * in_flight // len(TASKS)))
    variant = Variant(llm=f"openai:{MODEL}", attempts=1)
    exp = Experiment(f"inflight{in_flight}", TASKS, trials, (variant,), video=video)
    samples: list[float] = []
    done = threading.Event()

    def watch() -> None:
        while not done.wait(1.0):
            samples.append(tree_pss_mb(os.getpid(), skip))

    watcher = threading.Thread(target=watch, daemon=True)
    with tempfile.TemporaryDirectory(prefix="trajgen-inflight-") as tmp:
        db = Path(tmp) / "c.db"
        cpu0, t0 = _children_cpu_s(), time.perf_counter()
        watcher.start()
        summary = run_experiment(
            exp, db, workers=workers, per_worker=per_worker,
            settings=RunSettings(base_url=srv.openai_base_url, cache_mode="off"),
        )  # fmt: skip
        wall = time.perf_counter() - t0
        done.set()
        watcher.join()
        cpu = _children_cpu_s() - cpu0
        rows = ResultStore(db).rows(exp.name)
    outcomes = {
        (r.task_id, r.trial): (r.success_ground_truth, r.success_model, r.end_reason, r.turns)
        for r in rows
    }
    middle = samples[len(samples) // 4 : max(len(samples) * 3 // 4, 1)] or [0.0]
    peak = max(samples, default=0.0)
    steady = statistics.median(middle)
    n = summary.episodes
    return {
        "in_flight": workers * per_worker,
        "workers": workers,
        "per_worker": per_worker,
        "episodes": n,
        "errors": summary.errors,
        "succeeded": sum(1 for o in outcomes.values() if o[0]),
        "wall_s": round(wall, 1),
        "episodes_per_min": round(n / wall * 60, 2),
        "cpu_s_per_episode": round(cpu / max(n, 1), 2),
        "pss_mb_peak": round(peak, 1),
        "pss_mb_steady": round(steady, 1),
        "pss_mb_per_episode_peak": round(peak / (workers * per_worker), 1),
        "pss_mb_per_episode_steady": round(steady / (workers * per_worker), 1),
    }, outcomes


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--delay", type=float, default=10.0, help="s per model reply")
    ap.add_argument("--levels", default="1,8,16,32,64,100", help="episodes in flight")
    ap.add_argument("--workers", type=int, default=2, help="worker processes")
    ap.add_argument("--video", default="none", choices=("none", "failures", "all"))
    ap.add_argument("--busy", type=int, default=0, help="spinning processes beside it")
    ap.add_argument("--mem-gb", type=float, default=20.0, help="the most a level may use")
    args = ap.parse_args()
    levels = [int(x) for x in args.levels.split(",")]
    os.environ.setdefault("OPENAI_API_KEY", "stand-in")
    spinners = [multiprocessing.Process(target=_spin, daemon=True) for _ in range(args.busy)]
    for p in spinners:
        p.start()
    skip = frozenset(p.pid for p in spinners if p.pid is not None)
    rows: list[dict[str, Any]] = []
    base: dict[tuple[str, int], Outcome] | None = None
    per_episode_mb = 0.0
    try:
        with FakeLLMServer(
            default=reference_replies, delay_s=args.delay, api_key=None, models=(MODEL,)
        ) as srv:
            for n in levels:
                projected = per_episode_mb * n / 1024
                if projected > args.mem_gb:
                    rows.append({"in_flight": n, "not_run": f"projected {projected:.1f} GB "
                                 f"of PSS > --mem-gb {args.mem_gb:g}"})  # fmt: skip
                    continue
                row, outcomes = level(srv, n, args.workers, args.video, skip)
                per_episode_mb = row["pss_mb_per_episode_peak"]
                if base is None:
                    base = outcomes
                shared = sorted(set(base) & set(outcomes))
                row["outcomes_compared"] = len(shared)
                row["outcomes_differing"] = [
                    {"episode": k, "first": base[k], "now": outcomes[k]}
                    for k in shared if base[k] != outcomes[k]
                ]  # fmt: skip
                rows.append(row)
                if not args.json:
                    print(json.dumps(row), flush=True)
    finally:
        for p in spinners:
            p.kill()
    first = next((r for r in rows if "episodes_per_min" in r), None)
    for r in rows:
        if first is not None and "episodes_per_min" in r:
            r["speedup"] = round(r["episodes_per_min"] / first["episodes_per_min"], 2)
    out = {
        **machine(),
        "model_delay_s": args.delay,
        "video": args.video,
        "busy_processes": args.busy,
        "tasks": TASKS,
        "levels": rows,
    }
    print(json.dumps(out))


if __name__ == "__main__":
    main()
