"""Stills of an episode: its start and end from the top and front cameras, and a strip of
top views evenly spaced over it, as small JPEG files beside the record, whatever the
video setting (under the default `--video failures` a success has no video).

While the world steps, its physics state is copied every SAMPLE_STEPS steps (a few kB
each); at most MAX_STATES are kept: when full, every other one is dropped and the
period doubles, so the kept states stay evenly spaced over the episode. render() draws
the chosen states once, at the end, through the world's own renderer, in the GL context
that detect_object's top camera already uses: the stills hide the robot as the top
camera does (nothing covers the objects, and no context with the robot's meshes is
made for them). Times are s of episode time: simulated, from the episode's first step,
summed over attempts (a scene reset sets the world's clock back; this one runs on).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Literal, get_args

import cv2
import mujoco
import numpy as np
from numpy.typing import NDArray

from trajgen.agent.record import StillRecord, StillsRecord
from trajgen.agent.vision import resized
from trajgen.sim import World

__all__ = [
    "MAX_STILL_BYTES",
    "STILL_KINDS",
    "STILL_SIZE",
    "STRIP_FRAMES",
    "STRIP_SIZE",
    "Still",
    "StillKind",
    "StillsRecorder",
    "save_stills",
]

StillKind = Literal["start-top", "start-front", "end-top", "end-front", "strip"]
STILL_KINDS: tuple[StillKind, ...] = get_args(StillKind)
"""The stills of every episode, in the order they are written."""
STILL_SIZE = (320, 240)
"""px (width, height) of a start or end view."""
STRIP_FRAMES = 6
"""Top views in the strip, the first at the episode's start and the last at its end."""
STRIP_SIZE = (160, 120)
"""px (width, height) of one frame of the strip; the strip is STRIP_FRAMES of them side
by side, 2 px apart."""
MAX_STILL_BYTES = 40_000
"""The most bytes one still's file holds: a larger JPEG is encoded again at a lower
quality (JPEG_QUALITIES)."""
JPEG_QUALITIES = (85, 70, 50, 30)
SAMPLE_STEPS = 125
"""Physics steps between copies of the state (0.25 s at the 2 ms step)."""
MAX_STATES = 64
"""States kept for the strip (a few kB each)."""
_STATE = mujoco.mjtState.mjSTATE_INTEGRATION
"""What a copy holds: positions, velocities, mocap poses, equality switches (what drawing
needs and more)."""
_GAP = 2


@dataclass(frozen=True)
class Still:
    """One picture. jpeg: the file's bytes; width, height: px; times_s: the episode time
    of each view in it (s; a strip: one per frame, left to right)."""

    kind: StillKind
    jpeg: bytes
    width: int
    height: int
    times_s: tuple[float, ...]


def _jpeg(rgb: NDArray[np.uint8]) -> bytes:
    bgr = np.ascontiguousarray(rgb[..., ::-1])
    data = b""
    for quality in JPEG_QUALITIES:
        ok, buf = cv2.imencode(".jpg", bgr, [cv2.IMWRITE_JPEG_QUALITY, quality])
        if not ok:  # pragma: no cover - OpenCV encodes any uint8 RGB image
            raise RuntimeError("OpenCV could not encode a still as JPEG")
        data = buf.tobytes()
        if len(data) <= MAX_STILL_BYTES:
            break
    return data


def _label(rgb: NDArray[np.uint8], text: str) -> NDArray[np.uint8]:
    """A copy of rgb with text, white on a dark band, in its top-left corner."""
    out = np.array(rgb, dtype=np.uint8, copy=True)
    font, scale = cv2.FONT_HERSHEY_SIMPLEX, 0.35
    (tw, th), _ = cv2.getTextSize(text, font, scale, 1)
    cv2.rectangle(out, (0, 0), (tw + 6, th + 6), (30, 30, 30), thickness=-1)
    cv2.putText(out, text, (3, th + 3), font, scale, (255, 255, 255), 1, cv2.LINE_AA)
    return out


class StillsRecorder:
    """Copies world's state as it steps (from now on) and renders the stills at the end."""

    def __init__(self, world: World) -> None:
        self._world = world
        self._steps = 0
        self._period = SAMPLE_STEPS
        self._states: list[tuple[int, NDArray[np.float64]]] = [(0, self._copy())]
        world.add_step_callback(self._on_step)

    def _copy(self) -> NDArray[np.float64]:
        m = self._world.model
        state = np.empty(mujoco.mj_stateSize(m, _STATE))
        mujoco.mj_getState(m, self._world.data, state, _STATE)
        return state

    def _on_step(self, world: World) -> None:
        """Before each physics step: the state after self._steps steps."""
        if self._steps and self._steps % self._period == 0:
            self._states.append((self._steps, self._copy()))
            if len(self._states) > MAX_STATES:
                self._period *= 2
                self._states = [s for s in self._states if s[0] % self._period == 0]
        self._steps += 1

    def render(self) -> tuple[Still, ...]:
        """The stills of the episode so far (the world's state now is its end), in
        STILL_KINDS order."""
        world = self._world
        dt = float(world.model.opt.timestep)
        end = (self._steps, self._copy())
        scratch = mujoco.MjData(world.model)
        kept = [*self._states, end]
        steps = np.array([k for k, _ in kept], dtype=np.float64)
        nearest = [int(np.argmin(np.abs(steps - t))) for t in np.linspace(0, end[0], STRIP_FRAMES)]
        picks = [kept[i] for i in nearest]
        picks[0], picks[-1] = self._states[0], end
        w, h = STILL_SIZE

        def view(state: NDArray[np.float64], camera: str) -> NDArray[np.uint8]:
            mujoco.mj_setState(world.model, scratch, state, _STATE)
            mujoco.mj_forward(world.model, scratch)
            frame = world.render(
                camera,
                width=w,
                height=h,
                depth=False,
                segmentation=False,
                show_robot=False,
                data=scratch,
            )
            assert frame.rgb is not None
            return frame.rgb

        start_top, end_top = view(picks[0][1], "top"), view(end[1], "top")
        out = [
            Still("start-top", _jpeg(start_top), w, h, (0.0,)),
            Still("start-front", _jpeg(view(picks[0][1], "front")), w, h, (0.0,)),
            Still("end-top", _jpeg(end_top), w, h, (end[0] * dt,)),
            Still("end-front", _jpeg(view(end[1], "front")), w, h, (end[0] * dt,)),
        ]
        frames = []
        for k, (step, state) in enumerate(picks):
            top = start_top if k == 0 else end_top if k == len(picks) - 1 else view(state, "top")
            frames.append(_label(resized(top, STRIP_SIZE[0]), f"t={step * dt:.1f} s"))
        fw, fh = STRIP_SIZE
        strip = np.full((fh, len(frames) * (fw + _GAP) - _GAP, 3), 255, dtype=np.uint8)
        for k, frame in enumerate(frames):
            strip[:, k * (fw + _GAP) : k * (fw + _GAP) + fw] = frame
        times = tuple(step * dt for step, _ in picks)
        out.append(Still("strip", _jpeg(strip), strip.shape[1], fh, times))
        return tuple(out)


def save_stills(stills: tuple[Still, ...], out_dir: Path, ident: str) -> StillsRecord:
    """Write stills as <out_dir>/<ident>.stills/<kind>.jpg; what the record lists of them
    (the folder's name relative to out_dir)."""
    folder = f"{ident}.stills"
    (out_dir / folder).mkdir(parents=True, exist_ok=True)
    files = []
    for s in stills:
        name = f"{s.kind}.jpg"
        (out_dir / folder / name).write_bytes(s.jpeg)
        files.append(
            StillRecord(
                file=name,
                kind=s.kind,
                width=s.width,
                height=s.height,
                bytes=len(s.jpeg),
                times_s=list(s.times_s),
            )
        )
    return StillsRecord(folder=folder, files=files)
