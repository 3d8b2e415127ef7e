"""The Code-as-Policies-style baseline: do its task examples solve their own tasks, and
what do its primitives cost?

1. Every implemented task that has a task example (the paper's tasks outside the ten
   held out) runs through the real loop with method "cap", a scripted model replying
   with that example's code, for --seeds scenes each, with ground-truth perception (as
   the paper ran the comparison); the ground-truth check judges.
   This measures the examples and primitives, not a language model.
2. pick("apple") and place("bowl") on place_apple_in_bowl: wall time and simulated
   time per call.

Usage: python benchmarks/cap.py [--seeds N] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time

os.environ.setdefault("MUJOCO_GL", "egl")

from trajgen.agent import EpisodeConfig
from trajgen.baselines import TASK_EXAMPLES, CapPrimitives
from trajgen.llm import ScriptedLLM
from trajgen.tasks import TASKS, episode_rng, get_task
from trajgen.wiring import run_episode, sim_environment

JUDGE = "```python\ntask_completed()\n```"


def example_success(seeds: int) -> dict[str, object]:
    by_query = {e.query: e for e in TASK_EXAMPLES}
    per_task: dict[str, str] = {}
    ok = total = 0
    t0 = time.perf_counter()
    for task in TASKS.values():
        example = by_query.get(task.instruction)
        if example is None:
            continue
        wins = 0
        for seed in range(seeds):
            llm = ScriptedLLM([f"```python\n{example.code}\n```", JUDGE])
            config = EpisodeConfig(
                video=False, max_attempts=1, method="cap", perception="ground-truth"
            )
            record = run_episode(task, llm, seed=seed, config=config)
            wins += bool(record.success_ground_truth)
        per_task[task.id] = f"{wins}/{seeds}"
        ok += wins
        total += seeds
    return {
        "example_episodes": total,
        "example_success_rate": round(ok / total, 3) if total else None,
        "example_per_task": per_task,
        "example_wall_s_per_episode": round((time.perf_counter() - t0) / max(1, total), 2),
    }


def primitive_cost() -> dict[str, float]:
    task = get_task("place_apple_in_bowl")
    env = sim_environment(
        task,
        task.build_scene(episode_rng(task.id, 0, 0)),
        EpisodeConfig(video=False, perception="ground-truth"),
    )
    try:
        env.begin_attempt(0)
        prims = CapPrimitives(env)
        prims.get_obj_names()  # registers the objects for tracking (one render)
        out: dict[str, float] = {}
        for name, call in (
            ("pick", lambda: prims.pick("apple")),
            ("place", lambda: prims.place("bowl")),
        ):
            sim0, wall0 = env.world.time, time.perf_counter()
            call()
            out[f"{name}_wall_s"] = round(time.perf_counter() - wall0, 3)
            out[f"{name}_sim_s"] = round(env.world.time - sim0, 3)
        wall0 = time.perf_counter()
        for _ in range(100):
            prims.get_obj_box("apple")
        out["get_obj_box_ms"] = round((time.perf_counter() - wall0) * 10, 3)
        return out
    finally:
        env.close()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=2)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    results: dict[str, object] = {"machine": f"{platform.machine()}, {os.cpu_count()} cores"}
    results.update(primitive_cost())
    results.update(example_success(args.seeds))
    if args.json:
        print(json.dumps(results))
    else:
        for key, value in results.items():
            print(f"{key:>28}: {value}")


if __name__ == "__main__":
    main()
