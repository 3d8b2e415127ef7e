from pathlib import Path

import imageio_ffmpeg
import numpy as np
import pytest

from trajgen.sim import FrameStream, ObjectSpec, Panel, SceneSpec, World, write_video

SCENE = SceneSpec(
    (
        ObjectSpec("can", "can", 0.0, 0.5),
        ObjectSpec("ball", "ball", 0.0575, 0.5),
        ObjectSpec("sponge", "sponge", -0.25, 0.45),
    )
)


@pytest.fixture(scope="module")
def world() -> World:
    return World(SCENE)


def test_reset_restores_the_initial_state(world: World) -> None:
    world.reset()
    q0 = world.data.qpos.copy()
    world.data.ctrl[world.arm_act[0]] = 0.5
    world.set_object_pose("sponge", [-0.2, 0.45, 0.2])
    world.step(300)
    assert not np.allclose(world.data.qpos, q0)
    world.reset()
    assert np.array_equal(world.data.qpos, q0)
    assert world.time == 0.0


def test_step_and_reset_callbacks(world: World) -> None:
    world.reset()
    calls: list[float] = []
    resets: list[int] = []

    def cb(w: World) -> None:
        calls.append(w.time)

    world.add_step_callback(cb)
    world.add_reset_callback(lambda _w: resets.append(1))
    world.step(7)
    world.remove_step_callback(cb)
    world.step(3)
    world.reset()
    assert len(calls) == 7 and calls == sorted(calls)
    assert resets == [1]


def test_trace_records_poses_and_contacts(world: World) -> None:
    world.reset()
    world.start_recording()
    world.step(50)
    tr = world.stop_recording().trace
    n = len(world.object_names)
    assert tr.time.shape == (11,) and np.allclose(np.diff(tr.time), 0.01)
    assert tr.pos.shape == (11, n, 3) and tr.quat.shape == (11, n, 4)
    assert tr.touching.shape == (11, n, n)
    can, ball, sponge = (tr.index(k) for k in ("can", "ball", "sponge"))
    assert tr.touching[-1, can, ball] and tr.touching[-1, ball, can]
    assert not tr.touching[-1, can, sponge]
    assert tr.touching_table[-1].all() and not tr.touching_robot[-1].any()
    assert tr.pos[-1, can, 2] == pytest.approx(0.06, abs=1e-3)
    assert np.allclose(tr.lowest_z[-1], 0.0, atol=1e-3)
    assert tr.gripper_width[0] == pytest.approx(0.08, abs=1e-3) and not tr.gripper_closed.any()
    assert tr.tcp[0] == pytest.approx([0.0, 0.35, 0.4, 0.0], abs=1e-3)
    with pytest.raises(KeyError, match="objects: \\('can', 'ball', 'sponge'\\)"):
        tr.index("apple")


def test_lifted_object_leaves_the_table(world: World) -> None:
    world.reset()
    world.set_object_pose("sponge", [-0.25, 0.45, 0.1])
    world.start_recording()
    world.step(5)
    tr = world.stop_recording().trace
    i = tr.index("sponge")
    assert not tr.touching_table[-1, i]
    assert tr.lowest_z[-1, i] > 0.08


def test_frames_at_the_configured_rate_and_video(world: World, tmp_path: Path) -> None:
    world.reset()
    world.start_recording(
        [
            FrameStream("front", fps=10, width=160, height=120),
            FrameStream("top", fps=4, width=64, height=48, depth=True, segmentation=True),
        ]
    )
    world.step_for(1.0)
    rec = world.stop_recording()
    front, top = rec.frames["front"], rec.frames["top"]
    assert len(front) in (10, 11) and len(top) in (4, 5)
    assert np.allclose(np.diff([f.time for f in front]), 0.1, atol=0.011)
    assert front[0].rgb is not None and front[0].rgb.shape == (120, 160, 3)
    assert front[0].depth is None and top[0].depth is not None and top[0].segmentation is not None
    path = write_video(tmp_path / "v.mp4", front, fps=10)
    reader = imageio_ffmpeg.read_frames(str(path))
    meta = next(reader)
    n_read = sum(1 for _ in reader)
    assert n_read == len(front) and tuple(meta["size"]) == (160, 120)


def test_video_streams_to_disk_and_matches_rendered_frames(world: World, tmp_path: Path) -> None:
    world.reset()
    video = world.video_writer(Panel("front", 160), tmp_path / "s.mp4", fps=10, height=120)
    world.start_recording([FrameStream("front", fps=10, width=160, height=120)], video)
    world.step_for(1.0)
    rec = world.stop_recording()
    world.reset()  # a second attempt continues the same file
    world.start_recording((), video)
    world.step_for(0.5)
    world.stop_recording()
    with pytest.raises(ValueError, match="repeat must be >= 1"):
        video.capture(world.data, repeat=0)
    video.capture(world.data, repeat=4)  # a still: rendered once, four frames
    path = video.close()
    assert path is not None and video.frames == len(rec.frames["front"]) + 6 + 4
    reader = imageio_ffmpeg.read_frames(str(path))
    meta = next(reader)
    images = [np.frombuffer(b, np.uint8).reshape(120, 160, 3) for b in reader]
    assert len(images) == video.frames and tuple(meta["size"]) == (160, 120)
    # the streamed frame shows what the in-memory render of the same state showed
    first = rec.frames["front"][0].rgb
    assert first is not None
    assert np.abs(images[0].astype(int) - first.astype(int)).mean() < 6  # H.264 loss only
    still = [im.astype(int) for im in images[-4:]]
    assert all(np.abs(im - still[0]).mean() < 1 for im in still)
    assert np.abs(still[0] - images[-5].astype(int)).mean() < 6  # the state it held


def test_a_deferred_video_renders_at_close_or_not_at_all(world: World, tmp_path: Path) -> None:
    world.reset()
    paths = {k: tmp_path / f"{k}.mp4" for k in ("live", "kept", "dropped")}
    writers = {
        k: world.video_writer(Panel("front", 160), p, fps=10, height=120, deferred=k != "live")
        for k, p in paths.items()
    }
    for _ in range(5):
        world.step_for(0.1)
        for w in writers.values():
            w.capture(world.data)
    assert not paths["kept"].exists() and not paths["dropped"].exists()  # nothing rendered yet
    writers["dropped"].discard()
    assert writers["dropped"].close() is None and not paths["dropped"].exists()
    live, kept = writers["live"].close(), writers["kept"].close()
    assert live is not None and kept is not None and writers["kept"].frames == 5

    def images(p: Path) -> list[np.ndarray]:
        reader = imageio_ffmpeg.read_frames(str(p))
        next(reader)
        return [np.frombuffer(b, np.uint8).reshape(120, 160, 3).astype(int) for b in reader]

    for a, b in zip(images(live), images(kept), strict=True):
        assert np.abs(a - b).mean() < 0.5  # the same frames, rendered later


def test_a_video_without_frames_leaves_no_file(world: World, tmp_path: Path) -> None:
    video = world.video_writer(Panel("front", 160), tmp_path / "none.mp4", fps=10, height=120)
    assert video.close() is None and not (tmp_path / "none.mp4").exists()


def test_unknown_camera_names_the_valid_ones(world: World) -> None:
    with pytest.raises(KeyError, match="cameras: \\['behind', 'front', 'top'\\]"):
        world.render("wrist")
    with pytest.raises(KeyError, match="cameras"):
        world.start_recording([FrameStream("side")])
