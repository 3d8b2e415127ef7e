"""Recording an episode: ground truth at every control tick, frames at set rates, mp4."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from trajgen.sim.types import Frame, Trace

if TYPE_CHECKING:
    from trajgen.sim.world import World

__all__ = ["FrameStream", "Recorder", "Recording", "write_video"]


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


class Recorder:
    """Accumulates samples; World drives it (see World.start_recording)."""

    def __init__(self, world: World, streams: Sequence[FrameStream]) -> None:
        for s in streams:
            if s.camera not in world.cameras:
                raise KeyError(f"unknown camera {s.camera!r}; cameras: {sorted(world.cameras)}")
            if not s.fps > 0:
                raise ValueError(f"stream fps must be > 0, got {s.fps}")
        self._world = world
        self._streams = tuple(streams)
        self._next_frame = [world.data.time for _ in streams]
        self._frames: list[list[Frame]] = [[] for _ in streams]
        self._signals: dict[str, list[np.ndarray]] = {}
        self._rows: dict[str, list[np.ndarray]] = {
            k: []
            for k in (
                "time",
                "pos",
                "quat",
                "tcp",
                "gripper_width",
                "gripper_closed",
                "touching_table",
                "touching_robot",
                "touching",
                "lowest_z",
            )
        }

    def sample(self) -> None:
        """Record the current state (called by the world at every control tick)."""
        w = self._world
        s = w.state_sample()
        for k, v in s.items():
            self._rows[k].append(v)
        for k, v in w.signals().items():
            self._signals.setdefault(k, []).append(v)
        t = w.data.time
        for i, stream in enumerate(self._streams):
            if t + 1e-9 >= self._next_frame[i]:
                self._frames[i].append(
                    w.render(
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

    def recording(self) -> Recording:
        """Everything recorded so far."""
        names = tuple(o.name for o in self._world.built.objects)
        n = len(names)
        r = self._rows
        t = len(r["time"])

        def stack(key: str, shape: tuple[int, ...], dtype: type) -> np.ndarray:
            if t == 0:
                return np.zeros((0, *shape), dtype=dtype)
            return np.stack(r[key]).astype(dtype)

        trace = Trace(
            object_names=names,
            time=stack("time", (), np.float64),
            pos=stack("pos", (n, 3), np.float64),
            quat=stack("quat", (n, 4), np.float64),
            tcp=stack("tcp", (4,), np.float64),
            gripper_width=stack("gripper_width", (), np.float64),
            gripper_closed=stack("gripper_closed", (), np.bool_),
            touching_table=stack("touching_table", (n,), np.bool_),
            touching_robot=stack("touching_robot", (n,), np.bool_),
            touching=stack("touching", (n, n), np.bool_),
            lowest_z=stack("lowest_z", (n,), np.float64),
            signals={k: np.stack(v).astype(np.float64) for k, v in self._signals.items()},
        )
        frames = {}
        for stream, fr in zip(self._streams, self._frames, strict=True):
            frames[stream.camera] = tuple(fr)
        return Recording(trace=trace, frames=frames)


def write_video(path: str | Path, frames: Sequence[Frame], fps: float) -> Path:
    """Write the RGB images of frames to an mp4 (H.264 through imageio-ffmpeg); returns path."""
    import imageio.v2 as imageio

    images = [f.rgb for f in frames if f.rgb is not None]
    if not images:
        raise ValueError("no RGB frames to write; record a stream with rgb=True")
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    writer: Any
    with imageio.get_writer(
        str(out), fps=fps, codec="libx264", quality=7, macro_block_size=8, ffmpeg_log_level="error"
    ) as writer:
        for img in images:
            writer.append_data(img)
    return out
