"""How often every task's scripted reference succeeds on a simulated arm.

For every task (or --tasks) and --seeds seeds, runs the task's scripted reference (not a
language model) through the real episode machinery (run_episode: the prompt built from
the arm's own facts, the sandbox, the simulated world, the ground-truth check), one
attempt, no video, on the World built for --robot, and reports the ground-truth success
rate per task. Target for a second arm: >= 90% per task over 5 seeds, or the task listed
as unsupported on that arm (its entry in trajgen.robots.catalog) with its reason.

    python benchmarks/arm_references.py --robot sawyer --seeds 5 --jobs 2
    python benchmarks/arm_references.py --robot sawyer --tasks push_can_right --seeds 2

Every episode is appended to --out (JSON lines), so an interrupted run resumes.

The episode is assembled for --robot by the wiring (EpisodeConfig.robot), exactly as
`trajgen run --robot NAME` assembles it.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from collections import defaultdict
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

os.environ.setdefault("MUJOCO_GL", "egl")

from trajgen.agent import EpisodeConfig, SilentObserver
from trajgen.robots import ROBOTS
from trajgen.tasks import TASKS
from trajgen.wiring import RunOptions, run_episode

CONFIG = EpisodeConfig(video=False, max_attempts=1)


def run_one(robot: str, task_id: str, seed: int) -> dict[str, Any]:
    """One reference episode of task_id at seed on robot: what the ground truth said."""
    t0 = time.perf_counter()
    config = CONFIG.model_copy(update={"robot": robot})
    rec = run_episode(task_id, trial=0, seed=seed, config=config, run=RunOptions(SilentObserver()))
    last = rec.attempts[-1]
    errors = [
        b.error for a in rec.attempts for t in a.turns for b in t.blocks if b.error is not None
    ]
    return {
        "robot": robot,
        "task": task_id,
        "seed": seed,
        "success": rec.success_ground_truth,
        "reason": None if last.ground_truth is None else last.ground_truth.reason,
        "errors": [e[-400:] for e in errors][:3],
        "wall_s": round(time.perf_counter() - t0, 2),
    }


def table(rows: list[dict[str, Any]], robot: str) -> dict[str, Any]:
    per: dict[str, list[bool]] = defaultdict(list)
    for r in rows:
        if r["robot"] == robot:
            per[r["task"]].append(bool(r["success"]))
    unsupported = ROBOTS[robot].unsupported_tasks
    out: dict[str, Any] = {"robot": robot, "per_task": {}}
    for task in TASKS:
        if task in per:
            v = per[task]
            out["per_task"][task] = {
                "succeeded": f"{sum(v)}/{len(v)}",
                "rate": round(sum(v) / len(v), 2),
                "unsupported": unsupported.get(task),
            }
    supported = [t for t in out["per_task"] if t not in unsupported]
    out["below_90"] = [t for t in supported if out["per_task"][t]["rate"] < 0.9]
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--robot",
        default="sawyer",
        choices=sorted(n for n, e in ROBOTS.items() if e.runs == "simulation"),
    )
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--tasks", default="all", help="comma-separated task ids, or all")
    ap.add_argument("--jobs", type=int, default=1, help="episodes run at once (processes)")
    ap.add_argument("--out", type=Path, default=None, help="default runs/arm_<robot>.jsonl")
    ap.add_argument("--json", action="store_true", help="print the summary as JSON")
    args = ap.parse_args()
    ids = list(TASKS) if args.tasks == "all" else args.tasks.split(",")
    for t in ids:
        if t not in TASKS:
            raise SystemExit(f"unknown task {t!r}; tasks: {', '.join(TASKS)}")
    out = args.out or Path(f"runs/arm_{args.robot}.jsonl")
    out.parent.mkdir(parents=True, exist_ok=True)
    rows = [json.loads(x) for x in out.read_text().splitlines()] if out.exists() else []
    done = {(r["robot"], r["task"], r["seed"]) for r in rows}
    todo = [
        (args.robot, t, s) for s in range(args.seeds) for t in ids if (args.robot, t, s) not in done
    ]
    with out.open("a") as f, ProcessPoolExecutor(max_workers=args.jobs) as pool:
        for row in pool.map(run_one, *zip(*todo, strict=True)) if todo else ():
            f.write(json.dumps(row) + "\n")
            f.flush()
            rows.append(row)
            if not args.json:
                print(
                    f"{row['task']} seed {row['seed']}: {row['success']} "
                    f"({row['reason']}) {row['wall_s']} s",
                    flush=True,
                )
    summary = table([r for r in rows if r["task"] in ids], args.robot)
    if args.json:
        print(json.dumps(summary, indent=1))
        return
    for task, cell in summary["per_task"].items():
        note = f"  unsupported: {cell['unsupported']}" if cell["unsupported"] else ""
        print(f"{task:32} {cell['succeeded']}{note}")
    print(f"below 90% and not marked unsupported: {summary['below_90'] or 'none'}")


if __name__ == "__main__":
    main()
