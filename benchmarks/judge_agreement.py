"""How often the table-only judges agree with the ground truth.

For every task, over --seeds seeds, this runs the scripted reference and the task's
near-miss control (one attempt each, no video), and compares the table-only judge's
verdict (it reads only the success-check message the model's judge would receive) with
the ground-truth check. Target: >= 95% over everything, >= 90% per task.

    python benchmarks/judge_agreement.py --seeds 10 --json
    python benchmarks/judge_agreement.py --seeds 2 --tasks shake_mustard_bottle,push_can_right
    python benchmarks/judge_agreement.py --rejudge runs/judge.jsonl   # judges only, no sim

Every episode is appended to --out (JSON lines: task, policy, seed, ground truth, the
judge's verdict, the success-check message), so an interrupted run resumes and
--rejudge re-applies the current judges to the stored messages without simulating.
"""

from __future__ import annotations

import argparse
import json
import time
from collections import defaultdict
from pathlib import Path
from typing import Any

from trajgen.agent import EpisodeConfig, SilentObserver
from trajgen.tasks import TASKS
from trajgen.wiring import run_episode

POLICIES = ("reference", "near-miss")
CONFIG = EpisodeConfig(video=False, max_attempts=1)


def run_one(task_id: str, policy: str, seed: int) -> dict[str, Any]:
    t0 = time.perf_counter()
    control = None if policy == "reference" else policy
    rec = run_episode(
        task_id, trial=0, seed=seed, config=CONFIG, observer=SilentObserver(), control=control
    )
    last = rec.attempts[-1]
    return {
        "task": task_id,
        "policy": policy,
        "seed": seed,
        "ground_truth": rec.success_ground_truth,
        "judge": rec.success_model,
        "reason": None if last.ground_truth is None else last.ground_truth.reason,
        "message": None if last.judgement is None else last.judgement.prompt,
        "wall_s": round(time.perf_counter() - t0, 2),
    }


def rejudge(row: dict[str, Any]) -> dict[str, Any]:
    judge = TASKS[row["task"]].table_judge
    if row["message"] is None or judge is None:
        return row
    return {**row, "judge": judge(row["message"])}


def table(rows: list[dict[str, Any]]) -> dict[str, Any]:
    per: dict[str, dict[str, list[bool]]] = defaultdict(lambda: defaultdict(list))
    for r in rows:
        if r["ground_truth"] is None or r["judge"] is None:
            continue
        per[r["task"]][r["policy"]].append(r["judge"] == r["ground_truth"])
    out: dict[str, Any] = {"per_task": {}, "episodes": 0, "agree": 0}
    for task in TASKS:
        if task not in per:
            continue
        cells = {p: f"{sum(v)}/{len(v)}" for p, v in per[task].items()}
        agree = sum(sum(v) for v in per[task].values())
        n = sum(len(v) for v in per[task].values())
        out["per_task"][task] = {**cells, "agreement": round(agree / n, 3)}
        out["episodes"] += n
        out["agree"] += agree
    out["agreement"] = round(out["agree"] / out["episodes"], 4) if out["episodes"] else None
    gt = [r for r in rows if r["ground_truth"] is not None]
    out["ground_truth_success"] = {
        p: f"{sum(r['ground_truth'] for r in gt if r['policy'] == p)}/"
        f"{sum(r['policy'] == p for r in gt)}"
        for p in POLICIES
    }
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--tasks", default="all", help="comma-separated task ids, or all")
    ap.add_argument("--policies", default=",".join(POLICIES))
    ap.add_argument("--out", type=Path, default=Path("runs/judge_agreement.jsonl"))
    ap.add_argument("--rejudge", type=Path, help="re-apply the judges to a stored run only")
    ap.add_argument("--json", action="store_true", help="print the summary as JSON")
    args = ap.parse_args()
    if args.rejudge is not None:
        rows = [rejudge(json.loads(line)) for line in args.rejudge.read_text().splitlines()]
    else:
        ids = list(TASKS) if args.tasks == "all" else args.tasks.split(",")
        for t in ids:
            if t not in TASKS:
                raise SystemExit(f"unknown task {t!r}; tasks: {', '.join(TASKS)}")
        args.out.parent.mkdir(parents=True, exist_ok=True)
        rows = (
            [json.loads(x) for x in args.out.read_text().splitlines()] if args.out.exists() else []
        )
        done = {(r["task"], r["policy"], r["seed"]) for r in rows}
        with args.out.open("a") as f:
            for seed in range(args.seeds):
                for task in ids:
                    for policy in args.policies.split(","):
                        if (task, policy, seed) in done:
                            continue
                        row = run_one(task, policy, seed)
                        f.write(json.dumps(row) + "\n")
                        f.flush()
                        rows.append(row)
                        if not args.json:
                            mark = "ok" if row["judge"] == row["ground_truth"] else "DISAGREE"
                            print(
                                f"{task} {policy} seed {seed}: gt {row['ground_truth']} "
                                f"judge {row['judge']} {mark} ({row['wall_s']} s)",
                                flush=True,
                            )
    summary = table(rows)
    if args.json:
        print(json.dumps(summary, indent=1))
        return
    for task, cells in summary["per_task"].items():
        print(f"{task:32} " + "  ".join(f"{k} {v}" for k, v in cells.items()))
    print(f"overall agreement {summary['agreement']} over {summary['episodes']} episodes")


if __name__ == "__main__":
    main()
