"""How often the table-only judges agree with the ground truth, per task and track mode.

For every task, over --seeds seeds and for each track mode (--tracks: "dense", this
project's table, and "paper", the table the authors' judge read), this runs the scripted
reference and the task's near-miss control (one attempt each, no video) and compares the
table-only judge's verdict (it reads only the judge message the model's judge
would receive) with the ground-truth check. The paper's table runs in the paper loop, the
dense one in this project's (as the presets and `run` pair them); every row keeps the
episode's end reason, turns and block errors, so the same sweep shows how often a budget
ended or stopped an episode. Target for the dense table: >= 95% over
everything, >= 90% per task. Where the paper's table cannot carry a task's criterion (it
has no sizes, no top column, no gripper track and a row only every 20th frame), the task's
row says so (NOTES) instead of a judge tuned to it.

    python benchmarks/judge_agreement.py --seeds 10
    python benchmarks/judge_agreement.py --seeds 2 --tracks dense --tasks shake_mustard_bottle
    python benchmarks/judge_agreement.py --rejudge runs/judge_agreement.jsonl  # no sim

Output: one JSON line (per track mode: agreement overall and per task, the cells per
policy), then a readable table, one row per task with a column per track mode. Every
episode is appended to --out (JSON lines: task, track, policy, seed, ground truth, the
judge's verdict, the judge message), so an interrupted run resumes and --rejudge
re-applies the current judges to the stored messages without simulating. One process,
one episode at a time (CPU-heavy).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from collections import defaultdict
from pathlib import Path
from typing import Any

os.environ.setdefault("MUJOCO_GL", "egl")

from trajgen.agent import EpisodeConfig, SilentObserver
from trajgen.agent.config import TRACK_MODES
from trajgen.tasks import TASKS
from trajgen.wiring import RunOptions, run_episode

POLICIES = ("reference", "near-miss")

_NO_GRIPPER = "no gripper track in the paper's table"
_NO_SIZES = "no sizes or top column in the paper's table"
_SPARSE = "a row every 20th frame misses strokes faster than the rows"
NOTES: dict[str, str] = {
    "draw_circle_closed_gripper": f"{_NO_GRIPPER}: the closed gripper moves no object",
    "open_bottle_cap": f"{_NO_GRIPPER}; a round cap's box shows no turn unless lifted",
    "lower_lamp_brightness": f"{_NO_GRIPPER}; a round knob's box shows no turn",
    "shake_mustard_bottle": _SPARSE,
    "stir_mug_with_spoon": f"{_SPARSE}; {_NO_SIZES} (depth in the mug)",
    "wipe_plate_with_sponge": f"{_SPARSE}; {_NO_SIZES} (contact with the plate's top)",
    "wipe_table_avoid_plate": f"{_SPARSE}; {_NO_SIZES} (the plate's outline)",
    "draw_star_with_pen": f"{_SPARSE}; {_NO_SIZES} (the pen's tip on the table)",
    "move_right_fruit_to_bottle": f"{_NO_SIZES}: a 5 cm gap between surfaces",
    "move_banana_near_pear": (
        f"either table: a curved banana's box reaches past it, so a near miss reads as near; "
        f"{_NO_SIZES}"
    ),
    "pick_up_bowl": (
        "either table: the top camera sees the pinched rim rise, not the far side hanging "
        "below 10 cm"
    ),
    "push_left_bottle_to_orange": f"{_NO_SIZES}: a 5 cm gap between surfaces",
    "move_lonely_object": f"{_NO_SIZES}: a 5 cm gap between surfaces",
    "clean_can_with_sponge": f"{_NO_SIZES}: touching needs the outlines",
    "place_apple_in_bowl": f"{_NO_SIZES}: inside needs the bowl's outline and rim",
    "drop_ball_into_cup": f"{_NO_SIZES}: inside needs the cup's outline and rim",
    "take_apple_out_of_bowl": f"{_NO_SIZES}: out of the bowl needs its outline",
    "insert_bread_into_toaster": f"{_NO_SIZES}: inside a slot needs its outline",
    "knock_over_left_bottle": f"{_NO_SIZES}: lying down needs the standing height",
    "align_bottle_vertically": f"{_NO_SIZES}: lying down needs the standing height",
    "hang_towel_on_rack": f"{_NO_SIZES}: on the bar needs the rack's height",
    "move_can_to_bottom": "no table edge in either table: read as >= 10 cm towards the bottom",
    "move_pan_left": (
        "either table: the pan's box includes its handle, so a pan turned as it is pushed "
        "moves its box further than its body"
    ),
}
"""Per task, why a table cannot carry its criterion (the paper's, unless it says either)."""


def run_one(task_id: str, policy: str, seed: int, track: str) -> dict[str, Any]:
    t0 = time.perf_counter()
    loop = "paper" if track == "paper" else "trajgen"  # as the paper presets / `run` pair them
    config = EpisodeConfig(video=False, max_attempts=1, track=track, loop=loop)
    rec = run_episode(
        task_id, policy, trial=0, seed=seed, config=config, run=RunOptions(SilentObserver())
    )
    last = rec.attempts[-1]
    return {
        "task": task_id,
        "track": track,
        "policy": policy,
        "seed": seed,
        "ground_truth": rec.success_ground_truth,
        "judge": rec.success_model,
        "reason": None if last.ground_truth is None else last.ground_truth.reason,
        "message": None if last.judgement is None else last.judgement.prompt,
        "loop": loop,
        "end_reason": rec.end_reason,
        "turns": sum(len(a.turns) for a in rec.attempts),
        "block_errors": [
            b.error.strip().splitlines()[-1][:200]
            for a in rec.attempts
            for t in a.turns
            for b in t.blocks
            if b.error
        ],
        "wall_s": round(time.perf_counter() - t0, 2),
    }


def rejudge(row: dict[str, Any]) -> dict[str, Any]:
    judge = TASKS[row["task"]].table_judge
    if row["message"] is None or judge is None:
        return row
    return {**row, "judge": judge(row["message"])}


def summarise(rows: list[dict[str, Any]], track: str) -> dict[str, Any]:
    """Agreement of one track mode's rows: overall, per task and per policy."""
    per: dict[str, dict[str, list[bool]]] = defaultdict(lambda: defaultdict(list))
    for r in rows:
        if r.get("track", "dense") != track or r["ground_truth"] is None or r["judge"] is None:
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
    return out


def readable(summary: dict[str, dict[str, Any]]) -> str:
    """One row per task: the agreement cells of each track mode, then the task's note."""
    tracks = list(summary)
    tasks = [t for t in TASKS if any(t in summary[m]["per_task"] for m in tracks)]
    head = f"{'task':30} " + " ".join(f"{m + ' (ref, near)':>20}" for m in tracks) + "  note"
    lines = [head, "-" * len(head)]
    for task in tasks:
        cols = []
        for m in tracks:
            c = summary[m]["per_task"].get(task)
            text = "-" if c is None else f"{c.get('reference', '-')}, {c.get('near-miss', '-')}"
            cols.append(f"{text:>20}")
        lines.append(f"{task:30} " + " ".join(cols) + f"  {NOTES.get(task, '')}")
    for m in tracks:
        s = summary[m]
        lines.append(f"{m}: agreement {s['agreement']} over {s['episodes']} episodes")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument(
        "--first-seed",
        type=int,
        default=0,
        help="start at this seed (to split a run over processes)",
    )
    ap.add_argument("--tasks", default="all", help="comma-separated task ids, or all")
    ap.add_argument("--policies", default=",".join(POLICIES))
    ap.add_argument(
        "--tracks", default="dense,paper", help=f"comma-separated: {', '.join(TRACK_MODES)}"
    )
    ap.add_argument("--out", type=Path, default=Path("runs/judge_agreement.jsonl"))
    ap.add_argument("--rejudge", type=Path, help="re-apply the judges to a stored run only")
    ap.add_argument("--quiet", action="store_true", help="no line per episode")
    args = ap.parse_args()
    tracks = args.tracks.split(",")
    for m in tracks:
        if m not in TRACK_MODES:
            raise SystemExit(f"unknown track mode {m!r}; valid: {', '.join(TRACK_MODES)}")
    for p in args.policies.split(","):
        if p not in POLICIES:
            raise SystemExit(f"unknown policy {p!r}; valid: {', '.join(POLICIES)}")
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
        done = {(r["task"], r.get("track", "dense"), r["policy"], r["seed"]) for r in rows}
        with args.out.open("a") as f:
            for seed in range(args.first_seed, args.seeds):
                for task in ids:
                    for track in tracks:
                        for policy in args.policies.split(","):
                            if (task, track, policy, seed) in done:
                                continue
                            row = run_one(task, policy, seed, track)
                            f.write(json.dumps(row) + "\n")
                            f.flush()
                            rows.append(row)
                            if not args.quiet:
                                mark = "ok" if row["judge"] == row["ground_truth"] else "DISAGREE"
                                print(
                                    f"{task} {track} {policy} seed {seed}: gt "
                                    f"{row['ground_truth']} judge {row['judge']} {mark} "
                                    f"({row['wall_s']} s)",
                                    flush=True,
                                )
    summary = {m: summarise(rows, m) for m in tracks}
    machine = f"{platform.machine()}, {os.cpu_count()} cores"
    print(json.dumps({"machine": machine, "tracks": summary, "notes": NOTES}))
    print(readable(summary))


if __name__ == "__main__":
    main()
