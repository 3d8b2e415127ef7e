"""Trackers over camera frames: the weight-free re-segmenting tracker and the SAM 2 video
predictor adapter, on analytic frames and on a recorded push from the simulator against
its ground truth."""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from trajgen.cli.demo import line
from trajgen.perception import Camera, Detection, format_tracks, track_from_trace
from trajgen.perception.sources import RecordedSource, write_recording
from trajgen.perception.synthetic import Cuboid, Cylinder, render, top_down_camera
from trajgen.perception.trackers import (
    Carry,
    ObjectTracks,
    ResegmentTracker,
    Sam2VideoTracker,
    Tracker,
    TrackerSetupError,
)
from trajgen.robots import SimPanda
from trajgen.sim import FrameStream, World
from trajgen.sim.types import Frame, SceneSpec, Trace
from trajgen.tasks import episode_rng, get_task

from .scenes import label
from .standins import DepthBlobSegmenter, FakeSam2Predictor

INFO = top_down_camera(160, 120, eye=(0.0, 0.5, 1.0))
A, B = label(1, "box_1", "box"), label(2, "can_1", "can")


def _synthetic(n: int = 9, hidden: tuple[int, ...] = ()) -> list[Frame]:
    """A box moving 1 cm per frame in +x towards a can that stays; the box is out of view
    in the `hidden` frames."""
    frames = []
    for i in range(n):
        x = -0.15 + 0.01 * i if i not in hidden else 3.0
        shapes = [Cuboid(A, x, 0.5, 0.0, 0.08, 0.05, 0.04), Cylinder(B, 0.1, 0.5, 0.033, 0.12)]
        frames.append(render(INFO, shapes, time=0.2 * i))
    return frames


def _start(frames: list[Frame]) -> list[Detection]:
    box, can = DepthBlobSegmenter().segment(frames[0], "objects")
    return [Detection("box", box.mask), Detection("can", can.mask)]


def test_resegmenting_follows_and_reports_a_lost_object_then_finds_it_again() -> None:
    frames = _synthetic(hidden=(4, 5))
    tracker = ResegmentTracker(DepthBlobSegmenter())
    assert isinstance(tracker, Tracker)
    res = tracker.track(frames, _start(frames))
    assert res.lost() == {"box": (4, 5), "can": ()}
    assert [o.state for o in res.of("box")] == ["seen"] * 4 + ["lost"] * 2 + ["seen"] * 3
    tracks = res.to_tracks()
    box = tracks["box"]
    ok = box.found
    np.testing.assert_allclose(box.position[ok, 0], (-0.15 + 0.01 * np.arange(9))[ok], atol=0.003)
    assert not box.found[4] and not box.found[5] and tracks["can"].found.all()
    np.testing.assert_allclose(tracks["can"].position[:, 0], 0.1, atol=0.002)
    assert "box" in format_tracks(tracks)


def test_between_resegmentations_the_last_mask_is_held() -> None:
    frames = _synthetic(n=7)
    res = ResegmentTracker(DepthBlobSegmenter(), every=3).track(frames, _start(frames))
    states = [o.state for o in res.of("box")]
    assert states == ["seen", "held", "held", "seen", "held", "held", "seen"]
    box = res.to_tracks()["box"]
    # a held mask lags the moving box: its box covers the part still under the old mask
    assert box.position[3, 0] == pytest.approx(-0.12, abs=0.003)
    assert box.position[2, 0] < -0.12 and box.found.all()
    assert res.method == "re-segmented every 3 frames, hold between"


def test_a_shifted_mask_follows_a_steady_motion_between_resegmentations() -> None:
    frames = _synthetic(n=10)
    res = ResegmentTracker(DepthBlobSegmenter(), every=3, carry="shift").track(
        frames, _start(frames)
    )
    box = res.to_tracks()["box"]
    # frames 1-2 hold (no motion seen yet); from frame 4 on the 1 cm/frame motion is carried
    np.testing.assert_allclose(box.position[4:, 0], -0.15 + 0.01 * np.arange(4, 10), atol=0.003)
    assert [o.state for o in res.of("box")][4:6] == ["held", "held"]


def test_masks_are_associated_by_overlap_not_by_order() -> None:
    """Two boxes side by side in y swap their left-to-right order while moving in x:
    the tracks stay with the objects."""
    frames = []
    for i in range(7):
        shapes = [
            Cuboid(A, -0.06 + 0.02 * i, 0.45, 0.0, 0.06, 0.04, 0.04),
            Cuboid(B, 0.06 - 0.02 * i, 0.56, 0.0, 0.06, 0.04, 0.04),
        ]
        frames.append(render(INFO, shapes, time=0.2 * i))
    first, second = DepthBlobSegmenter().segment(frames[0], "objects")
    res = ResegmentTracker(DepthBlobSegmenter()).track(
        frames, [Detection("left one", first.mask), Detection("right one", second.mask)]
    )
    tracks = res.to_tracks()
    step = 0.02 * np.arange(7)
    np.testing.assert_allclose(tracks["left one"].position[:, 0], -0.06 + step, atol=0.003)
    np.testing.assert_allclose(tracks["right one"].position[:, 0], 0.06 - step, atol=0.003)


def test_objects_seen_as_one_are_kept_apart() -> None:
    """A box slides 1 cm per frame until it touches a second box and stops: from then on
    a depth-only segmenter sees one blob. The slid box is held inside it and the other
    box's mask leaves it out; without that (merge_cover above 1) the slid box is lost
    and the other's box swells over both."""
    xs = [-0.16 + 0.01 * i for i in range(8)] + [-0.09] * 3  # touches from frame 7 on
    frames = [
        render(INFO, [Cuboid(A, x, 0.5, 0.0, 0.08, 0.05, 0.04),
                      Cuboid(B, 0.0, 0.5, 0.0, 0.10, 0.06, 0.05)], time=0.2 * i)
        for i, x in enumerate(xs)
    ]  # fmt: skip
    kept = ResegmentTracker(DepthBlobSegmenter()).track(frames, _start(frames))
    assert [o.state for o in kept.of("box")] == ["seen"] * 7 + ["held"] * 4
    assert kept.lost() == {"box": (), "can": ()}
    tracks = kept.to_tracks()
    # held where it was last seen apart, one 1 cm step before it stopped: within 7 mm
    np.testing.assert_allclose(tracks["box"].position[:, 0], xs, atol=0.007)
    np.testing.assert_allclose(tracks["can"].position[:, 0], 0.0, atol=0.005)
    merged = ResegmentTracker(DepthBlobSegmenter(), merge_cover=1.1).track(frames, _start(frames))
    assert merged.lost()["box"] == (7, 8, 9, 10)
    assert merged.to_tracks()["can"].position[-1, 0] < -0.03


def test_tracker_bad_input_says_what_is_expected(tmp_path: Path) -> None:
    frames = _synthetic(n=2)
    with pytest.raises(ValueError, match="every must be >= 1 frame"):
        ResegmentTracker(DepthBlobSegmenter(), every=0)
    with pytest.raises(RuntimeError, match="call start"):
        ResegmentTracker(DepthBlobSegmenter()).update(frames[0])
    dets = _start(frames)
    with pytest.raises(ValueError, match="distinct names"):
        ResegmentTracker(DepthBlobSegmenter()).track(frames, [dets[0], dets[0]])
    with pytest.raises(ValueError, match="nothing to track"):
        ResegmentTracker(DepthBlobSegmenter()).track(frames, [])
    with pytest.raises(TrackerSetupError, match="does not exist; put a SAM 2 checkpoint"):
        Sam2VideoTracker.from_checkpoint(tmp_path / "sam2.1_hiera_tiny.pt")
    (tmp_path / "sam2.1_hiera_tiny.pt").write_bytes(b"")
    with pytest.raises(TrackerSetupError, match="needs the sam2 package: pip install sam2"):
        Sam2VideoTracker.from_checkpoint(tmp_path / "sam2.1_hiera_tiny.pt")


# --- a recorded push from the simulator ------------------------------------------------

TASK = get_task("push_can_right")
MEDIAN_TOL, MAX_TOL = 0.005, 0.015
"""m: per-frame error of a tracked box centre's (x, y) against the object's true position."""


@dataclass(frozen=True)
class Pushed:
    scene: SceneSpec
    frames: tuple[Frame, ...]
    trace: Trace
    directory: Path


@pytest.fixture(scope="module")
def pushed(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Pushed]:
    """The push task's scene (seed 0) and a scripted push (a control written for this
    test, not a model: it reads the scene's true can position), top frames at 4 Hz, 320x240
    (the tracking size of an episode)."""
    scene = TASK.build_scene(episode_rng(TASK.id, 0, 0))
    world = World(scene)
    robot = SimPanda(world)
    can = next(o for o in scene.objects if o.name == "can")
    stream = FrameStream("top", fps=4, width=320, height=240, depth=True, segmentation=True)
    world.start_recording([stream])
    robot.close_gripper()
    sx, sy = can.x - 0.09, can.y
    robot.execute(line(robot.ee_pose().to_list(), [sx, sy, 0.04, math.pi / 2], 40))
    robot.execute(line(robot.ee_pose().to_list(), [sx + 0.20, sy, 0.04, math.pi / 2], 50))
    rec = world.stop_recording()
    world.close()
    assert TASK.check is not None and TASK.check(rec.trace, scene).success
    frames = rec.frames["top"]
    directory = write_recording(tmp_path_factory.mktemp("push") / "rec", frames)
    yield Pushed(scene, frames, rec.trace, directory)


def _errors(pushed: Pushed, res: ObjectTracks, names: dict[str, str]) -> dict[str, np.ndarray]:
    """Per-frame (x, y) error, m, of each tracked object against the trace (NaN where not
    found)."""
    truth = track_from_trace(pushed.trace, names)
    at = [int(np.argmin(np.abs(pushed.trace.time - t))) for t in res.times]
    tracks = res.to_tracks()
    return {
        n: np.linalg.norm(tracks[n].position[:, :2] - truth[n].position[at, :2], axis=1)
        for n in names
    }


def _named(pushed: Pushed, frame: Frame) -> tuple[list[Detection], dict[str, str]]:
    """The first frame's objects from depth alone, named after the scene object nearest
    each (the names only let the test look up the ground truth)."""
    dets = DepthBlobSegmenter().segment(frame, "objects")
    out, names = [], {}
    for d in dets:
        v, u = np.nonzero(d.mask)
        assert frame.depth is not None
        p = Camera.from_info(frame.camera).deproject_pixels(u, v, frame.depth[v, u])
        x, y = np.nanmean(p[:, 0]), np.nanmean(p[:, 1])
        obj = min(pushed.scene.objects, key=lambda o: math.hypot(o.x - x, o.y - y))
        out.append(Detection(obj.kind, d.mask))
        names[obj.kind] = obj.name
    return out, names


@pytest.mark.parametrize(("every", "carry"), [(1, "hold"), (3, "hold"), (3, "shift")])
def test_resegmenting_tracks_a_recorded_push_within_tolerance(
    pushed: Pushed, every: int, carry: Carry
) -> None:
    """Seen frames: median error < 5 mm, max < 15 mm. A held frame lags by at most how far
    the object moved since it was last seen (+ 5 mm)."""
    frames = list(RecordedSource(pushed.directory))  # rgb, depth and calibration only
    dets, names = _named(pushed, frames[0])
    assert sorted(names.values()) == sorted(o.name for o in pushed.scene.objects)
    res = ResegmentTracker(DepthBlobSegmenter(), every=every, carry=carry).track(frames, dets)
    assert res.lost() == {n: () for n in names}
    truth = track_from_trace(pushed.trace, names)
    at = [int(np.argmin(np.abs(pushed.trace.time - t))) for t in res.times]
    for name, err in _errors(pushed, res, names).items():
        states = [o.state for o in res.of(name)]
        seen = np.array([s == "seen" for s in states])
        assert seen.sum() == math.ceil(len(frames) / every)
        print(
            f"every {every}, {carry}: {name} seen median {np.median(err[seen]) * 1000:.1f} mm, max "
            f"{err[seen].max() * 1000:.1f} mm; held median "
            f"{np.median(err[~seen]) * 1000 if (~seen).any() else 0:.1f} mm, all frames max "
            f"{err.max() * 1000:.1f} mm"
        )
        assert np.median(err[seen]) < MEDIAN_TOL and err[seen].max() < MAX_TOL, (name, err)
        true_xy = truth[name].position[at, :2]
        last = 0
        for i, state in enumerate(states):
            last = i if state == "seen" else last
            moved = float(np.linalg.norm(true_xy[i] - true_xy[last]))
            assert err[i] <= moved + MEDIAN_TOL, (name, i, err[i], moved)
    can = res.to_tracks()["can"]
    assert can.position[-1, 0] - can.position[0, 0] > 0.10  # what the success check reads


def test_sam2_adapter_turns_predicted_masks_into_tracks(pushed: Pushed) -> None:
    """The adapter's plumbing against SAM 2's API shape: a fake predictor answering with
    the simulator's masks (and nothing for the can in frames 3-4)."""
    frames = list(pushed.frames)
    ids = {o.name: i + 1 for i, o in enumerate(pushed.scene.objects)}
    seg_of = {lab.object_name: lab.seg_id for lab in frames[0].labels.values() if lab.part is None}
    masks = []
    for i, f in enumerate(frames):
        assert f.segmentation is not None
        per = {ids[n]: f.segmentation == seg_of[n] for n in ids}
        if i in (3, 4):
            per.pop(ids["can"])
        masks.append(per)
    fake = FakeSam2Predictor(masks)
    assert frames[0].segmentation is not None
    dets = [Detection(n, frames[0].segmentation == seg_of[n]) for n in ids]
    tracker = Sam2VideoTracker(fake)
    assert isinstance(tracker, Tracker)
    res = tracker.track(frames, dets)
    assert len(fake.frame_files) == len(frames) and sorted(fake.added) == sorted(ids.values())
    assert res.lost() == {"can": (3, 4), **{n: () for n in ids if n != "can"}}
    for i in (0, 7):
        assert np.array_equal(res.of("can")[i].mask, masks[i][ids["can"]])
    assert res.of("can")[0].score == pytest.approx(1.0 / (1.0 + math.exp(-8.0)))
    for name, err in _errors(pushed, res, {n: n for n in ids}).items():
        ok = ~np.isnan(err)
        assert np.median(err[ok]) < MEDIAN_TOL and err[ok].max() < MAX_TOL, (name, err)
