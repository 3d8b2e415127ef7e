import math

import numpy as np
import pytest

from trajgen.perception import SimSegmenter, format_tracks, track, track_from_trace
from trajgen.perception.synthetic import Cuboid, Cylinder, render, top_down_camera
from trajgen.sim.types import Trace

from .scenes import label

BOX = label(1, "box_1", "box")
CAN = label(2, "can_1", "can")
INFO = top_down_camera(320, 240, eye=(0.0, 0.5, 1.0))


def _episode(n: int = 41) -> tuple[list, np.ndarray, np.ndarray]:
    """A box turning by 200 degrees while being lifted 10 cm and moved in x;
    a can that stays; the box is hidden (out of view) in frame 5."""
    yaws = np.linspace(0.0, math.radians(200.0), n)
    lifts = np.concatenate([np.zeros(n // 2), np.linspace(0.0, 0.10, n - n // 2)])
    frames = []
    for i in range(n):
        x = -0.1 + 0.005 * i if i != 5 else 3.0
        shapes = [
            Cuboid(BOX, x, 0.5, float(yaws[i]), 0.10, 0.05, 0.04, z0=float(lifts[i])),
            Cylinder(CAN, 0.15, 0.4, 0.033, 0.12),
        ]
        frames.append(render(INFO, shapes, time=0.1 * i))
    return frames, yaws, lifts


FRAMES, YAWS, LIFTS = _episode()


def test_camera_tracks_follow_position_lift_and_unwrapped_yaw() -> None:
    dets = SimSegmenter().segment(FRAMES[0], "box") + SimSegmenter().segment(FRAMES[0], "can")
    tracks = track(FRAMES, dets)
    box = tracks["box"]
    assert not box.found[5] and box.found.sum() == len(FRAMES) - 1
    ok = box.found
    np.testing.assert_allclose(box.position[ok, 0], (-0.1 + 0.005 * np.arange(41))[ok], atol=0.003)
    # Rigid: the centre follows the top when lifted, at the first-seen height.
    np.testing.assert_allclose(box.top_z[ok], (LIFTS + 0.04)[ok], atol=0.002)
    np.testing.assert_allclose(box.position[ok, 2], (LIFTS + 0.02)[ok], atol=0.002)
    assert box.height == pytest.approx(0.04, abs=0.002)
    # yaw of the width side: starts at -pi/2 (the width runs along y) and turns with the box.
    want = YAWS - math.pi / 2
    np.testing.assert_allclose(box.yaw[ok], want[ok], atol=math.radians(3.0))
    assert box.yaw[-1] - box.yaw[0] == pytest.approx(math.radians(200.0), abs=math.radians(3.0))
    can = tracks["can"]
    assert can.round and np.isnan(can.yaw).all() and can.found.all()


def test_learned_detections_without_ids_cannot_be_tracked() -> None:
    [det] = SimSegmenter().segment(FRAMES[0], "box")
    from dataclasses import replace

    with pytest.raises(ValueError, match="video segmenter"):
        track(FRAMES, [replace(det, seg_ids=())])


def test_ground_truth_tracks_from_a_trace() -> None:
    t = np.linspace(0, 2, 21)
    yaw = np.linspace(0, 4.0, 21)  # more than pi: must come out unwrapped
    quat = np.stack([np.cos(yaw / 2), 0 * yaw, 0 * yaw, np.sin(yaw / 2)], 1)[:, None, :]
    pos = np.stack([0.1 * t, 0.5 + 0 * t, 0.02 + 0 * t], 1)[:, None, :]
    n = t.size
    trace = Trace(
        object_names=("box_1",),
        time=t,
        pos=pos,
        quat=quat,
        tcp=np.zeros((n, 4)),
        gripper_width=np.zeros(n),
        gripper_closed=np.zeros(n, bool),
        touching_table=np.ones((n, 1), bool),
        touching_robot=np.zeros((n, 1), bool),
        touching=np.zeros((n, 1, 1), bool),
        lowest_z=np.zeros((n, 1)),
    )
    tracks = track_from_trace(trace, {"box": "box_1"}, every=2)
    tr = tracks["box"]
    np.testing.assert_allclose(tr.yaw, yaw[::2], atol=1e-9)
    np.testing.assert_allclose(tr.position, pos[::2, 0])
    assert tracks.source == "simulator state"
    assert "size unknown" in format_tracks(tracks)
    with pytest.raises(KeyError, match="box_1"):
        track_from_trace(trace, {"x": "nope"})


def test_a_memo_fits_each_frame_once_and_tracks_alike() -> None:
    from trajgen.perception import BoxFitParams, BoxMemo

    dets = SimSegmenter().segment(FRAMES[0], "box") + SimSegmenter().segment(FRAMES[0], "can")
    memo = BoxMemo()
    first = track(FRAMES[:20], dets, memo=memo)
    assert len(memo) == 20 * len(dets)
    # the attempt goes on: the frames seen are not fitted again, the new ones are
    again = track(FRAMES, dets, memo=memo)
    assert len(memo) == len(FRAMES) * len(dets)
    plain = track(FRAMES, dets)
    assert format_tracks(again) == format_tracks(plain)
    for a, b in zip(first.tracks, again.tracks, strict=True):
        np.testing.assert_array_equal(a.position, b.position[:20])
    box = memo.box(FRAMES[3], dets[0].seg_ids, BoxFitParams())
    assert memo.box(FRAMES[3], dets[0].seg_ids, BoxFitParams()) is box
    # other parameters are another fit
    looser = BoxFitParams(min_height=0.01)
    assert memo.box(FRAMES[3], dets[0].seg_ids, looser) is not box
    assert len(memo) == len(FRAMES) * len(dets) + 1


def test_a_memo_keeps_no_frame_alive() -> None:
    import gc
    import weakref
    from dataclasses import replace

    from trajgen.perception import BoxFitParams, BoxMemo

    [det] = SimSegmenter().segment(FRAMES[0], "box")
    memo = BoxMemo()
    frame = replace(FRAMES[0])
    alive = weakref.ref(frame)
    memo.box(frame, det.seg_ids, BoxFitParams())
    del frame
    gc.collect()
    assert alive() is None
