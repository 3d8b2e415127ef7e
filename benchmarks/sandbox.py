"""Sandbox speed: worker start-up and the round trip of typical blocks.

Measures, with real confined workers (seccomp + Landlock where available):
- start: Sandbox() to the worker being ready (fresh interpreter, numpy and the
  allowed modules imported, confinement applied), over fresh sandboxes started cold;
- start_prestarted: the same when the thread's pre-started worker had 1 s to start
  (as when an episode ran before: only the settings and the confinement remain);
- starts: forked from the template against cold (TRAJGEN_SANDBOX_TEMPLATE=off),
  interleaved: wall to ready, and the CPU of a start to ready and its close (this
  process's threads, the worker, the template's share), per start;
- pss_live_workers: PSS of N live workers that each ran a numpy block, template
  against cold (the template's own PSS given apart and in the total per worker);
- restart: a block that times out, until the replacement worker is ready;
- typical block: define a helper, build 100 poses, one execute_trajectory
  call that validates them in the parent (the issue's target, < 20 ms);
- a 500-pose block and an empty block (the floor of one round trip);
- the static check alone on the typical block.
Targets: start < 300 ms, typical block < 20 ms. Usage:
python benchmarks/sandbox.py [--json] [--repeats N]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import time
from collections.abc import Callable
from pathlib import Path

from trajgen.sandbox import Sandbox, SandboxLimits, discard_spare, screen_code
from trajgen.sandbox.forking import template_cpu_s, template_pid
from trajgen.sandbox.sandbox import TEMPLATE_SWITCH
from trajgen.trajectory import validate_trajectory

TYPICAL = """
import math
def arc(cx, cy, r, n, z):
    return [[cx + r * math.cos(math.pi * i / (n - 1)), cy + r * math.sin(math.pi * i / (n - 1)),
             z, 0.0] for i in range(n)]
poses = arc(0.0, 0.5, 0.1, 100, 0.15)
execute_trajectory(poses)
print(len(poses))
"""

LONG = """
import numpy as np
t = np.linspace(0.0, 1.0, 500)
poses = np.column_stack([0.1 * np.cos(t), 0.5 + 0.1 * np.sin(t), 0.1 + 0.05 * t, 0 * t])
execute_trajectory(poses)
"""


def _execute(poses: object) -> None:
    validate_trajectory(poses)


API = {"execute_trajectory": _execute, "detect_object": lambda name: None}


def _stats_ms(samples: list[float]) -> dict[str, float]:
    ordered = sorted(samples)
    return {
        "median_ms": round(statistics.median(ordered) * 1e3, 3),
        "p90_ms": round(ordered[int(0.9 * (len(ordered) - 1))] * 1e3, 3),
        "max_ms": round(ordered[-1] * 1e3, 3),
    }


def _time(fn: Callable[[], object], repeat: int) -> list[float]:
    fn()
    out = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return out


def _cpu_s() -> float:
    """CPU s of this process's threads, the children it reaped and the template's share."""
    reaped = resource.getrusage(resource.RUSAGE_CHILDREN)
    return time.process_time() + reaped.ru_utime + reaped.ru_stime + template_cpu_s()


def _pss_mb(pid: int) -> float:
    for line in Path(f"/proc/{pid}/smaps_rollup").read_text().splitlines():
        if line.startswith("Pss:"):
            return int(line.split()[1]) / 1024
    return 0.0


def start_costs(n: int) -> dict[str, dict[str, float]]:
    """Wall to ready and CPU per start and close, template against cold, interleaved."""
    walls: dict[str, list[float]] = {"template": [], "cold": []}
    cpus: dict[str, list[float]] = {"template": [], "cold": []}
    discard_spare()
    for i in range(n + 1):
        for mode in ("template", "cold") if i % 2 == 0 else ("cold", "template"):
            os.environ[TEMPLATE_SWITCH] = "on" if mode == "template" else "off"
            c0, t0 = _cpu_s(), time.perf_counter()
            sb = Sandbox(API, prestart=False)
            sb.start(wait=True)
            wall = time.perf_counter() - t0
            sb.close()
            if i:  # the first round starts the template
                walls[mode].append(wall)
                cpus[mode].append(_cpu_s() - c0)
    os.environ.pop(TEMPLATE_SWITCH, None)
    return {
        mode: _stats_ms(walls[mode]) | {"cpu_mean_ms": round(statistics.mean(cpus[mode]) * 1e3, 1)}
        for mode in walls
    }


def pss_live(n: int) -> dict[str, dict[str, float]]:
    """MB of PSS of n live workers that each ran a numpy block, template against cold."""
    out = {}
    for mode in ("template", "cold"):
        os.environ[TEMPLATE_SWITCH] = "on" if mode == "template" else "off"
        discard_spare()
        sandboxes = [Sandbox(API, prestart=False) for _ in range(n)]
        try:
            for sb in sandboxes:
                assert sb.run("x = np.linspace(0, 1, 1000).sum()\nprint(x)").ok
            time.sleep(0.5)
            workers = sum(_pss_mb(sb.worker_pid or 0) for sb in sandboxes)
            template = template_pid()
            shared = _pss_mb(template) if mode == "template" and template else 0.0
        finally:
            for sb in sandboxes:
                sb.close()
        out[mode] = {
            "workers_mb": round(workers, 1),
            "template_mb": round(shared, 1),
            "per_worker_mb": round((workers + shared) / n, 1),
        }
    os.environ.pop(TEMPLATE_SWITCH, None)
    return out


def measure(repeats: int) -> dict[str, object]:
    starts = []
    discard_spare()
    for _ in range(max(5, repeats // 20)):
        t0 = time.perf_counter()
        sb = Sandbox(API, prestart=False)
        sb.start(wait=True)
        starts.append(time.perf_counter() - t0)
        sb.close()
    warm = []
    first = Sandbox(API)
    first.start()
    first.close()  # leaves this thread a pre-started worker
    for _ in range(max(5, repeats // 20)):
        time.sleep(1.0)  # an episode running
        t0 = time.perf_counter()
        sb = Sandbox(API)
        sb.start(wait=True)
        warm.append(time.perf_counter() - t0)
        sb.close()

    restarts = []
    with Sandbox(API, SandboxLimits(timeout_s=0.2)) as sb:
        conf = sb.confinement
        for _ in range(5):
            t0 = time.perf_counter()
            result = sb.run("while True:\n    pass")
            assert result.restarted
            t1 = time.perf_counter()
            sb.start(wait=True)
            restarts.append(time.perf_counter() - t1)
            assert t1 - t0 >= 0.2

    with Sandbox(API) as sb:
        sb.start(wait=True)

        def run(code: str) -> None:
            result = sb.run(code)
            assert result.ok, result.error

        typical = _time(lambda: run(TYPICAL), repeats)
        long = _time(lambda: run(LONG), repeats)
        empty = _time(lambda: run("pass"), repeats)
    check = _time(lambda: screen_code(TYPICAL), repeats)
    by_mode = start_costs(max(10, repeats // 10))
    pss = pss_live(8)
    return {
        "benchmark": "sandbox",
        "confinement": {"seccomp": conf.seccomp, "landlock_abi": conf.landlock_abi},
        "repeats": repeats,
        "start": _stats_ms(starts),
        "start_prestarted": _stats_ms(warm),
        "restart_after_timeout": _stats_ms(restarts),
        "typical_block_100_poses": _stats_ms(typical),
        "block_500_poses_numpy": _stats_ms(long),
        "empty_block": _stats_ms(empty),
        "static_check_typical": _stats_ms(check),
        "starts": by_mode,
        "pss_live_workers": {"n": 8, **pss},
        "targets": {"start_ms": 300, "typical_block_ms": 20},
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="print one JSON line")
    parser.add_argument("--repeats", type=int, default=200)
    args = parser.parse_args()
    results = measure(args.repeats)
    if args.json:
        print(json.dumps(results))
        return
    print(f"confinement: {results['confinement']}")
    for key in (
        "start",
        "start_prestarted",
        "restart_after_timeout",
        "typical_block_100_poses",
        "block_500_poses_numpy",
        "empty_block",
        "static_check_typical",
    ):
        s = results[key]
        assert isinstance(s, dict)
        print(
            f"{key:26s} median {s['median_ms']:8.2f} ms  p90 {s['p90_ms']:8.2f} ms  "
            f"max {s['max_ms']:8.2f} ms"
        )
    print(f"starts (template vs cold): {results['starts']}")
    print(f"PSS of live workers: {results['pss_live_workers']}")
    print("targets: start < 300 ms, typical block < 20 ms")


if __name__ == "__main__":
    main()
