"""Benchmark tasks end to end: every registered task x N trials through the real loop
(scene, sandbox, robot, perception, ground-truth check) with the scripted reference
policy (not a language model), or the null policy that only calls task_completed().

Prints per-task success and every failure's reason; also times scene build + reset
(World + SimPanda construction, then World.reset) and episode wall time, video off.
With --workers > 1 episodes run in parallel processes (wall times then include the
contention; measure timing with --workers 1).

Usage: python benchmarks/tasks.py [--tasks all|id,id] [--trials N] [--seed S]
                                  [--policy reference|null] [--workers W] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("PYOPENGL_PLATFORM", "egl")

from trajgen.agent import EpisodeConfig, SilentObserver
from trajgen.llm import ScriptedLLM
from trajgen.robots import SimPanda
from trajgen.sim import World
from trajgen.tasks import TASKS, episode_rng, get_task
from trajgen.wiring import RunOptions, run_episode

NULL_REPLY = "```python\ntask_completed()\n```"


@dataclass(frozen=True)
class Result:
    task: str
    trial: int
    success: bool
    reason: str
    end_reason: str
    wall_s: float


def run_one(task_id: str, trial: int, seed: int, policy: str) -> Result:
    llm = None if policy == "reference" else ScriptedLLM([NULL_REPLY] * 8, model="null")
    config = EpisodeConfig(video=False)
    t0 = time.perf_counter()
    rec = run_episode(
        task_id, llm, trial=trial, seed=seed, config=config, run=RunOptions(SilentObserver())
    )
    wall = time.perf_counter() - t0
    gt = rec.attempts[-1].ground_truth
    reason = gt.reason if gt is not None else f"no ground truth ({rec.end_reason})"
    return Result(task_id, trial, bool(rec.success_ground_truth), reason, rec.end_reason, wall)


def _run(args: tuple[str, int, int, str]) -> Result:
    return run_one(*args)


def build_reset_times(task_ids: list[str], seed: int) -> tuple[float, list[float], list[float]]:
    """s: the first build in the process (cold: imports, asset loading), then per task
    (trial 0) scene drawing + World + SimPanda, and one World.reset()."""
    t0 = time.perf_counter()
    SimPanda(World(get_task(task_ids[0]).build_scene(episode_rng(task_ids[0], 0, seed))))
    cold = time.perf_counter() - t0
    builds, resets = [], []
    for tid in task_ids:
        t0 = time.perf_counter()
        scene = get_task(tid).build_scene(episode_rng(tid, 0, seed))
        world = World(scene)
        SimPanda(world)
        t1 = time.perf_counter()
        world.reset()
        t2 = time.perf_counter()
        world.close()
        builds.append(t1 - t0)
        resets.append(t2 - t1)
    return cold, builds, resets


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--tasks", default="all", help="'all' or comma-separated task ids")
    ap.add_argument("--trials", type=int, default=10)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--policy", choices=("reference", "null"), default="reference")
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--json", action="store_true", help="print one JSON line of results")
    a = ap.parse_args()
    task_ids = list(TASKS) if a.tasks == "all" else [get_task(t).id for t in a.tasks.split(",")]

    cold, builds, resets = build_reset_times(task_ids, a.seed)
    jobs = [(t, k, a.seed, a.policy) for t in task_ids for k in range(a.trials)]
    t0 = time.perf_counter()
    if a.workers > 1:
        with ProcessPoolExecutor(a.workers) as pool:
            results = list(pool.map(_run, jobs))
    else:
        results = []
        for job in jobs:
            results.append(_run(job))
            if not a.json:
                r = results[-1]
                mark = "ok  " if r.success else "FAIL"
                print(f"{mark} {r.task} trial {r.trial} ({r.wall_s:.1f} s): {r.reason}", flush=True)
    total = time.perf_counter() - t0

    per_task = {t: sum(r.success for r in results if r.task == t) / a.trials for t in task_ids}
    walls = [r.wall_s for r in results]
    summary = {
        "policy": a.policy,
        "tasks": len(task_ids),
        "trials": a.trials,
        "seed": a.seed,
        "episodes": len(results),
        "success_rate": round(sum(r.success for r in results) / max(1, len(results)), 4),
        "per_task": per_task,
        "build_s_cold": round(cold, 4),
        "build_s_mean": round(statistics.mean(builds), 4),
        "build_s_max": round(max(builds), 4),
        "reset_s_mean": round(statistics.mean(resets), 5),
        "build_reset_s_max": round(max(b + r for b, r in zip(builds, resets, strict=True)), 4),
        "episode_wall_s_mean": round(statistics.mean(walls), 3),
        "episode_wall_s_max": round(max(walls), 3),
        "workers": a.workers,
        "total_s": round(total, 1),
        "failures": [asdict(r) for r in results if not r.success]
        if a.policy == "reference"
        else len([r for r in results if not r.success]),
    }
    if a.json:
        print(json.dumps(summary))
        return
    print()
    for t in task_ids:
        print(f"{per_task[t]:6.0%}  {t}")
    print(
        f"\n{summary['success_rate']:.1%} of {len(results)} episodes ({a.policy}); "
        f"build {summary['build_s_mean']:.3f} s mean (max {summary['build_s_max']:.3f}), "
        f"reset {summary['reset_s_mean'] * 1e3:.2f} ms; episode wall "
        f"{summary['episode_wall_s_mean']:.2f} s mean, {summary['episode_wall_s_max']:.2f} max"
    )
    for r in results:
        if (r.success and a.policy == "null") or (not r.success and a.policy == "reference"):
            print(f"  {r.task} trial {r.trial}: {r.reason}", file=sys.stderr)


if __name__ == "__main__":
    main()
