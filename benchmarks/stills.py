"""What an episode's stills cost (not a test): the scripted reference episode with video
off, its record written, with the stills and without them (the recorder left out),
interleaved rounds.

CPU is the process's (time.process_time: every thread, the render thread's too), per
episode; render_cpu_s: the process's CPU inside StillsRecorder.render (the end's
renders and JPEG encodings); the rest of the difference is the per-step state copies.
bytes: the stills' files of the last episode.

python benchmarks/stills.py [--json] [--task place_apple_in_bowl] [--rounds 5]
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
import time
from pathlib import Path

from measure import machine  # first: pins thread pools before numpy loads

# isort: split

import trajgen.wiring.episode as episode_module
from trajgen.agent import EpisodeConfig, SilentObserver
from trajgen.environments.stills import Still, StillsRecorder
from trajgen.sim import World
from trajgen.wiring import RunOptions, run_episode

RENDER_CPU: list[float] = []
"""s of process CPU of each StillsRecorder.render."""


class _Timed(StillsRecorder):
    def render(self) -> tuple[Still, ...]:
        t0 = time.process_time()
        out = super().render()
        RENDER_CPU.append(time.process_time() - t0)
        return out


class _Off:
    """No stills: what run_parts did before them."""

    def __init__(self, world: World) -> None:
        pass

    def render(self) -> tuple[Still, ...]:
        return ()


def one(task: str, stills: bool) -> tuple[float, int]:
    """(CPU s of the episode, bytes of its stills)."""
    episode_module.StillsRecorder = _Timed if stills else _Off  # type: ignore[misc]
    config = EpisodeConfig(video="none", max_attempts=1)
    with tempfile.TemporaryDirectory(prefix="trajgen-stills-") as tmp:
        t0 = time.process_time()
        record = run_episode(
            task, config=config, out_dir=Path(tmp), run=RunOptions(SilentObserver())
        )
        cpu = time.process_time() - t0
        size = sum(f.stat().st_size for f in Path(tmp).glob("*.stills/*"))
    if not record.success_ground_truth:
        raise RuntimeError(f"the reference episode of {task} failed: {record.end_reason}")
    return cpu, size


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--task", default="place_apple_in_bowl")
    ap.add_argument("--rounds", type=int, default=5)
    args = ap.parse_args()
    one(args.task, True)  # warm: meshes parsed, GL loaded, imports done
    RENDER_CPU.clear()
    cpu: dict[bool, list[float]] = {False: [], True: []}
    size = 0
    for r in range(args.rounds):
        for stills in (False, True) if r % 2 == 0 else (True, False):
            c, s = one(args.task, stills)
            cpu[stills].append(c)
            size = s or size
    off, on = statistics.median(cpu[False]), statistics.median(cpu[True])
    out: dict[str, object] = {**machine(), "task": args.task, "rounds": args.rounds}
    out["cpu_s_without"] = round(off, 3)
    out["cpu_s_with"] = round(on, 3)
    out["cpu_s_difference"] = round(on - off, 3)
    out["render_cpu_s"] = round(statistics.median(RENDER_CPU), 3)
    out["bytes"] = size
    if args.json:
        print(json.dumps(out))
        return
    for k, v in out.items():
        print(f"{k:18s} {v}")


if __name__ == "__main__":
    main()
