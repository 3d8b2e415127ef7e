"""Reference, null and near-miss success rates and wall time of the articulated tasks.

Usage: python benchmarks/articulated.py [--seeds 10] [--tasks a,b] [--json]
Runs every task's scripted reference over seeds 0..N-1 (trial 0, video off), the
null policy (only task_completed()) on seed 0 and the near miss on seed 0;
prints a table, or with --json exactly one JSON line.
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib
import json
import os
import time

os.environ.setdefault("MUJOCO_GL", "egl")

from trajgen.agent.config import EpisodeConfig
from trajgen.wiring import run_episode

MODULES = (
    "open_bottle_cap",
    "insert_bread_into_toaster",
    "unplug_charger",
    "take_out_tissue",
    "lower_lamp_brightness",
    "hang_towel_on_rack",
)


def _null(messages: object) -> str:
    return "Nothing to do.\n\n```python\ntask_completed()\n```"


def _episode(task: object, seed: int) -> tuple[bool, float, str]:
    t = time.perf_counter()
    rec = run_episode(task, llm=None, trial=0, seed=seed, config=EpisodeConfig(video=False))  # type: ignore[arg-type]
    return rec.success_ground_truth, time.perf_counter() - t, rec.attempts[-1].ground_truth.reason


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--tasks", default=",".join(MODULES))
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    out: dict[str, dict[str, object]] = {}
    for name in args.tasks.split(","):
        mod = importlib.import_module(f"trajgen.tasks.articulated.{name}")
        runs = [_episode(mod.TASK, s) for s in range(args.seeds)]
        null_ok, _, _ = _episode(dataclasses.replace(mod.TASK, reference=_null), 0)
        near_ok, _, near_reason = _episode(
            dataclasses.replace(mod.TASK, reference=mod.NEAR_MISS), 0
        )
        times = sorted(t for _, t, _ in runs)
        out[mod.TASK.id] = {
            "reference_rate": sum(ok for ok, _, _ in runs) / len(runs),
            "null_success": null_ok,
            "near_miss_success": near_ok,
            "near_miss_reason": near_reason,
            "wall_s_median": round(times[len(times) // 2], 2),
            "wall_s_max": round(times[-1], 2),
            "failures": [f"seed {s}: {r}" for s, (ok, _, r) in enumerate(runs) if not ok],
        }
        if not args.json:
            print(mod.TASK.id, json.dumps(out[mod.TASK.id]), flush=True)
    if args.json:
        print(json.dumps(out))


if __name__ == "__main__":
    main()
