"""Load a trajgen LeRobot export with LeRobot's own reader and compare every frame with
the values trajgen wrote (run in .venv-lerobot: `make check-lerobot`).

usage: check_lerobot.py DATASET_DIR EXPECTED.npz

Offline (HF_HUB_OFFLINE=1). States, actions, indices, timestamps and task strings must
be equal; each decoded image (LeRobotDataset's float CHW in [0, 1]) must lie within the
codec's tolerance of the image trajgen rendered: mean absolute error at most
MEAN_TOLERANCE and PSNR at least MIN_PSNR_DB. Exit 0 when every frame passes.
"""

from __future__ import annotations

import os
import sys
import time

os.environ["HF_HUB_OFFLINE"] = "1"
os.environ.setdefault("HF_DATASETS_OFFLINE", "1")

import numpy as np

MEAN_TOLERANCE = 3.0
"""Largest mean absolute difference (0-255 levels) of a decoded image from its render."""
MIN_PSNR_DB = 30.0
"""Smallest peak signal-to-noise ratio of a decoded image against its render."""
EXACT = (
    "observation.state",
    "action",
    "timestamp",
    "frame_index",
    "episode_index",
    "index",
    "task_index",
)


def main(root: str, expected_path: str) -> int:
    t0 = time.perf_counter()
    import lerobot
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    ds = LeRobotDataset(repo_id="trajgen/export-check", root=root)
    t_load = time.perf_counter() - t0
    expected = np.load(expected_path, allow_pickle=False)
    print(f"lerobot {lerobot.__version__}, video backend {ds.video_backend}")
    print(ds)
    print(
        f"codebase_version {ds.meta.info['codebase_version']}, robot_type {ds.meta.robot_type},"
        f" fps {ds.fps}, episodes {ds.num_episodes}, frames {ds.num_frames}, "
        f"tasks {list(ds.meta.tasks.index)}"
    )
    n = len(expected["index"])
    failures: list[str] = []
    if len(ds) != n:
        failures.append(f"{len(ds)} frames read, {n} written")
    cameras = [k for k in expected.files if k.startswith("observation.images.")]
    worst_mae = {c: 0.0 for c in cameras}
    worst_psnr = {c: float("inf") for c in cameras}
    for i in range(min(n, len(ds))):
        item = ds[i]
        for key in EXACT:
            got = item[key].numpy()
            if not np.array_equal(got, expected[key][i]):
                failures.append(f"frame {i} {key}: read {got}, written {expected[key][i]}")
        if item["task"] != str(expected["task"][i]):
            failures.append(
                f"frame {i} task: read {item['task']!r}, written {expected['task'][i]!r}"
            )
        for cam in cameras:
            got = item[cam].numpy().transpose(1, 2, 0) * 255.0
            diff = got - expected[cam][i].astype(np.float64)
            mae = float(np.abs(diff).mean())
            mse = float((diff**2).mean())
            psnr = float("inf") if mse == 0 else 10 * np.log10(255.0**2 / mse)
            worst_mae[cam] = max(worst_mae[cam], mae)
            worst_psnr[cam] = min(worst_psnr[cam], psnr)
            if mae > MEAN_TOLERANCE or psnr < MIN_PSNR_DB:
                failures.append(f"frame {i} {cam}: mean abs error {mae:.2f}, PSNR {psnr:.1f} dB")
    wall = time.perf_counter() - t0
    print(f"exact fields equal on {n} frames: {', '.join(EXACT)}, task")
    for cam in cameras:
        print(
            f"{cam}: worst mean abs error {worst_mae[cam]:.2f} levels (tolerance "
            f"{MEAN_TOLERANCE}), worst PSNR {worst_psnr[cam]:.1f} dB (at least {MIN_PSNR_DB})"
        )
    print(f"load {t_load:.1f} s, all frames read and compared in {wall:.1f} s")
    for line in failures[:20]:
        print("MISMATCH", line)
    if failures:
        print(f"FAILED: {len(failures)} mismatches")
        return 1
    print("OK: LeRobotDataset reads the export as written")
    return 0


if __name__ == "__main__":
    if len(sys.argv) != 3:
        print(__doc__.splitlines()[3], file=sys.stderr)
        sys.exit(2)
    sys.exit(main(sys.argv[1], sys.argv[2]))
