"""Frame sources: the recording format round trip, its validation, the RealSense extra's
absence, and detect_object on a recorded frame of a simulated scene."""

from __future__ import annotations

import json
import math
import sys
from collections.abc import Callable, Iterator
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np
import pytest

from trajgen.perception import ModelSegmenter, detect
from trajgen.perception.sources import (
    Calibration,
    EndOfStreamError,
    FrameSource,
    RealSenseSource,
    RecordedSource,
    RecordingError,
    decode_depth,
    encode_depth,
    frames_of,
    intrinsics_matrix,
    load_calibration,
    write_recording,
)
from trajgen.perception.synthetic import Cuboid, Cylinder, render, top_down_camera
from trajgen.perception.truth import true_box
from trajgen.sim import World
from trajgen.sim.types import Frame, ObjectSpec, SceneSpec

from .scenes import label, yaw_error
from .standins import ColourModel

INFO = top_down_camera(64, 48, eye=(0.0, 0.5, 1.0))


def _frames(n: int = 3) -> list[Frame]:
    """A box sliding in x beside a can, with a band of invalid depth."""
    out = []
    for i in range(n):
        f = render(
            INFO,
            [
                Cuboid(label(1, "box_1", "box"), -0.1 + 0.02 * i, 0.5, 0.3, 0.1, 0.05, 0.04),
                Cylinder(label(2, "can_1", "can"), 0.15, 0.45, 0.033, 0.12),
            ],
            time=0.2 * i,
        )
        assert f.depth is not None
        depth = f.depth.copy()
        depth[:2] = np.nan
        rgb = np.random.default_rng(i).integers(0, 256, (48, 64, 3), dtype=np.uint8)
        out.append(Frame(f.camera, rgb, depth, f.segmentation, f.labels, f.time))
    return out


def test_a_recording_reads_back_what_was_written(tmp_path: Path) -> None:
    frames = _frames()
    write_recording(tmp_path / "rec", frames)
    src = RecordedSource(tmp_path / "rec")
    assert isinstance(src, FrameSource) and len(src) == 3
    back = list(frames_of(src))
    assert len(back) == 3
    with pytest.raises(EndOfStreamError, match="has 3 frames"):
        src.read()
    for a, b in zip(frames, back, strict=True):
        assert a.rgb is not None and a.depth is not None and b.depth is not None
        assert np.array_equal(a.rgb, b.rgb) and b.depth.dtype == np.float32
        assert np.array_equal(np.isnan(a.depth), np.isnan(b.depth))
        assert np.nanmax(np.abs(a.depth - b.depth)) <= 0.0005 + 1e-6  # 1 mm units
        assert b.time == pytest.approx(a.time) and b.segmentation is None and b.labels == {}
        for key in ("width", "height", "fx", "fy", "cx", "cy"):
            assert getattr(b.camera, key) == pytest.approx(getattr(a.camera, key))
        np.testing.assert_allclose(b.camera.world_from_camera, a.camera.world_from_camera)
    header = json.loads((tmp_path / "rec" / "camera.json").read_text())
    assert header["depth_scale"] == 0.001 and "world_from_camera" in header


def test_depth_encoding_is_the_16_bit_millimetre_convention() -> None:
    raw = encode_depth(np.array([[0.0005, 1.2345, np.nan], [-1.0, 65.535, 70.0]]), 0.001)
    assert raw.dtype == np.uint16
    assert raw.tolist() == [[0, 1234, 0], [0, 65535, 0]]  # half-units round to even
    back = decode_depth(raw, 0.001)
    assert np.isnan(back[0, 0]) and back[0, 1] == pytest.approx(1.234)
    assert np.isnan(back[1, 2]) and back[1, 1] == pytest.approx(65.535)
    with pytest.raises(ValueError, match="positive number of m per unit"):
        decode_depth(raw, 0.0)
    np.testing.assert_array_equal(
        intrinsics_matrix(600.0, 601.0, 319.5, 239.5),
        [[600.0, 0.0, 319.5], [0.0, 601.0, 239.5], [0.0, 0.0, 1.0]],
    )


def _rot_z(a: float, t: tuple[float, float, float]) -> np.ndarray:
    out = np.eye(4)
    out[:2, :2] = [[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]]
    out[:3, 3] = t
    return out


def test_a_wrist_camera_recording_moves_with_the_gripper(tmp_path: Path) -> None:
    frames = _frames(2)
    g_c = _rot_z(0.1, (0.0, 0.05, 0.02))
    poses = [_rot_z(0.0, (0.1, 0.4, 0.5)), _rot_z(0.5, (0.0, 0.5, 0.4))]
    w_b = _rot_z(0.0, (0.0, -0.1, 0.0))
    calib = Calibration(gripper_from_camera=g_c, world_from_base=w_b)
    with pytest.raises(RecordingError, match="base_from_gripper for each of the 2 frames"):
        write_recording(tmp_path / "bad", frames, calibration=calib)
    write_recording(tmp_path / "rec", frames, calibration=calib, base_from_gripper=poses)
    with RecordedSource(tmp_path / "rec") as src:
        back = list(src)
    for f, pose in zip(back, poses, strict=True):
        np.testing.assert_allclose(f.camera.world_from_camera, w_b @ pose @ g_c, atol=1e-12)
    (tmp_path / "calib.json").write_text(json.dumps(calib.to_json()))
    loaded = load_calibration(tmp_path / "calib.json")
    assert loaded.on_gripper and np.allclose(loaded.gripper_from_camera, g_c)  # type: ignore[arg-type]


def test_write_recording_refuses_what_it_cannot_store(tmp_path: Path) -> None:
    frames = _frames(2)
    no_depth = [replace(f, depth=None) for f in frames]
    with pytest.raises(RecordingError, match="frame 0 lacks rgb or depth"):
        write_recording(tmp_path / "a", no_depth)
    moved = replace(frames[1], camera=replace(frames[1].camera, world_from_camera=np.eye(4)))
    with pytest.raises(RecordingError, match="frame 1's camera moved"):
        write_recording(tmp_path / "b", [frames[0], moved])
    with pytest.raises(RecordingError, match="times must increase"):
        write_recording(tmp_path / "c", [frames[1], frames[0]])
    write_recording(tmp_path / "d", frames)
    with pytest.raises(RecordingError, match="already holds a recording"):
        write_recording(tmp_path / "d", frames)


def _edit_json(name: str, edit: Callable[[dict], None]) -> Callable[[Path], None]:  # type: ignore[type-arg]
    def apply(rec: Path) -> None:
        data = json.loads((rec / name).read_text())
        edit(data)
        (rec / name).write_text(json.dumps(data))

    return apply


def _write(name: str, content: str) -> Callable[[Path], None]:
    return lambda rec: (rec / name).write_text(content) and None


def _image(name: str, image: np.ndarray) -> Callable[[Path], None]:
    return lambda rec: cv2.imwrite(str(rec / name), image) and None


def _cam(edit: Callable[[dict], None]) -> Callable[[Path], None]:  # type: ignore[type-arg]
    return _edit_json("camera.json", edit)


def _wrist(d: dict) -> None:  # type: ignore[type-arg]
    d["gripper_from_camera"] = d.pop("world_from_camera")


def _gone(name: str) -> Callable[[Path], None]:
    return lambda rec: (rec / name).unlink()


EYE = np.eye(4).tolist()
BAD_RECORDINGS: list[tuple[str, Callable[[Path], None], str]] = [
    ("no camera.json", _gone("camera.json"), r"camera.json does not exist"),
    ("not json", _write("camera.json", "{oops"), r"camera.json is not valid JSON"),
    ("a list", _write("camera.json", "[1]"), r"must hold a JSON object; got list"),
    ("no K", _cam(lambda d: d.pop("K")), r"lacks K; it needs format, "),
    ("format", _cam(lambda d: d.update(version=9)), r"is not 'trajgen-rgbd' version 1"),
    ("K shape", _cam(lambda d: d.update(K=[[1, 0], [0, 1]])), r"K must be a 3x3 list"),
    ("K last row", _cam(lambda d: d["K"][2].__setitem__(2, 2.0)),
     r"K must be a 3x3 list of numbers \[\[fx, 0, cx\], \[0, fy, cy\], \[0, 0, 1\]\]"),
    ("width", _cam(lambda d: d.update(width=6.5)),
     r"width must be a positive integer \(px\); got 6.5"),
    ("scale", _cam(lambda d: d.update(depth_scale=0)),
     r"depth_scale must be a positive number .* got 0"),
    ("both", _cam(lambda d: d.update(gripper_from_camera=EYE)),
     r"exactly one of 'world_from_camera' .* found \['world_from_camera', 'gripper_from_camera'\]"),
    ("neither", _cam(lambda d: d.pop("world_from_camera")), r"found neither"),
    ("not a rotation", _cam(lambda d: d["world_from_camera"][0].__setitem__(0, 2.0)),
     r"world_from_camera must have a proper rotation"),
    ("transform shape", _cam(lambda d: d.update(world_from_camera=[1, 2])),
     r"world_from_camera must be a 4x4 list of numbers"),
    ("skewed K", _cam(lambda d: d["K"][0].__setitem__(1, 3.0)), r"skewed intrinsics"),
    ("wrist, no pose", _cam(_wrist), r"frame 0 needs 'base_from_gripper'"),
    ("no frames.json", _gone("frames.json"), r"frames.json does not exist"),
    ("frames shape", _write("frames.json", '{"frames": 3}'),
     r'must hold \{"frames": \[\{"time": s\}'),
    ("time missing", _write("frames.json", '{"frames": [{"t": 0}, {"time": 1}]}'),
     r"frame 0 needs a finite 'time' \(s\)"),
    ("time order", _write("frames.json", '{"frames": [{"time": 1}, {"time": 1}]}'),
     r"frame 1 has 1 after 1"),
    ("image missing", _gone("000001.depth.png"),
     r"lacks 000001.depth.png: frames.json lists 2 frames"),
    ("8-bit depth", _image("000000.depth.png", np.zeros((48, 64), np.uint8)),
     r"000000.depth.png: expected a 16-bit single-channel PNG of 64x48 .* got uint8 \(48, 64\)"),
    ("colour size", _image("000000.color.png", np.zeros((10, 64, 3), np.uint8)),
     r"000000.color.png: expected an 8-bit RGB PNG of 64x48 .* got uint8 \(10, 64, 3\)"),
    ("grey colour", _image("000000.color.png", np.zeros((48, 64), np.uint8)),
     r"expected an 8-bit RGB PNG"),
]  # fmt: skip


@pytest.mark.parametrize(
    ("case", "damage", "match"), BAD_RECORDINGS, ids=[c[0] for c in BAD_RECORDINGS]
)
def test_a_bad_recording_names_what_is_wrong(
    tmp_path: Path, case: str, damage: Callable[[Path], None], match: str
) -> None:
    rec = write_recording(tmp_path / "rec", _frames(2))
    damage(rec)
    with pytest.raises(RecordingError, match=match):
        src = RecordedSource(rec)
        src.read()


def test_not_a_directory_says_what_a_recording_is(tmp_path: Path) -> None:
    with pytest.raises(RecordingError, match="is not a directory; a recording is a directory"):
        RecordedSource(tmp_path / "nowhere")


def test_realsense_without_the_extra_names_the_install(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "pyrealsense2", None)  # import fails as if not installed
    with pytest.raises(ImportError, match=r"pip install 'trajgen\[realsense\]'"):
        RealSenseSource(Calibration(world_from_camera=np.eye(4)))


def test_a_calibration_needs_exactly_one_placement() -> None:
    with pytest.raises(RecordingError, match="exactly one of world_from_camera"):
        Calibration()
    with pytest.raises(RecordingError, match="calibration: world_from_camera must be a 4x4"):
        Calibration(world_from_camera=np.eye(3))
    with pytest.raises(RecordingError, match="world_from_base goes only with gripper"):
        Calibration(world_from_camera=np.eye(4), world_from_base=np.eye(4))
    wrist = Calibration(gripper_from_camera=np.eye(4))
    with pytest.raises(RecordingError, match="needs the robot's base_from_gripper"):
        wrist.camera(np.eye(3), 4, 4)


# --- detect_object on a recorded frame of the simulator ------------------------------

SCENE = SceneSpec(
    (
        ObjectSpec("can", "can", -0.18, 0.45),
        ObjectSpec("banana", "banana", 0.12, 0.62, yaw=0.4),
        ObjectSpec("ball", "ball", 0.02, 0.52),
    )
)
MODEL = ColourModel({"can": "red", "banana": "yellow", "ball": "green"})
XY_TOL, TOP_TOL, SIZE_TOL, YAW_TOL_DEG = 0.004, 0.003, 0.008, 5.0
"""m, m, m, deg: a 320x240 top view sees about 3.5 mm per pixel at the table."""


@pytest.fixture(scope="module")
def world() -> Iterator[World]:
    w = World(SCENE)
    yield w
    w.close()


def test_detect_object_works_from_a_recorded_frame(world: World, tmp_path: Path) -> None:
    live = world.render("top", width=320, height=240, segmentation=False)
    write_recording(tmp_path / "rec", [live])
    [frame] = list(RecordedSource(tmp_path / "rec"))
    assert frame.segmentation is None  # nothing but rgb, depth and the calibration
    for obj in SCENE.objects:
        res = detect(frame, obj.kind, ModelSegmenter(MODEL))
        [box] = res.boxes
        assert box is not None, res.text
        true = true_box(world, obj.name)
        err = math.hypot(box.center[0] - true.center[0], box.center[1] - true.center[1])
        assert err <= XY_TOL, (obj.name, err)
        assert abs(box.top_z - true.top_z) <= TOP_TOL, (obj.name, box.top_z, true.top_z)
        assert abs(box.width - true.width) <= SIZE_TOL, (obj.name, box.width, true.width)
        assert abs(box.length - true.length) <= SIZE_TOL, (obj.name, box.length, true.length)
        if not true.round and true.length > 1.3 * true.width:
            yaw_err = math.degrees(yaw_error(box.yaw_length, true.yaw_length, math.pi))
            assert yaw_err <= YAW_TOL_DEG, (obj.name, yaw_err)
        # the recording changes the printout by at most the depth quantisation
        direct = detect(live, obj.kind, ModelSegmenter(MODEL)).boxes[0]
        assert direct is not None
        assert np.allclose(direct.center, box.center, atol=0.001)
        print(obj.name, f"xy {err * 1000:.1f} mm", f"top {(box.top_z - true.top_z) * 1000:.1f} mm")
