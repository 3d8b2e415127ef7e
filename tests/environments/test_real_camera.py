"""A real robot's camera: a recording replayed as the frame "now" (HoldLastFrame) and
the --camera text (open_camera), on frames rendered by the simulator's camera model."""

from __future__ import annotations

import itertools
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from trajgen.environments import HoldLastFrame
from trajgen.environments.real import HELD_FRAME_STEP
from trajgen.perception import EndOfStreamError, RecordedSource, write_recording
from trajgen.perception.synthetic import Cuboid, render, top_down_camera
from trajgen.sim.types import SegmentLabel
from trajgen.wiring import CameraSetupError, open_camera

INFO = top_down_camera(64, 48, eye=(0.0, 0.5, 1.0))
BOX = SegmentLabel(1, "box_1", "box", None, (), "")


def _recording(tmp_path: Path, n: int) -> Path:
    frames = [
        replace(
            render(INFO, [Cuboid(BOX, -0.1 + 0.02 * i, 0.5, 0.0, 0.1, 0.05, 0.04)], time=0.2 * i),
            rgb=np.random.default_rng(i).integers(0, 256, (48, 64, 3), dtype=np.uint8),
        )
        for i in range(n)
    ]
    return write_recording(tmp_path / "rec", frames)


def test_a_recording_advances_then_holds_its_last_frame_with_later_times(
    tmp_path: Path,
) -> None:
    rec = _recording(tmp_path, 2)
    camera = HoldLastFrame(RecordedSource(rec))
    frames = [camera.read() for _ in range(5)]
    assert [f.time for f in frames[:2]] == pytest.approx([0.0, 0.2])
    times = [f.time for f in frames]
    assert all(b - a >= HELD_FRAME_STEP - 1e-12 for a, b in itertools.pairwise(times))
    last = RecordedSource(rec).frame(1)
    for held in frames[2:]:
        assert held.rgb is not None and last.rgb is not None and held.depth is not None
        assert np.array_equal(held.rgb, last.rgb)
        assert np.array_equal(np.isnan(held.depth), np.isnan(last.depth))
    camera.close()


def test_an_empty_stream_has_no_frame_to_hold(tmp_path: Path) -> None:
    source = RecordedSource(_recording(tmp_path, 1))
    source.close()  # a closed recording reads nothing
    with pytest.raises(EndOfStreamError):
        HoldLastFrame(source).read()


def test_camera_text_opens_a_recording_or_names_the_valid_forms(tmp_path: Path) -> None:
    rec = _recording(tmp_path, 1)
    camera = open_camera(f"recorded:{rec}")
    assert camera.read().time == pytest.approx(0.0)
    camera.close()
    with pytest.raises(CameraSetupError, match=r"is not one of recorded:DIR\|realsense:CALIB"):
        open_camera("webcam:0")
    with pytest.raises(CameraSetupError, match=r"--camera recorded:.*is not a directory"):
        open_camera(f"recorded:{tmp_path / 'nowhere'}")
    with pytest.raises(CameraSetupError, match=r"--camera realsense:.*does not exist"):
        open_camera(f"realsense:{tmp_path / 'calib.json'}")
