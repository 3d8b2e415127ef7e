"""Where an episode's time goes (not a test): a per-phase profile of the scripted reference
episode, with video off and on, interleaved.

Phases (s of the main thread, from cProfile; nested calls are not counted twice):
physics (mj_step), trace (the ground-truth recorder), rendering (camera images for
detection and tracking), perception (boxes, printouts, tracks), planning (the robot's
IK over the poses), video (handing states to the video thread, and waiting for it at
the end), record (writing the JSON), build (scene and world), sandbox (starting worker
processes, waiting for them and for their frames), other (the rest: the controller
between steps, the loop, prompts, the protocol's bookkeeping).
harness_over_physics = (wall - physics_cpu - model latency) / physics_cpu, where
physics_cpu is the main thread's CPU time in mj_step (a run profiled with a CPU-time
clock, interleaved): the wall time of mj_step grows when the render and video threads
take the other core, and that growth is the harness's cost, not the physics'.

Walls and the video ratio come from runs without the profiler (interleaved), whose
overhead would count as harness; so does cpu_unprofiled, the episode's CPU s over all
threads of the process and its sandbox workers (and the template they fork from;
TRAJGEN_SANDBOX_TEMPLATE=off starts them cold).

python benchmarks/episode.py [--json] [--task pick_rightmost_can] [--rounds 3]
"""

from __future__ import annotations

import argparse
import cProfile
import json
import pstats
import resource
import statistics
import tempfile
import time
from pathlib import Path

from measure import machine  # first: pins thread pools before numpy loads

# isort: split

from trajgen.agent import EpisodeConfig, SilentObserver
from trajgen.sandbox.forking import template_cpu_s
from trajgen.wiring import RunOptions, run_episode

PHASES: dict[str, tuple[tuple[str, str], ...]] = {
    "physics": (("~", "<built-in method mujoco._functions.mj_step>"),),
    "trace": (("recording.py", "sample"), ("recording.py", "recording")),
    "rendering": (("world.py", "render"),),
    "perception": (("detect.py", "detect"), ("tracking.py", "track")),
    "planning": (("sim_arm.py", "plan"),),
    "video": (("video.py", "capture"), ("video.py", "close")),
    "record": (("record.py", "save"),),
    "build": (("world.py", "__init__"), ("environments/sim.py", "__init__")),
    "sandbox": (
        ("sandbox.py", "__init__"),
        ("sandbox.py", "configure"),
        ("sandbox.py", "kill"),
        ("protocol.py", "read"),
    ),
}


def _phase_times(stats: pstats.Stats) -> dict[str, float]:
    raw = stats.stats  # type: ignore[attr-defined]
    out: dict[str, float] = {}
    for phase, keys in PHASES.items():
        total = 0.0
        for (file, _line, func), (_cc, _nc, tt, ct, _callers) in raw.items():
            for want_file, want_func in keys:
                if func == want_func and (want_file == "~" or file.endswith(want_file)):
                    total += tt if phase == "physics" else ct
        out[phase] = total
    # the tracking frames the recorder renders count as rendering, not as trace
    for (file, _line, func), (_cc, _nc, _tt, _ct, callers) in raw.items():
        if file.endswith("world.py") and func == "render":
            for (cfile, _cl, cfunc), stat in callers.items():
                if cfile.endswith("recording.py") and cfunc == "sample":
                    out["trace"] -= stat[3]
    return out


def _cpu_s() -> float:
    """CPU s (user + system) of this process's threads, of the children it reaped and of
    the sandbox template with the workers it reaped."""
    reaped = resource.getrusage(resource.RUSAGE_CHILDREN)
    return time.process_time() + reaped.ru_utime + reaped.ru_stime + template_cpu_s()


def plain(task: str, video: bool) -> tuple[float, float]:
    """s of wall time and of CPU time of the episode, not profiled (CPU: every thread of
    this process and the sandbox workers it reaped)."""
    config = EpisodeConfig(video=video, max_attempts=1)
    with tempfile.TemporaryDirectory(prefix="trajgen-ep-") as tmp:
        t0, c0 = time.perf_counter(), _cpu_s()
        run_episode(task, config=config, out_dir=Path(tmp), run=RunOptions(SilentObserver()))
        return time.perf_counter() - t0, _cpu_s() - c0


def one(task: str, video: bool, cpu_clock: bool = False) -> dict[str, float]:
    config = EpisodeConfig(video=video, max_attempts=1)
    prof = cProfile.Profile(time.thread_time) if cpu_clock else cProfile.Profile()
    with tempfile.TemporaryDirectory(prefix="trajgen-ep-") as tmp:
        t0 = time.perf_counter()
        prof.enable()
        record = run_episode(
            task, config=config, out_dir=Path(tmp), run=RunOptions(SilentObserver())
        )
        prof.disable()
        wall = time.perf_counter() - t0
    if not record.success_ground_truth:
        raise RuntimeError(f"the reference episode of {task} failed: {record.end_reason}")
    phases = _phase_times(pstats.Stats(prof))
    phases["model"] = record.timings["llm_s"]
    phases["other"] = max(0.0, wall - sum(phases.values()))
    phases["wall"] = wall
    phases["sim_s"] = record.timings["sim_s"]
    return phases


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--task", default="pick_rightmost_can")
    ap.add_argument("--rounds", type=int, default=3)
    args = ap.parse_args()
    one(args.task, False)  # warm: meshes parsed, GL loaded, imports done
    runs: dict[bool, list[dict[str, float]]] = {False: [], True: []}
    physics_cpu: list[float] = []
    for r in range(args.rounds):
        for video in (False, True) if r % 2 == 0 else (True, False):
            runs[video].append(one(args.task, video))
            wall, cpu_s = plain(args.task, video)
            runs[video][-1]["wall_unprofiled"] = wall
            runs[video][-1]["cpu_unprofiled"] = cpu_s
        physics_cpu.append(one(args.task, False, cpu_clock=True)["physics"])
    cpu = statistics.median(physics_cpu)
    out: dict[str, object] = {**machine(), "task": args.task, "rounds": args.rounds}
    out["physics_cpu_s"] = round(cpu, 3)
    for video, rs in runs.items():
        for r in rs:
            r["harness_over_physics"] = (r["wall_unprofiled"] - cpu - r["model"]) / cpu
        key = "video_on" if video else "video_off"
        out[key] = {k: round(statistics.median(r[k] for r in rs), 3) for k in rs[0]}
    ratios = [
        on["wall_unprofiled"] / off["wall_unprofiled"]
        for on, off in zip(runs[True], runs[False], strict=True)
    ]
    out["video_wall_ratio_median"] = round(statistics.median(ratios), 3)
    out["video_wall_ratio_range"] = [round(min(ratios), 3), round(max(ratios), 3)]
    if args.json:
        print(json.dumps(out))
        return
    for k, v in out.items():
        print(f"{k:26s} {v}")


if __name__ == "__main__":
    main()
