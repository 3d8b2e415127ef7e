"""Make the dataset `make check-lerobot` checks: two scripted-reference episodes through
the real bench into a results database, exported as a LeRobot dataset, with every
frame's values written beside it for scripts/check_lerobot.py.

usage: lerobot_fixture.py OUT_DIR   (writes OUT_DIR/bench.db, OUT_DIR/dataset,
OUT_DIR/expected.npz; OUT_DIR is emptied first)
"""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

from trajgen.bench import Experiment, Variant, run_experiment
from trajgen.export import export_lerobot

TASKS = ("push_can_right", "pick_rightmost_can")
FPS = 5


def main(out: Path) -> int:
    shutil.rmtree(out, ignore_errors=True)
    out.mkdir(parents=True)
    db = out / "bench.db"
    run_experiment(Experiment("lerobot-check", TASKS, 1, (Variant(),)), db, workers=2)
    done = export_lerobot(db, out / "dataset", fps=FPS, expected=out / "expected.npz")
    print(
        f"exported {done.episodes} episodes ({done.reference_episodes} scripted reference, "
        f"not a model), {done.frames} frames at {FPS} Hz in {done.wall_s:.1f} s -> {done.out}"
    )
    return 0


if __name__ == "__main__":
    if len(sys.argv) != 2:
        print(__doc__.splitlines()[3], file=sys.stderr)
        sys.exit(2)
    sys.exit(main(Path(sys.argv[1])))
