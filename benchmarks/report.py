"""How long `trajgen report` takes for a paper-sized results database.

Rows are synthetic (no episodes are run): tasks x trials x variants model rows plus the
same number of scripted-reference rows, written through the bench's store; episode pages
show "no record" (reading records is per episode and linear). Timed: reading the rows,
and the whole report (tables, plots, pages), median of --repeat runs.

Usage: python benchmarks/report.py [--tasks 30] [--trials 5] [--variants 3] [--json]
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import tempfile
import time
from pathlib import Path

from trajgen.bench import EpisodeRow, ResultStore
from trajgen.report import write_report
from trajgen.report.source import load_rows

VARIANTS = ("main", "output_numbers", "gripper_binary", "no_collision_section")


def rows(tasks: int, trials: int, variants: int) -> list[EpisodeRow]:
    out = []
    for reference in (False, True):
        for v in VARIANTS[:variants]:
            for t in range(tasks):
                for trial in range(trials):
                    ok = (t + trial) % 3 != 0
                    out.append(EpisodeRow(
                        experiment="bench", variant=f"{'ref' if reference else 'model'}|{v}",
                        task_id=f"task_{t:02d}", trial=trial,
                        seed=0, llm="reference:policy" if reference else "openai:model",
                        scripted_reference=reference, method="zero_shot", prompt_variant=v,
                        replanning=True, success_ground_truth=ok, success_model=trial % 4 != 0,
                        executable=trial != 4, failure_category=None if ok else "gripper_pose",
                        end_reason="model_judged_success", attempts=1, turns=4,
                        prompt_tokens=9000, cached_tokens=3000, completion_tokens=1200,
                        cost_usd=None if reference else 0.02, wall_s=30.0, error_class=None,
                        git_commit="0" * 40, git_dirty=False, record_path=None, video_path=None,
                    ))  # fmt: skip
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", type=int, default=30)
    parser.add_argument("--trials", type=int, default=5)
    parser.add_argument("--variants", type=int, default=3, choices=range(1, len(VARIANTS) + 1))
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        db = Path(tmp) / "bench.db"
        data = rows(args.tasks, args.trials, args.variants)
        with ResultStore(db) as store:
            for row in data:
                store.insert(row)
        read, full = [], []
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            load_rows(db)
            read.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            report = write_report(db, Path(tmp) / "report")
            full.append(time.perf_counter() - t0)
        result = {
            "rows": len(data),
            "read_rows_ms": round(1000 * statistics.median(read), 1),
            "report_s": round(statistics.median(full), 3),
            "per_row_ms": round(1000 * statistics.median(full) / len(data), 2),
            "plots": len(report.plots),
            "tables": len(report.tables),
            "python": platform.python_version(),
        }
    if args.json:
        print(json.dumps(result))
    else:
        for k, v in result.items():
            print(f"{k:>14}: {v}")


if __name__ == "__main__":
    main()
