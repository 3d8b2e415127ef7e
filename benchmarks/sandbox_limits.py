"""The worst blocks a model can write, against the real simulated world: parent memory and time.

Each scenario runs one code block through a fresh Sandbox over a fresh
SimEnvironment (pick_rightmost_can, video on, as in an episode) and prints
the parent's RSS before the block, its peak during it and what it keeps after
it (MB), the block's wall time (s), simulated time used (s), the number of
calls and how the block ended:
- toggle: `while True: close_gripper(); open_gripper()`
- poses_5000: one execute_trajectory call with 5000 poses
- huge_print: 10^7 characters printed, then 10^6 lines
- many_calls: 5000 detect_object calls in a loop
- episode_budget: an episode with max_model_s=2 whose reply holds 4 blocks, each
  computing for about 1 s and then moving the robot for 30 s of simulated time (the
  model's time against the budget, which the motion does not count; target: over by at
  most one block)
Each scenario runs in a fresh process (memory freed by one would hide the
next one's growth). A scenario still running after --cap seconds is
interrupted (SIGALRM) so the figures stay measurable on code without the
limits; the code under test may then report the interruption as the block's
error. Targets: peak growth
< 200 MB per block; wall time <= the block limit (+ grace). Usage:
python benchmarks/sandbox_limits.py [--json] [--cap S] [--no-video] [--only NAME ...]
"""

from __future__ import annotations

import argparse
import json
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

SCENARIOS: dict[str, str] = {
    "toggle": "while True:\n    close_gripper()\n    open_gripper()\n",
    "poses_5000": (
        "import math\n"
        "poses = [[0.1 * math.sin(i / 80), 0.35 + 0.05 * (1 - math.cos(i / 80)), 0.4, 0.0]\n"
        "         for i in range(5000)]\n"
        "execute_trajectory(poses)\n"
    ),
    "huge_print": "print('x' * 10 ** 7)\nfor i in range(10 ** 6):\n    print(i)\n",
    "many_calls": "for i in range(5000):\n    detect_object('can')\n",
}
TASK = "pick_rightmost_can"


def _status_mb(field: str) -> float:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith(field + ":"):
            return int(line.split()[1]) / 1024
    return float("nan")


def _reset_peak() -> None:
    Path("/proc/self/clear_refs").write_text("5")


class _CapReachedError(Exception):
    pass


def _alarm(_signum: int, _frame: object) -> None:
    raise _CapReachedError


def _with_cap(cap_s: float, fn: Callable[[], Any]) -> tuple[Any, bool]:
    signal.signal(signal.SIGALRM, _alarm)
    signal.setitimer(signal.ITIMER_REAL, cap_s)
    try:
        return fn(), False
    except _CapReachedError:
        return None, True
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)


def run_block(name: str, code: str, cap_s: float, video: bool) -> dict[str, Any]:
    from trajgen.agent import EpisodeConfig
    from trajgen.prompts import MAIN_TOOLS, bind
    from trajgen.sandbox import Sandbox
    from trajgen.tasks import episode_rng, get_task
    from trajgen.wiring import sim_environment

    task = get_task(TASK)
    config = EpisodeConfig(video=video)
    env = sim_environment(task, task.build_scene(episode_rng(TASK, 0)), config)
    env.begin_attempt(0)
    sb = Sandbox(bind(MAIN_TOOLS, env))
    try:
        sb.start(wait=True)
        rss0 = _status_mb("VmRSS")
        sim0 = env.world.time
        _reset_peak()
        t0 = time.perf_counter()
        result, interrupted = _with_cap(cap_s, lambda: sb.run(code))
        wall = time.perf_counter() - t0
        row = {
            "scenario": name,
            "video": video,
            "rss_before_mb": round(rss0, 1),
            "peak_growth_mb": round(_status_mb("VmHWM") - rss0, 1),
            "kept_growth_mb": round(_status_mb("VmRSS") - rss0, 1),
            "wall_s": round(wall, 2),
            "sim_s": round(env.world.time - sim0, 2),
            "calls": None if result is None else len(result.calls),
            "ended": "interrupted at the cap"
            if interrupted
            else (result.error or "ok").strip().splitlines()[-1][:140],
        }
    finally:
        sb.close()
        env.close()
    return row


def run_episode_budget(cap_s: float) -> dict[str, Any]:
    from trajgen.agent import EpisodeConfig
    from trajgen.llm import ScriptedLLM
    from trajgen.wiring import run_episode

    block = (
        "```python\nimport math\ns = 0.0\nfor i in range(4_000_000):\n    s += i\n"
        "poses = [[0.1 * math.sin(i / 40), 0.35, 0.4, 0.0] for i in range(600)]\n"
        "execute_trajectory(poses)\n```\n"
    )
    reply = "Four long computations and motions.\n" + block * 4
    config = EpisodeConfig(video=False, max_attempts=1, max_model_s=2.0)
    t0 = time.perf_counter()
    record, interrupted = _with_cap(
        cap_s, lambda: run_episode(TASK, ScriptedLLM([reply] * 3), config=config)
    )
    wall = time.perf_counter() - t0
    blocks = [] if record is None else [b for t in record.attempts[0].turns for b in t.blocks]
    own = [b.duration_s - sum(c.duration_s or 0.0 for c in b.calls) for b in blocks]
    return {
        "scenario": "episode_budget",
        "budget_s": config.max_model_s,
        "model_s": round(sum(own), 2),
        "wall_s": round(wall, 2),
        "blocks_run": len(blocks),
        "longest_block_s": round(max((b.duration_s for b in blocks), default=0.0), 2),
        "ended": "interrupted at the cap" if interrupted else record.end_reason,
    }


def run_one(name: str, cap_s: float, video: bool) -> dict[str, Any]:
    if name == "episode_budget":
        return run_episode_budget(cap_s)
    return run_block(name, SCENARIOS[name], cap_s, video)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--cap", type=float, default=200.0, help="s before a scenario is cut")
    parser.add_argument("--only", nargs="*", default=None)
    parser.add_argument("--no-video", action="store_true", help="record no front-camera video")
    parser.add_argument("--one", default=None, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.one is not None:
        print(json.dumps(run_one(args.one, args.cap, not args.no_video)))
        return
    names = [*SCENARIOS, "episode_budget"]
    rows = []
    for name in names:
        if args.only is not None and name not in args.only:
            continue
        proc = subprocess.run(
            [sys.executable, __file__, "--one", name, "--cap", str(args.cap)]
            + (["--no-video"] if args.no_video else []),
            capture_output=True, text=True, check=False,
        )  # fmt: skip
        lines = proc.stdout.strip().splitlines()
        row = json.loads(lines[-1]) if proc.returncode == 0 and lines else {
            "scenario": name, "failed": proc.stderr.strip().splitlines()[-1:],
        }  # fmt: skip
        rows.append(row)
        if not args.json:
            print(row, flush=True)
    if args.json:
        print(json.dumps(rows, indent=2))


if __name__ == "__main__":
    main()
