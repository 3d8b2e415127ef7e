"""Overlays are user geoms of the rendered scene; the video shows them and the caption."""

from __future__ import annotations

import itertools
from pathlib import Path

import imageio.v2 as imageio
import mujoco
import numpy as np
import pytest

from trajgen.agent.config import EpisodeConfig
from trajgen.sim import World
from trajgen.tasks import episode_rng, get_task
from trajgen.viz import OVERLAYS, BoxMark, OverlayFrame, OverlayTimeline, draw, parse_overlays
from trajgen.viz.overlays import Text, draw_texts, simplified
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


def _off_polyline(points: np.ndarray, keep: np.ndarray) -> float:
    """Largest distance (m) of points from the polyline through points[keep]."""
    worst = 0.0
    for i, j in itertools.pairwise(keep):
        a, b = points[i], points[j]
        seg = points[i : j + 1]
        t = np.clip((seg - a) @ (b - a) / max(float((b - a) @ (b - a)), 1e-18), 0, 1)
        worst = max(worst, float(np.linalg.norm(seg - (a + t[:, None] * (b - a)), axis=1).max()))
    return worst


def test_paths_are_drawn_with_the_points_that_shape_them() -> None:
    line = np.column_stack([np.linspace(0, 0.5, 501), np.zeros(501), np.zeros(501)])
    np.testing.assert_array_equal(simplified(line, 0.001), [0, 500])  # straight: its ends
    k = np.arange(300)
    curve = np.column_stack([0.2 * np.sin(k / 30), 0.4 + 0.001 * k, np.full(300, 0.2)])
    keep = simplified(curve, 0.001)
    assert keep[0] == 0 and keep[-1] == 299 and np.all(np.diff(keep) > 0)
    assert len(keep) < 60  # of 300
    assert _off_polyline(curve, keep) < 0.003  # within a pixel of the video
    corner = np.vstack([line[:101], np.column_stack([np.full(100, 0.1), line[1:101, 0],
                                                     np.zeros(100)])])  # fmt: skip
    keep = simplified(corner, 0.001)
    assert len(keep) == 3 and _off_polyline(corner, keep) < 0.003  # the corner stays
    assert list(simplified(line[:2], 0.001)) == [0, 1] and len(simplified(line[:0], 0.001)) == 0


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


def test_labels_and_caption_are_drawn_on_the_image_where_the_scene_puts_them() -> None:
    task = get_task("pick_rightmost_can")
    world = World(task.build_scene(episode_rng(task.id, 0, 0)))
    try:
        mark = BoxMark("can 1", (0.0, 0.46, 0.05), 0.1, 0.2, 0.1, 0.3)
        frame = OverlayFrame(boxes=(mark,), gripper=(0.1, 0.4, 0.3), caption=("caption",))
        r = mujoco.Renderer(world.model, height=240, width=320)
        r.update_scene(world.data, camera="top")
        texts: list[Text] = []
        n0 = r.scene.ngeom
        draw(r.scene, frame, OVERLAYS, texts=texts)
        labelled = [r.scene.geoms[i].label for i in range(n0, r.scene.ngeom)]
        assert not any(labelled)  # MuJoCo draws no text: it is handed over
        assert [t.text for t in texts] == ["can 1", "gripper open 0 cm", "caption"]
        image = np.asarray(r.render()).copy()
        r.close()
        before = image.copy()
        info = world.camera_info("top", 320, 240)
        draw_texts(image, info, texts)
        changed = np.abs(image.astype(int) - before).sum(axis=2) > 0
        # each label lies just above and right of the pixel its point projects to
        corner = texts[0].pos
        assert corner is not None
        cam = (np.asarray(corner) - info.world_from_camera[:3, 3]) @ info.world_from_camera[:3, :3]
        u = info.fx * cam[0] / cam[2] + info.cx
        v = info.fy * cam[1] / cam[2] + info.cy
        near = changed[max(0, round(v) - 16) : round(v), round(u) : round(u) + 40]
        assert near.mean() > 0.3
        assert changed[:10].all()  # the caption strip across the top
        assert not changed[200:, :40].any()  # nothing far from every label
    finally:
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
