"""Drive trajgen's Gymnasium environment without training anything: N episodes with the
scripted reference's replies as the policy, then the same N again with replies replayed
from the response cache the first pass recorded (record once, replay offline).

The policy is the scripted reference (not a language model), so every row is labelled
so; it answers the plan and summary requests with the task's reference policy and the
judge's with the task's table-only judge, as `trajgen run --llm reference` does.

    python scripts/gym_drive.py                       # 10 episodes per pass
    python scripts/gym_drive.py --episodes 2 --task push_can_right
    python scripts/gym_drive.py --cache recordings/   # keep the recorded replies
"""

from __future__ import annotations

import argparse
import os
import resource
import sys
import tempfile
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("PYOPENGL_PLATFORM", "egl")

import gymnasium

import trajgen.gym
from trajgen.agent import EpisodeSpec
from trajgen.llm import LLM, CachedLLM, ReplayLLM, ResponseCache
from trajgen.sandbox.forking import template_cpu_s
from trajgen.wiring import assemble

Policy = Callable[[Mapping[str, Any]], str]
LABEL = "scripted reference (not a language model)"


def answering(plan: LLM, judge: LLM) -> Policy:
    """A policy from two backends: judge answers the judge's requests, plan the rest;
    each gets exactly the request (messages and sampling settings) a model would."""

    def policy(info: Mapping[str, Any]) -> str:
        llm = judge if info["phase"] == "judge" else plan
        return llm.complete(info["messages"], params=info["params"]).text

    return policy


def drive(env: gymnasium.Env[Any, str], policy: Policy, seed: int) -> dict[str, Any]:
    """One episode of env on seed, every reply from policy; its end info and totals."""
    t0 = time.perf_counter()
    _, info = env.reset(seed=seed)
    steps, reward, over = 0, 0.0, False
    while not over:
        _, reward, terminated, truncated, info = env.step(policy(info))
        steps += 1
        over = terminated or truncated
    return info | {
        "reward": reward,
        "steps": steps,
        "truncated": truncated,
        "wall_s": time.perf_counter() - t0,
    }


def cpu_s() -> float:
    """CPU s of this process, its finished children and the sandbox template with the
    workers it reaped."""
    me = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime + kids.ru_utime + kids.ru_stime + template_cpu_s()


def run_pass(name: str, env: gymnasium.Env[Any, str], policy: Policy, n: int) -> int:
    """n episodes (seeds 0..n-1), a line each and a total; the number of successes."""
    print(f"\n{name}")
    t0, c0, wins = time.perf_counter(), cpu_s(), 0
    for seed in range(n):
        r = drive(env, policy, seed)
        wins += r["reward"] == 1.0
        print(
            f"  seed {seed}: reward {r['reward']:.1f}, {r['end_reason']}, "
            f"{'truncated' if r['truncated'] else 'terminated'} after {r['steps']} steps, "
            f"model's verdict {r['verdict']}, {r['wall_s']:.1f} s"
        )
    wall, cpu = time.perf_counter() - t0, cpu_s() - c0
    print(
        f"  {wins}/{n} successes; {wall:.1f} s wall, {cpu:.1f} s CPU, {wall / n:.1f} s per episode"
    )
    return wins


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--episodes", type=int, default=10, help="episodes per pass")
    parser.add_argument("--task", default="place_apple_in_bowl", help="a task id")
    parser.add_argument("--cache", type=Path, help="response cache directory (default: temp)")
    args = parser.parse_args(argv)

    spec = EpisodeSpec.from_fields(task=args.task, llm="reference")
    reference = assemble(spec)  # the backends `trajgen run --llm reference` uses
    assert reference.llm is not None and reference.judge_llm is not None
    env = gymnasium.make(
        trajgen.gym.env_id(args.task), llm="reference", keep_files=False, video="none"
    )
    with tempfile.TemporaryDirectory(prefix="trajgen-gym-cache-") as tmp:
        root = args.cache or Path(tmp)
        recording = ResponseCache(root, "record")
        record = answering(
            CachedLLM(reference.llm, recording), CachedLLM(reference.judge_llm, recording)
        )
        first = run_pass(f"{LABEL}, recording its replies in {root}", env, record, args.episodes)
        replaying = ResponseCache(root, "replay")
        replay = answering(
            ReplayLLM(reference.llm.provider, reference.llm.model, replaying),
            ReplayLLM(reference.judge_llm.provider, reference.judge_llm.model, replaying),
        )
        second = run_pass(
            f"{LABEL}, replayed from the cache (no policy runs)", env, replay, args.episodes
        )
        print(
            f"\nrecorded {recording.writes} replies; replayed {replaying.hits}, "
            f"{replaying.misses} not found"
        )
    env.close()
    return 0 if first == second == args.episodes else 1


if __name__ == "__main__":
    sys.exit(main())
