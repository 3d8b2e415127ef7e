"""Camera frame sources: where RGB-D frames come from on a real set-up.

A FrameSource hands out Frames one at a time (`read()`), each with rgb (H, W, 3)
uint8, depth (H, W) float32 metres along the optical axis (NaN = invalid), the
CameraInfo (intrinsics, px, and world_from_camera, m) and a timestamp (s). A real
camera has no segmentation: `segmentation` is None and `labels` empty, so frames
from a source need a learned segmenter (trajgen.perception.models).

- RecordedSource reads a recorded RGB-D sequence from a directory (format below);
  write_recording writes one (e.g. frames recorded from the simulator).
- RealSenseSource reads an Intel RealSense camera through `pyrealsense2`, an
  optional extra: `pip install 'trajgen[realsense]'`.

The recording format (version 1), one directory:

    camera.json   {"format": "trajgen-rgbd", "version": 1, "name": "top",
                   "width": W, "height": H,            px
                   "K": [[fx, 0, cx], [0, fy, cy], [0, 0, 1]],   px, OpenCV convention,
                                                       rectified images (no distortion)
                   "depth_scale": 0.001,               m per depth-image unit
                   and the extrinsic calibration, one of:
                   "world_from_camera": 4x4            a fixed camera (eye-to-hand), m
                   "gripper_from_camera": 4x4          a wrist camera (eye-in-hand, the
                                                       hand-eye calibration), m, with
                   "world_from_base": 4x4 (optional, identity when absent)}
    frames.json   {"frames": [{"time": t}, ...]}     s, strictly increasing; for a wrist
                                                       camera each entry also holds
                                                       "base_from_gripper": 4x4, the
                                                       robot's pose when it was taken
    000000.color.png, 000001.color.png, ...            8-bit RGB, H x W
    000000.depth.png, 000001.depth.png, ...            16-bit single channel, depth =
                                                       value * depth_scale m, 0 = invalid
                                                       (the RealSense z16 convention:
                                                       millimetres at depth_scale 0.001)
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

import cv2
import numpy as np
from numpy.typing import ArrayLike, NDArray

from trajgen.errors import UsageError
from trajgen.perception.camera import Camera, _as_transform
from trajgen.sim.types import CameraInfo, Frame

__all__ = [
    "FORMAT",
    "FORMAT_VERSION",
    "Calibration",
    "EndOfStreamError",
    "FrameSource",
    "RealSenseSource",
    "RecordedSource",
    "RecordingError",
    "decode_depth",
    "encode_depth",
    "frames_of",
    "intrinsics_matrix",
    "load_calibration",
    "write_recording",
]

FORMAT = "trajgen-rgbd"
"""The "format" value of a recording's camera.json."""
FORMAT_VERSION = 1
"""The recording format's version this module reads and writes."""

REALSENSE_HINT = "pip install 'trajgen[realsense]'"


class RecordingError(UsageError, ValueError):
    """A recording (or a calibration file) that cannot be read; the message names the file,
    what is wrong and what is expected."""


class EndOfStreamError(UsageError, EOFError):
    """read() past a source's last frame."""


@runtime_checkable
class FrameSource(Protocol):
    """Where RGB-D frames come from (a recording, a camera)."""

    def read(self) -> Frame:
        """The next frame: rgb (H, W, 3) uint8, depth (H, W) float32 m along the optical
        axis (NaN = invalid), camera intrinsics and world_from_camera, time s.
        EndOfStreamError when there is none."""
        ...

    def close(self) -> None:
        """Release the device or files."""
        ...


def frames_of(source: FrameSource, limit: int | None = None) -> Iterator[Frame]:
    """The frames of source in order until it ends (or `limit` frames were read)."""
    n = 0
    while limit is None or n < limit:
        try:
            yield source.read()
        except EndOfStreamError:
            return
        n += 1


# --- pure conversions (shared by the recording and the RealSense source) --------------


def decode_depth(raw: ArrayLike, depth_scale: float) -> NDArray[np.float32]:
    """A 16-bit depth image (units of depth_scale m, 0 = invalid) as float32 m, NaN invalid."""
    if not (math.isfinite(depth_scale) and depth_scale > 0):
        raise ValueError(f"depth_scale must be a positive number of m per unit; got {depth_scale}")
    r = np.asarray(raw)
    if r.ndim != 2:
        raise ValueError(f"a depth image must be (H, W); got shape {r.shape}")
    out = r.astype(np.float32) * np.float32(depth_scale)
    out[r == 0] = np.nan
    return out


def encode_depth(depth: ArrayLike, depth_scale: float) -> NDArray[np.uint16]:
    """float m (NaN/<= 0 invalid) as 16-bit units of depth_scale m, 0 = invalid; depths
    beyond 65535 units (65.5 m at 1 mm) are stored as invalid."""
    if not (math.isfinite(depth_scale) and depth_scale > 0):
        raise ValueError(f"depth_scale must be a positive number of m per unit; got {depth_scale}")
    d = np.asarray(depth, dtype=np.float64)
    units = np.rint(np.where(np.isfinite(d) & (d > 0), d, 0.0) / depth_scale)
    units[(units > 65535) | (units < 0)] = 0
    return units.astype(np.uint16)


def intrinsics_matrix(fx: float, fy: float, cx: float, cy: float) -> NDArray[np.float64]:
    """(3, 3) OpenCV K from focal lengths and principal point, px (a RealSense's
    rs.intrinsics gives them as fx, fy, ppx, ppy)."""
    return np.array([[fx, 0.0, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]])


# --- calibration ----------------------------------------------------------------------


def _transform(value: object, where: str, key: str) -> NDArray[np.float64]:
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        arr = np.empty(0)
    if arr.shape != (4, 4):
        raise RecordingError(
            f"{where}: {key} must be a 4x4 list of numbers (a homogeneous transform, m); "
            f"got {value!r:.80}"
        )
    try:
        return _as_transform(arr, key)
    except ValueError as exc:
        raise RecordingError(f"{where}: {exc}") from None


@dataclass(frozen=True, eq=False)
class Calibration:
    """Where the camera is, m: either fixed (world_from_camera) or on the gripper
    (gripper_from_camera, the hand-eye calibration, with world_from_base: where the robot
    base stands; each frame then needs the robot's base_from_gripper)."""

    world_from_camera: NDArray[np.float64] | None = None
    gripper_from_camera: NDArray[np.float64] | None = None
    world_from_base: NDArray[np.float64] | None = None

    def __post_init__(self) -> None:
        if (self.world_from_camera is None) == (self.gripper_from_camera is None):
            raise RecordingError(
                "a calibration gives exactly one of world_from_camera (a fixed camera) or "
                "gripper_from_camera (a wrist camera, with base_from_gripper per frame)"
            )
        if self.world_from_base is not None and self.gripper_from_camera is None:
            raise RecordingError("world_from_base goes only with gripper_from_camera")
        for key in ("world_from_camera", "gripper_from_camera", "world_from_base"):
            value = getattr(self, key)
            if value is not None:
                object.__setattr__(self, key, _transform(value, "calibration", key))

    @property
    def on_gripper(self) -> bool:
        """The camera moves with the gripper (each frame needs base_from_gripper)."""
        return self.gripper_from_camera is not None

    def camera(
        self,
        K: ArrayLike,
        width: int,
        height: int,
        base_from_gripper: ArrayLike | None = None,
    ) -> Camera:
        """The calibrated camera for one frame (base_from_gripper: the robot pose, m, for
        a wrist camera; ignored for a fixed one)."""
        if self.world_from_camera is not None:
            return Camera.from_intrinsics(K, width, height, self.world_from_camera)
        if base_from_gripper is None:
            raise RecordingError(
                "a wrist camera (gripper_from_camera) needs the robot's base_from_gripper "
                "(4x4, m) for every frame"
            )
        assert self.gripper_from_camera is not None
        return Camera.from_hand_eye(
            K,
            width,
            height,
            base_from_gripper=base_from_gripper,
            gripper_from_camera=self.gripper_from_camera,
            world_from_base=self.world_from_base,
        )

    def to_json(self) -> dict[str, Any]:
        """The calibration's keys of camera.json."""
        out: dict[str, Any] = {}
        for key in ("world_from_camera", "gripper_from_camera", "world_from_base"):
            value = getattr(self, key)
            if value is not None:
                out[key] = np.asarray(value, dtype=np.float64).tolist()
        return out


def _calibration_of(data: Mapping[str, object], where: str) -> Calibration:
    keys = [k for k in ("world_from_camera", "gripper_from_camera") if k in data]
    if len(keys) != 1:
        raise RecordingError(
            f"{where} must hold exactly one of 'world_from_camera' (a fixed camera) or "
            f"'gripper_from_camera' (a wrist camera); found {keys or 'neither'}"
        )
    if "world_from_base" in data and keys[0] != "gripper_from_camera":
        raise RecordingError(f"{where}: world_from_base goes only with gripper_from_camera")
    return Calibration(
        **{k: _transform(data[k], where, k) for k in (*keys, "world_from_base") if k in data}
    )


def _read_json(path: Path) -> dict[str, Any]:
    if not path.is_file():
        raise RecordingError(f"{path} does not exist")
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise RecordingError(f"{path} is not valid JSON: {exc}") from None
    if not isinstance(data, dict):
        raise RecordingError(f"{path} must hold a JSON object; got {type(data).__name__}")
    return data


def load_calibration(path: str | os.PathLike[str]) -> Calibration:
    """A calibration file: JSON with "world_from_camera" (4x4, a fixed camera) or
    "gripper_from_camera" (4x4, the hand-eye result) and optionally "world_from_base"."""
    p = Path(path)
    return _calibration_of(_read_json(p), str(p))


# --- the recording format -------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class _Header:
    name: str
    width: int
    height: int
    K: NDArray[np.float64]
    depth_scale: float
    calibration: Calibration


def _positive_int(data: Mapping[str, object], key: str, where: str) -> int:
    value = data.get(key)
    if isinstance(value, bool) or not isinstance(value, int) or value <= 0:
        raise RecordingError(f"{where}: {key} must be a positive integer (px); got {value!r}")
    return value


def _header(path: Path) -> _Header:
    data = _read_json(path)
    where = str(path)
    required = ("format", "version", "width", "height", "K", "depth_scale")
    missing = [k for k in required if k not in data]
    if missing:
        raise RecordingError(
            f"{where} lacks {', '.join(missing)}; it needs {', '.join(required)} and "
            "world_from_camera or gripper_from_camera"
        )
    if data["format"] != FORMAT or data["version"] != FORMAT_VERSION:
        raise RecordingError(
            f"{where}: format {data['format']!r} version {data['version']!r} is not "
            f"{FORMAT!r} version {FORMAT_VERSION}"
        )
    width, height = _positive_int(data, "width", where), _positive_int(data, "height", where)
    try:
        K = np.asarray(data["K"], dtype=np.float64)
    except (TypeError, ValueError):
        K = np.empty(0)
    if (
        K.shape != (3, 3)
        or not np.all(np.isfinite(K))
        or not np.allclose(K[2], [0.0, 0.0, 1.0])
        or K[1, 0] != 0.0
    ):
        raise RecordingError(
            f"{where}: K must be a 3x3 list of numbers [[fx, 0, cx], [0, fy, cy], [0, 0, 1]] "
            f"(px); got {data['K']!r:.80}"
        )
    scale = data["depth_scale"]
    if isinstance(scale, bool) or not isinstance(scale, int | float) or not scale > 0:
        raise RecordingError(
            f"{where}: depth_scale must be a positive number of m per depth unit (0.001 for "
            f"millimetres); got {scale!r}"
        )
    calibration = _calibration_of(data, where)
    try:
        calibration.camera(K, width, height, np.eye(4))
    except ValueError as exc:
        raise RecordingError(f"{where}: {exc}") from None
    name = data.get("name", "camera")
    return _Header(str(name), width, height, K, float(scale), calibration)


def _frame_entries(path: Path, on_gripper: bool) -> list[tuple[float, NDArray[np.float64] | None]]:
    data = _read_json(path)
    where = str(path)
    entries = data.get("frames")
    if not isinstance(entries, list):
        raise RecordingError(f'{where} must hold {{"frames": [{{"time": s}}, ...]}}')
    out: list[tuple[float, NDArray[np.float64] | None]] = []
    for i, e in enumerate(entries):
        t = e.get("time") if isinstance(e, dict) else None
        if isinstance(t, bool) or not isinstance(t, int | float) or not math.isfinite(t):
            raise RecordingError(f"{where}: frame {i} needs a finite 'time' (s); got {e!r:.80}")
        if out and not t > out[-1][0]:
            raise RecordingError(
                f"{where}: frame times must increase; frame {i} has {t} after {out[-1][0]}"
            )
        pose = None
        if on_gripper:
            if not isinstance(e, dict) or "base_from_gripper" not in e:
                raise RecordingError(
                    f"{where}: frame {i} needs 'base_from_gripper' (4x4, m): the camera is on "
                    "the gripper (camera.json gives gripper_from_camera)"
                )
            pose = _transform(e["base_from_gripper"], where, f"frame {i} base_from_gripper")
        out.append((float(t), pose))
    return out


def _info(name: str, cam: Camera) -> CameraInfo:
    return CameraInfo(
        name,
        cam.width,
        cam.height,
        cam.fx,
        cam.fy,
        cam.cx,
        cam.cy,
        np.array(cam.world_from_camera),
    )


def _image_names(index: int) -> tuple[str, str]:
    return f"{index:06d}.color.png", f"{index:06d}.depth.png"


class RecordedSource:
    """Frames of a recording directory (the format in this module's docstring), read
    lazily in order. Every file is checked when opened or read; RecordingError names
    the file, what is wrong and what is expected."""

    def __init__(self, directory: str | os.PathLike[str]) -> None:
        self.directory = Path(directory)
        if not self.directory.is_dir():
            raise RecordingError(
                f"{self.directory} is not a directory; a recording is a directory holding "
                "camera.json, frames.json and NNNNNN.color.png / NNNNNN.depth.png per frame"
            )
        self.header = _header(self.directory / "camera.json")
        self._entries = _frame_entries(
            self.directory / "frames.json", self.header.calibration.on_gripper
        )
        for i in range(len(self._entries)):
            for name in _image_names(i):
                if not (self.directory / name).is_file():
                    raise RecordingError(
                        f"{self.directory} lacks {name}: frames.json lists "
                        f"{len(self._entries)} frames, numbered 000000 to "
                        f"{len(self._entries) - 1:06d}"
                    )
        self._next = 0
        self._fixed: CameraInfo | None = None

    def __len__(self) -> int:
        return len(self._entries)

    def __iter__(self) -> Iterator[Frame]:
        """The frames not read yet, in order (a stream: read() and iteration share the
        position; frame(i) reads any frame)."""
        return frames_of(self)

    def __enter__(self) -> RecordedSource:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def camera_info(self, index: int) -> CameraInfo:
        """The camera of frame `index` (moving with the gripper for a wrist camera)."""
        h = self.header
        if not h.calibration.on_gripper and self._fixed is not None:
            return self._fixed
        cam = h.calibration.camera(h.K, h.width, h.height, self._entries[index][1])
        info = _info(h.name, cam)
        if not h.calibration.on_gripper:
            self._fixed = info
        return info

    def frame(self, index: int) -> Frame:
        """Frame `index` (0-based)."""
        if not 0 <= index < len(self._entries):
            raise IndexError(f"frame {index} of a recording of {len(self._entries)} frames")
        h = self.header
        color_name, depth_name = _image_names(index)
        color = cv2.imread(str(self.directory / color_name), cv2.IMREAD_UNCHANGED)
        depth = cv2.imread(str(self.directory / depth_name), cv2.IMREAD_UNCHANGED)
        shape = (h.height, h.width)
        if color is None or color.dtype != np.uint8 or color.shape != (*shape, 3):
            got = "unreadable" if color is None else f"{color.dtype} {color.shape}"
            raise RecordingError(
                f"{self.directory / color_name}: expected an 8-bit RGB PNG of "
                f"{h.width}x{h.height} (camera.json); got {got}"
            )
        if depth is None or depth.dtype != np.uint16 or depth.shape != shape:
            got = "unreadable" if depth is None else f"{depth.dtype} {depth.shape}"
            raise RecordingError(
                f"{self.directory / depth_name}: expected a 16-bit single-channel PNG of "
                f"{h.width}x{h.height} (depth units of depth_scale m, 0 = invalid); got {got}"
            )
        rgb: NDArray[np.uint8] = np.ascontiguousarray(color[:, :, ::-1])
        return Frame(
            camera=self.camera_info(index),
            rgb=rgb,
            depth=decode_depth(depth, h.depth_scale),
            segmentation=None,
            labels={},
            time=self._entries[index][0],
        )

    def read(self) -> Frame:
        """The next frame; EndOfStreamError after the last."""
        if self._next >= len(self._entries):
            raise EndOfStreamError(
                f"the recording {self.directory} has {len(self._entries)} frames"
            )
        self._next += 1
        return self.frame(self._next - 1)

    def close(self) -> None:
        """Nothing stays open between reads; further reads end the stream."""
        self._next = len(self._entries)


def write_recording(
    directory: str | os.PathLike[str],
    frames: Iterable[Frame],
    *,
    depth_scale: float = 0.001,
    calibration: Calibration | None = None,
    base_from_gripper: Sequence[ArrayLike] | None = None,
) -> Path:
    """Write frames (each with rgb and depth, one camera size and intrinsics, increasing
    times) as a recording directory (created; it must not hold a recording already).

    calibration: the extrinsics to store; default the frames' own world_from_camera
    (which must then be the same in every frame: a fixed camera). For a wrist camera give
    a Calibration with gripper_from_camera and base_from_gripper, one 4x4 (m) per frame.
    Depth is stored in units of depth_scale m (1 mm by default, the RealSense convention):
    the round trip quantises it to half a unit. Returns the directory."""
    out = Path(directory)
    if (out / "camera.json").exists():
        raise RecordingError(f"{out} already holds a recording; give a new directory")
    frames = list(frames)
    if not frames:
        raise RecordingError("no frames to write")
    first = frames[0].camera
    calib = calibration or Calibration(world_from_camera=np.array(first.world_from_camera))
    if calib.on_gripper and (base_from_gripper is None or len(base_from_gripper) != len(frames)):
        raise RecordingError(
            f"a wrist-camera calibration needs base_from_gripper for each of the {len(frames)} "
            "frames"
        )
    entries: list[dict[str, Any]] = []
    for i, f in enumerate(frames):
        c = f.camera
        if f.rgb is None or f.depth is None:
            raise RecordingError(f"frame {i} lacks rgb or depth; a recording needs both")
        if (c.width, c.height, c.fx, c.fy, c.cx, c.cy) != (
            first.width, first.height, first.fx, first.fy, first.cx, first.cy,
        ):  # fmt: skip
            raise RecordingError(f"frame {i} has other intrinsics than frame 0; one camera only")
        if f.rgb.shape != (c.height, c.width, 3) or f.depth.shape != (c.height, c.width):
            raise RecordingError(
                f"frame {i}: rgb {f.rgb.shape} and depth {f.depth.shape} must be "
                f"({c.height}, {c.width}, 3) and ({c.height}, {c.width})"
            )
        if calibration is None and not np.allclose(c.world_from_camera, first.world_from_camera):
            raise RecordingError(
                f"frame {i}'s camera moved: give a gripper_from_camera calibration and "
                "base_from_gripper per frame for a moving camera"
            )
        if entries and not f.time > entries[-1]["time"]:
            raise RecordingError(f"frame times must increase; frame {i} has {f.time}")
        entry: dict[str, Any] = {"time": float(f.time)}
        if calib.on_gripper:
            assert base_from_gripper is not None
            pose = _transform(base_from_gripper[i], "write_recording", f"base_from_gripper[{i}]")
            entry["base_from_gripper"] = pose.tolist()
        entries.append(entry)
    out.mkdir(parents=True, exist_ok=True)
    for i, f in enumerate(frames):
        assert f.rgb is not None and f.depth is not None
        color_name, depth_name = _image_names(i)
        for name, image in (
            (color_name, np.ascontiguousarray(f.rgb[:, :, ::-1])),
            (depth_name, encode_depth(f.depth, depth_scale)),
        ):
            if not cv2.imwrite(str(out / name), image):
                raise RecordingError(f"could not write {out / name}")
    header = {
        "format": FORMAT,
        "version": FORMAT_VERSION,
        "name": first.name,
        "width": int(first.width),
        "height": int(first.height),
        "K": intrinsics_matrix(first.fx, first.fy, first.cx, first.cy).tolist(),
        "depth_scale": float(depth_scale),
        **calib.to_json(),
    }
    (out / "frames.json").write_text(json.dumps({"frames": entries}), encoding="utf-8")
    (out / "camera.json").write_text(json.dumps(header, indent=1), encoding="utf-8")
    return out


# --- Intel RealSense ------------------------------------------------------------------


def _pyrealsense() -> Any:
    try:
        import pyrealsense2  # type: ignore[import-not-found, unused-ignore]
    except ImportError:
        raise ImportError(f"RealSenseSource needs pyrealsense2: {REALSENSE_HINT}") from None
    return pyrealsense2


class RealSenseSource:
    """Aligned RGB-D frames of an Intel RealSense camera (D400 series) through pyrealsense2.

    Depth is aligned to the colour stream (rs.align), so both images share the colour
    camera's intrinsics, read from the stream profile (rs.intrinsics fx, fy, ppx, ppy);
    depth units come from the device's depth scale. The colour stream's lens distortion
    is not removed (the D400 colour model is near-rectified; check its coeffs for yours).
    calibration: where the camera is (load_calibration of the user's calibration file);
    for a wrist camera, base_from_gripper returns the robot's pose (4x4, m) at each read.
    time: s since the first frame, from the device's timestamps.

    Not tested here: it needs the camera. The tests cover the missing-extra error and
    the pure conversions it shares with RecordedSource (decode_depth, intrinsics_matrix).
    """

    def __init__(
        self,
        calibration: Calibration,
        *,
        width: int = 640,
        height: int = 480,
        fps: int = 30,
        serial: str | None = None,
        base_from_gripper: Callable[[], ArrayLike] | None = None,
        timeout_ms: int = 5000,
    ) -> None:
        rs = _pyrealsense()
        if calibration.on_gripper and base_from_gripper is None:
            raise RecordingError(
                "a wrist camera (gripper_from_camera) needs base_from_gripper: a function "
                "returning the robot's pose (4x4, m) when a frame is read"
            )
        self._rs = rs
        self.calibration = calibration
        self._pose = base_from_gripper
        self._timeout_ms = timeout_ms
        config = rs.config()
        if serial is not None:
            config.enable_device(serial)
        config.enable_stream(rs.stream.color, width, height, rs.format.rgb8, fps)
        config.enable_stream(rs.stream.depth, width, height, rs.format.z16, fps)
        self._pipeline = rs.pipeline()
        try:
            profile = self._pipeline.start(config)
        except RuntimeError as exc:
            raise RuntimeError(
                f"no RealSense camera could be started ({exc}); connect one (check "
                "`rs-enumerate-devices`) or give its serial"
            ) from None
        self.depth_scale = float(profile.get_device().first_depth_sensor().get_depth_scale())
        self._align = rs.align(rs.stream.color)
        self._t0: float | None = None

    def read(self) -> Frame:
        """The next aligned frame."""
        frames = self._align.process(self._pipeline.wait_for_frames(self._timeout_ms))
        color, depth = frames.get_color_frame(), frames.get_depth_frame()
        intr = color.profile.as_video_stream_profile().get_intrinsics()
        K = intrinsics_matrix(intr.fx, intr.fy, intr.ppx, intr.ppy)
        pose = self._pose() if self._pose is not None else None
        cam = self.calibration.camera(K, intr.width, intr.height, pose)
        stamp = float(frames.get_timestamp()) / 1000.0
        self._t0 = stamp if self._t0 is None else self._t0
        return Frame(
            camera=_info("realsense", cam),
            rgb=np.array(color.get_data(), dtype=np.uint8, copy=True),
            depth=decode_depth(np.asarray(depth.get_data()), self.depth_scale),
            segmentation=None,
            labels={},
            time=stamp - self._t0,
        )

    def close(self) -> None:
        """Stop the camera's streams."""
        self._pipeline.stop()
