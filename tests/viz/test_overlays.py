"""Overlays are user geoms of the rendered scene; the video shows them and the caption."""

from __future__ import annotations

from pathlib import Path

import imageio.v2 as imageio
import mujoco
import numpy as np
import pytest

from trajgen.agent.config import EpisodeConfig
from trajgen.sim import World
from trajgen.tasks import episode_rng, get_task
from trajgen.viz import OVERLAYS, BoxMark, OverlayFrame, OverlayTimeline, draw, parse_overlays
from trajgen.wiring.episode import run_episode


def test_parse_overlays_names_valid_choices() -> None:
    assert parse_overlays("all") == OVERLAYS
    assert parse_overlays("none") == ()
    assert parse_overlays("path,boxes") == ("boxes", "path")
    with pytest.raises(ValueError, match="valid: a comma list of boxes, path"):
        parse_overlays("boxes,arrows")


def test_config_rejects_unknown_overlay() -> None:
    with pytest.raises(ValueError, match="unknown overlay"):
        EpisodeConfig(overlays=("halo",))


def test_timeline_follows_attempts_and_progress() -> None:
    tl = OverlayTimeline("pick the can")
    tl.boxes(0.0, [BoxMark("can 1", (0.1, 0.5, 0.05), 0.06, 0.06, 0.1, 0.0)])
    poses = np.array([[0.0, 0.3, 0.4], [0.1, 0.4, 0.3], [0.2, 0.5, 0.2]])
    tl.plan(1.0, poses, block=2, trajectory=1)
    tl.sample(1.5, (0.1, 0.41, 0.3), 0.08, False)
    tl.new_epoch()
    tl.sample(0.2, (0.0, 0.3, 0.4), 0.08, True)
    at = tl.follower()
    # a follower made now starts at the current (second) attempt
    f = at(0.5)
    assert f.boxes == () and f.gripper_closed and len(f.executed) == 1
    early = tl.frame(0, 0.5)
    assert [b.label for b in early.boxes] == ["can 1"] and early.caption == ("pick the can",)
    mid = tl.frame(0, 2.0)
    assert mid.planned_done == 2
    assert mid.caption[1] == "block 2 | trajectory 1 | pose 2/3"
    assert tl.frame(1, 0.5).caption == ("pick the can (attempt 2)",)
    tl.verdicts(3.0, ["model's verdict: completed \u00b7 " + "a long reason " * 6])
    end = tl.frame(1, 3.0).caption
    assert end[1].startswith("model's verdict: completed |")
    assert len(end) > 2 and all(len(line) <= 48 and line.isascii() for line in end)


def _render(world: World, frame: OverlayFrame, overlays: tuple[str, ...]) -> np.ndarray:
    r = mujoco.Renderer(world.model, height=120, width=160)
    try:
        r.update_scene(world.data, camera="top")
        n0 = r.scene.ngeom
        draw(r.scene, frame, overlays, aspect=160 / 120)
        added = r.scene.ngeom - n0
        image = np.asarray(r.render())
    finally:
        r.close()
    return image if added or not overlays else np.zeros(1)


def test_overlays_add_geoms_and_change_the_image() -> None:
    task = get_task("pick_rightmost_can")
    world = World(task.build_scene(episode_rng(task.id, 0, 0)))
    frame = OverlayFrame(
        boxes=(BoxMark("can 1", (0.0, 0.46, 0.05), 0.1, 0.2, 0.1, 0.3),),
        planned=np.array([[-0.2, 0.3, 0.1], [0.0, 0.5, 0.1], [0.2, 0.6, 0.1]]),
        caption=("caption",),
    )
    plain = _render(world, frame, ())
    for name in OVERLAYS[:2]:
        drawn = _render(world, frame, (name,))
        assert drawn.shape == plain.shape and np.abs(drawn.astype(int) - plain).sum() > 0, name
    world.close()


def test_episode_video_is_two_panels_and_shows_overlay_colours(tmp_path: Path) -> None:
    config = EpisodeConfig(max_attempts=1, video_fps=5)
    record = run_episode("pick_rightmost_can", out_dir=tmp_path, config=config)
    assert record.video is not None
    reader = imageio.get_reader(str(tmp_path / record.video))
    frames = [np.asarray(f) for f in reader]
    assert frames[0].shape[:2] == (360, 960)  # the view behind the robot, the top panel
    # the last frames hold the verdict caption: white text on the dark strip, top left
    strip = frames[-1][:30, :300].astype(int)
    assert (strip.min(axis=2) > 200).sum() > 50
    # the executed path (magenta) is drawn in the top panel once the arm has moved
    top = frames[-1][:, 480:].astype(int)
    magenta = (top[..., 0] > 200) & (top[..., 1] < 90) & (top[..., 2] > 170)
    assert magenta.sum() > 20
