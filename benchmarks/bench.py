"""Sweep throughput with the scripted reference policy at 1 and 2 workers, and the harness's
own overhead per episode.

Each worker count runs the same experiment (tasks x trials, video off) into its own fresh
database, in this one process, one after the other:
- episodes_per_min: finished episodes / sweep wall time;
- speedup: episodes_per_min at 2 workers / at 1 (ideal: 2.0);
- overhead_s_per_episode: (sweep wall x workers - sum of the episodes' own wall times) /
  episodes, i.e. worker start-up, transfer of results, failure classification, writing
  artifacts and rows, and idle workers at the tail, per episode;
- store_ms_per_episode: row building (incl. failure classification), the atomic record write
  and the insert, timed in-process over the stored records.
The target: the reference over all implemented tasks x 5 trials in < 10 min.

Usage: python benchmarks/bench.py [--tasks all|ids|tag:x] [--trials N] [--workers 1,2] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import tempfile
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

from trajgen.agent import load_record
from trajgen.bench import Experiment, ResultStore, Variant, run_experiment, select_tasks
from trajgen.bench.runner import EpisodeResult, finish_paths, row_from_record
from trajgen.bench.store import write_atomic


def sweep(exp: Experiment, workers: int, root: Path) -> dict[str, float]:
    db = root / f"w{workers}.db"
    t0 = time.perf_counter()
    summary = run_experiment(exp, db, workers=workers)
    wall = time.perf_counter() - t0
    rows = ResultStore(db).rows(exp.name)
    inside = sum(r.wall_s for r in rows)
    return {
        "workers": workers,
        "episodes": summary.episodes,
        "success_rate": summary.scripted_success_rate or summary.success_rate or 0.0,
        "wall_s": round(wall, 2),
        "episodes_per_min": round(summary.episodes / wall * 60, 2),
        "episode_s_mean": round(inside / len(rows), 3),
        "overhead_s_per_episode": round((wall * workers - inside) / len(rows), 3),
    }


def store_ms(exp: Experiment, db: Path, root: Path) -> float:
    with ResultStore(db) as src:
        rows = src.rows(exp.name)
    specs = {s.key: s for s in exp.episodes()}
    total = 0.0
    with ResultStore(root / "store-bench.db") as dst:
        for r in rows:
            spec = specs[(r.experiment, r.variant, r.task_id, r.trial, r.seed)]
            assert r.record_path is not None
            record = load_record(db.parent / r.record_path)
            t0 = time.perf_counter()
            result = EpisodeResult(
                spec, row_from_record(spec, record), record.model_dump_json().encode(), None
            )
            row, files = finish_paths(result, dst.artifacts)
            for path, data in files.items():
                write_atomic(path, data)
            dst.insert(row)
            total += time.perf_counter() - t0
    return round(total / len(rows) * 1000, 2)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", default="all")
    parser.add_argument("--trials", type=int, default=5)
    parser.add_argument("--workers", default="1,2")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    exp = Experiment("bench", select_tasks(args.tasks), args.trials, (Variant(),))
    counts = [int(w) for w in args.workers.split(",")]
    with tempfile.TemporaryDirectory(prefix="trajgen-bench-") as tmp:
        root = Path(tmp)
        runs = [sweep(exp, w, root) for w in counts]
        per_episode_store = store_ms(exp, root / f"w{counts[0]}.db", root)
    rate = {r["workers"]: r["episodes_per_min"] for r in runs}
    out = {
        "tasks": len(exp.task_ids),
        "trials": exp.trials,
        "episodes": len(exp.episodes()),
        "runs": runs,
        "speedup_2_vs_1": round(rate[2] / rate[1], 3) if 1 in rate and 2 in rate else None,
        "store_ms_per_episode": per_episode_store,
        "cpus": os.cpu_count(),
        "load_avg_1min": round(os.getloadavg()[0], 2),
        "python": platform.python_version(),
    }
    if args.json:
        print(json.dumps(out))
        return
    for r in runs:
        print(
            f"{r['workers']} worker(s): {r['episodes']} episodes in {r['wall_s']:.0f} s = "
            f"{r['episodes_per_min']:.1f}/min; episode {r['episode_s_mean']:.2f} s; harness "
            f"overhead {r['overhead_s_per_episode']:.2f} s/episode"
        )
    print(f"speed-up 1 -> 2 workers: {out['speedup_2_vs_1']}")
    print(f"row + classification + record write + insert: {per_episode_store} ms/episode")


if __name__ == "__main__":
    main()
