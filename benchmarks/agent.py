"""The episode loop's own overhead per turn (everything but the model call and physics).

A scripted model (instant replies) drives the real loop, sandbox, prompts and
records on a real task scene. Three kinds of turn are timed:
- print: a block that defines a helper and prints (sandbox round trip, prompts, record);
- poses: a block that builds 100 poses in numpy and prints their count;
- detect: a detect_object call (adds rendering + segmentation + boxes, reported apart).
Per turn = (episode wall time - scene build - model time) / turns.

Usage: python benchmarks/agent.py [--turns N] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics

os.environ.setdefault("MUJOCO_GL", "egl")

from trajgen.agent import EpisodeConfig
from trajgen.llm import ScriptedLLM
from trajgen.wiring import run_episode

BLOCKS = {
    "print": "def f(v):\n    return 2 * v\nprint(f(21))",
    "poses": (
        "import numpy as np\n"
        "t = np.linspace(0, 1, 100)\n"
        "poses = [[0.1 * s, 0.4, 0.3, 0.0] for s in t]\n"
        "print(len(poses))"
    ),
    "detect": 'detect_object("can")',
}


def per_turn_ms(kind: str, turns: int) -> float:
    reply = f"Next step.\n```python\n{BLOCKS[kind]}\n```"
    llm = ScriptedLLM([reply] * turns)
    config = EpisodeConfig(video=False, max_attempts=1, max_turns=turns)
    record = run_episode("pick_rightmost_can", llm, config=config)
    t = record.timings
    return 1000.0 * (t["wall_s"] - t["build_s"] - t["llm_s"]) / record.turns


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--turns", type=int, default=40)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    results: dict[str, object] = {"machine": f"{platform.machine()}, {os.cpu_count()} cores"}
    for kind in BLOCKS:
        runs = [per_turn_ms(kind, args.turns) for _ in range(args.repeats)]
        results[f"{kind}_turn_ms"] = round(statistics.median(runs), 2)
    results["turns_per_episode"] = args.turns
    if args.json:
        print(json.dumps(results))
    else:
        for k, v in results.items():
            print(f"{k:>22}: {v}")


if __name__ == "__main__":
    main()
