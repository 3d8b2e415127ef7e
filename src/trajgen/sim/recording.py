"""Recording an episode: ground truth at every control tick, frames at set rates, video
states at its frame rate (trajgen.sim.video streams them to disk), mp4 from frames."""

from __future__ import annotations

import math
from collections.abc import Sequence
from concurrent.futures import Future
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import mujoco
import numpy as np
from numpy.typing import NDArray

from trajgen.sim.contacts import ContactFlags, ContactProbe
from trajgen.sim.gather import Gather
from trajgen.sim.robot_models import pad_gap
from trajgen.sim.scene import BuiltScene, CameraSpec
from trajgen.sim.types import Frame, Trace
from trajgen.sim.video import VideoWriter, mp4_writer

__all__ = ["FrameStream", "RecordedWorld", "Recorder", "Recording", "write_video"]


class RecordedWorld(Protocol):
    """What a Recorder reads of the world it records (trajgen.sim.World).

    tcp_site, gripper_act: ids (-1 without a robot); finger_qpos_adr: qpos addresses of
    the finger joints; pad_geom_ids: the pads the gripper width is measured between
    (empty: from the finger joints). has_signals: whether signals() reports anything."""

    @property
    def built(self) -> BuiltScene: ...
    @property
    def data(self) -> mujoco.MjData: ...
    @property
    def cameras(self) -> dict[str, CameraSpec]: ...
    @property
    def contact_probe(self) -> ContactProbe: ...
    @property
    def tcp_site(self) -> int: ...
    @property
    def gripper_act(self) -> int: ...
    @property
    def finger_qpos_adr(self) -> NDArray[np.int64]: ...
    @property
    def pad_geom_ids(self) -> NDArray[np.int64]: ...
    @property
    def has_signals(self) -> bool: ...
    def signals(self) -> dict[str, NDArray[np.float64]]: ...
    def render_later(
        self,
        camera: str,
        *,
        width: int | None = None,
        height: int | None = None,
        rgb: bool = True,
        depth: bool = True,
        segmentation: bool = True,
        show_robot: bool | None = None,
    ) -> Future[Frame]: ...


@dataclass(frozen=True)
class FrameStream:
    """Frames of one camera to record while the world steps.

    camera: "top" or "front". fps: frames per simulated second. width, height:
    px. rgb, depth, segmentation: which images each frame holds.
    """

    camera: str
    fps: float = 10.0
    width: int = 320
    height: int = 240
    rgb: bool = True
    depth: bool = False
    segmentation: bool = False

    @property
    def period(self) -> float:
        """s of simulated time between frames."""
        return 1.0 / self.fps


@dataclass(frozen=True)
class Recording:
    """What was recorded: the ground-truth trace and the frames of each stream (by camera)."""

    trace: Trace
    frames: dict[str, tuple[Frame, ...]]


_CHUNK = 64
"""Control ticks of raw geom poses kept before their contact flags are computed."""


class Recorder:
    """Accumulates samples; World drives it (see World.start_recording).

    Per tick it reads the raw state it needs (object poses, the controlled point, the
    fingers, the colliding geoms' poses) with one Gather call; contact flags and lowest
    points are computed from the geom poses in batches of _CHUNK ticks
    (ContactProbe.evaluate), so memory stays bounded and a tick costs about one copy.
    """

    def __init__(
        self, world: RecordedWorld, streams: Sequence[FrameStream], video: VideoWriter | None = None
    ) -> None:
        for s in streams:
            if s.camera not in world.cameras:
                raise KeyError(f"unknown camera {s.camera!r}; cameras: {sorted(world.cameras)}")
            if not s.fps > 0:
                raise ValueError(f"stream fps must be > 0, got {s.fps}")
        self._world = world
        self._probe = world.contact_probe
        bodies = np.array([o.body_id for o in world.built.objects], dtype=np.int64)
        one = np.zeros(1, dtype=np.int64)
        self._gather = Gather(
            world.data,
            [
                ("pos", "xpos", bodies),
                ("quat", "xquat", bodies),
                ("tcp_pos", "site_xpos", one + world.tcp_site),
                ("tcp_mat", "site_xmat", one + world.tcp_site),
                ("fingers", "qpos", np.asarray(world.finger_qpos_adr, dtype=np.int64)),
                *(
                    [("pads", "geom_xpos", np.asarray(world.pad_geom_ids, dtype=np.int64))]
                    if len(world.pad_geom_ids)
                    else []
                ),
                ("ctrl", "ctrl", one + world.gripper_act),
                ("geom_pos", "geom_xpos", self._probe.geom_ids),
                ("geom_mat", "geom_xmat", self._probe.geom_ids),
            ],
        )
        self._streams = tuple(streams)
        self._next_frame = [world.data.time for _ in streams]
        self._video = video
        self._next_video = world.data.time
        self._frames: list[list[Future[Frame]]] = [[] for _ in streams]
        self._signals: dict[str, list[np.ndarray]] = {}
        self._time: list[float] = []
        self._raw: list[np.ndarray] = []
        self._chunks: list[dict[str, np.ndarray]] = []
        self._flags: list[ContactFlags] = []

    def sample(self) -> None:
        """Record the current state (called by the world at every control tick)."""
        w = self._world
        t = w.data.time
        self._time.append(t)
        self._raw.append(self._gather.sample())
        if len(self._raw) >= _CHUNK:
            self._flush()
        if w.has_signals:
            signals = self._signals
            for k, v in w.signals().items():
                if k in signals:
                    signals[k].append(v)
                else:
                    signals[k] = [v]
        if self._video is not None and t + 1e-9 >= self._next_video:
            self._video.capture(w.data)
            k = max(1, math.floor((t - self._next_video) / self._video.period) + 1)
            self._next_video += k * self._video.period
        for i, stream in enumerate(self._streams):
            if t + 1e-9 >= self._next_frame[i]:
                self._frames[i].append(
                    w.render_later(
                        stream.camera,
                        width=stream.width,
                        height=stream.height,
                        rgb=stream.rgb,
                        depth=stream.depth,
                        segmentation=stream.segmentation,
                    )
                )
                # catch up without bursts if a long step skipped frames
                k = max(1, math.floor((t - self._next_frame[i]) / stream.period) + 1)
                self._next_frame[i] += k * stream.period

    def _flush(self) -> None:
        if not self._raw:
            return
        f = self._gather.split(np.stack(self._raw))
        self._raw = []
        n = f["geom_mat"].shape[0]
        self._flags.append(
            self._probe.evaluate(f.pop("geom_pos"), f.pop("geom_mat").reshape(n, -1, 9))
        )
        # the gripper's width and command, row by row, once per row however often
        # recording() is asked for
        w, rm = self._world, self._world.built.mounted
        if rm is not None:
            if len(w.pad_geom_ids):
                mat = f["tcp_mat"].reshape(n, 9)
                rows = zip(f["pads"], mat, strict=True)
                f["width"] = np.array([pad_gap(p, m, rm.pad_inset) for p, m in rows])
            else:
                f["width"] = (
                    f["fingers"].reshape(n, len(w.finger_qpos_adr)).sum(axis=1) + rm.width_offset
                )
            f["closed"] = np.array(
                [rm.closed_command(float(c)) for c in f["ctrl"].reshape(n)], dtype=np.bool_
            )
        self._chunks.append(f)

    def recording(self) -> Recording:
        """Everything recorded so far."""
        self._flush()
        w = self._world
        names = tuple(o.name for o in w.built.objects)
        n = len(names)

        def column(key: str, shape: tuple[int, ...]) -> np.ndarray:
            if not self._chunks:
                return np.zeros((0, *shape), dtype=np.float64)
            return np.concatenate([c[key] for c in self._chunks]).reshape(-1, *shape)

        def flags(field: str, shape: tuple[int, ...], dtype: type) -> np.ndarray:
            if not self._flags:
                return np.zeros((0, *shape), dtype=dtype)
            return np.concatenate([getattr(f, field) for f in self._flags]).astype(dtype)

        mat = column("tcp_mat", (9,))
        yaw = np.arctan2(mat[:, 3], mat[:, 0])
        _ = w.built.robot  # SceneError for a world built without a robot, as before
        trace = Trace(
            object_names=names,
            time=np.asarray(self._time, dtype=np.float64),
            pos=column("pos", (n, 3)),
            quat=column("quat", (n, 4)),
            tcp=np.concatenate([column("tcp_pos", (3,)), yaw[:, None]], axis=1),
            gripper_width=column("width", ()),
            gripper_closed=column("closed", ()).astype(np.bool_),
            touching_table=flags("table", (n,), np.bool_),
            touching_robot=flags("robot", (n,), np.bool_),
            touching=flags("pair", (n, n), np.bool_),
            lowest_z=flags("lowest_z", (n,), np.float64),
            # np.array of same-shaped rows: np.stack's values at a fraction of its cost
            signals={k: np.array(v, dtype=np.float64) for k, v in self._signals.items()},
        )
        frames = {}
        for stream, fr in zip(self._streams, self._frames, strict=True):
            frames[stream.camera] = tuple(f.result() for f in fr)
        return Recording(trace=trace, frames=frames)


def write_video(path: str | Path, frames: Sequence[Frame], fps: float) -> Path:
    """Write the RGB images of frames to an mp4 (H.264 through imageio-ffmpeg); returns path."""
    images = [f.rgb for f in frames if f.rgb is not None]
    if not images:
        raise ValueError("no RGB frames to write; record a stream with rgb=True")
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    writer: Any
    with mp4_writer(out, fps) as writer:
        for img in images:
            writer.append_data(img)
    return out
