"""What video and overlays cost (not a test): whole episodes, and one frame's rendering.

episodes: the scripted reference episode of a task with video off, video on without
overlays, and video on with every overlay, interleaved in rounds (measure.compare);
ratios are baseline (video off) time / variant time, so 1 / ratio - 1 is the added cost.
frame: one video frame of the episode's scene (two panels, 480x360 each) as the video
thread renders it, on the robot's full meshes (baseline) and on the video's decimated ones,
without and with the overlays (user geoms: boxes, 100-pose plan, 300-point executed path,
gripper; their labels and the caption drawn on the image), interleaved; ratios are
baseline time / variant time.

python benchmarks/video.py [--json] [--task pick_rightmost_can] [--episode-cap 600]
"""

from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path

from measure import compare, machine  # first: pins thread pools before numpy loads

# isort: split

import mujoco
import numpy as np

from trajgen.agent import EpisodeConfig, SilentObserver
from trajgen.sim import World
from trajgen.sim.cameras import ROBOT_GROUP, RenderContext
from trajgen.sim.lod import decimated
from trajgen.sim.scene import HIDDEN_GROUP
from trajgen.sim.video import MESH_DETAIL
from trajgen.tasks import episode_rng, get_task
from trajgen.viz import BoxMark, OverlayTimeline
from trajgen.wiring import RunOptions, run_episode

SIZE = (480, 360)


def episode(task: str, video: bool, overlays: tuple[str, ...] | None) -> None:
    config = EpisodeConfig(video=video, max_attempts=1, **({} if overlays is None else
                                                            {"overlays": overlays}))  # fmt: skip
    with tempfile.TemporaryDirectory(prefix="trajgen-video-") as tmp:
        record = run_episode(
            task, config=config, out_dir=Path(tmp), run=RunOptions(SilentObserver())
        )
    if not record.success_ground_truth:
        raise RuntimeError(f"the reference episode of {task} failed: {record.end_reason}")


def frame_variants(task_id: str) -> dict[str, object]:
    """One frame as the video thread renders it: both panels through one context with
    samples=0; "full_meshes" on the model's own meshes (the baseline), "plain" on the
    video's decimated robot meshes, "overlays" on those with every overlay."""
    task = get_task(task_id)
    world = World(task.build_scene(episode_rng(task.id, 0, 0)))
    tl = OverlayTimeline(task.instruction)
    tl.boxes(0.0, [BoxMark(f"can {i}", (0.2 * i - 0.2, 0.5, 0.06), 0.06, 0.06, 0.12, 0.0)
                   for i in range(3)])  # fmt: skip
    tl.plan(0.0, np.column_stack([np.linspace(-0.2, 0.2, 100), np.full(100, 0.5),
                                  np.linspace(0.3, 0.1, 100)]), 1, 1)  # fmt: skip
    for k in range(300):
        tl.sample(0.001 * k, (0.2 * np.sin(k / 30), 0.4 + 0.001 * k, 0.2), 0.08, k > 150)
    painters = (tl.painter(aspect=SIZE[0] / SIZE[1]), tl.painter(caption=False))
    contexts = {}
    for name, keep in (("full", 1.0), ("light", MESH_DETAIL)):
        m = decimated(world.model, (ROBOT_GROUP,), keep)
        m.vis.quality.offsamples = 0
        contexts[name] = RenderContext(m)
    views = []
    for cam in ("behind", "top"):
        opt = mujoco.MjvOption()
        opt.geomgroup[ROBOT_GROUP] = 1 if world.cameras[cam].show_robot else 0
        opt.geomgroup[HIDDEN_GROUP] = 0
        views.append((cam, world.model.camera(cam).id, opt))

    def render(meshes: str, decorate: bool) -> None:
        ctx = contexts[meshes]
        for (cam, cid, opt), painter in zip(views, painters, strict=True):
            ctx.update(world.data, cid, opt)
            if decorate:
                painter.decorate(ctx.scene, 0.5)
            image = ctx.rgb(*SIZE)
            if decorate:
                painter.annotate(image, world.camera_info(cam, *SIZE), 0.5)

    return {
        "full_meshes": lambda: render("full", False),
        "plain": lambda: render("light", False),
        "overlays": lambda: render("light", True),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--task", default="pick_rightmost_can")
    ap.add_argument("--episode-cap", type=float, default=600.0, help="s for the episodes")
    ap.add_argument("--skip-episodes", action="store_true")
    args = ap.parse_args()
    out: dict[str, object] = {**machine(), "task": args.task}
    fv = frame_variants(args.task)
    frame = compare(fv, baseline="full_meshes", time_cap_s=60.0)  # type: ignore[arg-type]
    out["frame"] = frame.summary()
    out["light_meshes_speedup"] = round(frame.ratios["plain"].median, 3)
    out["overlay_cost_per_frame"] = round(
        frame.ratios["plain"].median / frame.ratios["overlays"].median - 1, 3
    )
    if not args.skip_episodes:
        eps = compare(
            {
                "video_off": lambda: episode(args.task, False, None),
                "video_plain": lambda: episode(args.task, True, ()),
                "video_overlays": lambda: episode(args.task, True, None),
            },
            baseline="video_off", min_rounds=4, max_rounds=10, time_cap_s=args.episode_cap,
            tolerance=0.05,
        )  # fmt: skip
        out["episodes"] = eps.summary()
        for k in ("video_plain", "video_overlays"):
            out[f"{k}_added_cost"] = round(1 / eps.ratios[k].median - 1, 3)
    if args.json:
        print(json.dumps(out))
        return
    for k, v in out.items():
        print(f"{k:26s} {v}")


if __name__ == "__main__":
    main()
