"""A live viewer: MuJoCo's interactive viewer (passive mode) following an episode.

MuJoCo picks its GL backend when it is first imported, and the episode's process renders
headless (EGL); the viewer needs a window (GLFW on a display). So the viewer is a child
process started with MUJOCO_GL=glfw: it loads the compiled model from a file, then for
each message (physics state, overlay frame) sets the state, draws the overlays into the
viewer's user scene and syncs the window. The episode paces itself to simulated time x
speed so that a person can follow it.

Run as a module (`python -m trajgen.viz.viewer MODEL.mjb`) it is that child process.
"""

from __future__ import annotations

import os
import pickle
import struct
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import IO, Any

import mujoco
import numpy as np
from numpy.typing import NDArray

from trajgen.errors import InvalidValueError, UsageError
from trajgen.viz.overlays import OVERLAYS, OverlayFrame, OverlayTimeline, draw

__all__ = ["VIEWER_FPS", "LiveViewer", "ViewerError", "display_problem"]

VIEWER_FPS = 30.0
"""Frames per simulated second sent to the viewer."""
_STATE = mujoco.mjtState.mjSTATE_FULLPHYSICS


class ViewerError(UsageError, RuntimeError):
    """The viewer cannot open; the message says what is missing."""


def display_problem() -> str | None:
    """Why no window can open here (no display), or None."""
    if os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"):
        return None
    return (
        "--viewer needs a display, and neither DISPLAY nor WAYLAND_DISPLAY is set: run it in a "
        "desktop session (or under a virtual display, e.g. `xvfb-run -a trajgen run ...`), or "
        "leave --viewer off and watch the mp4"
    )


class LiveViewer:
    """The parent side: send states of model's world to a viewer process, paced to
    simulated time x speed (speed 1 = real time, 2 = twice as fast)."""

    def __init__(
        self, model: mujoco.MjModel, timeline: OverlayTimeline, *, speed: float = 1.0
    ) -> None:
        problem = display_problem()
        if problem is not None:
            raise ViewerError(problem)
        if not speed > 0:
            raise InvalidValueError(f"viewer speed must be > 0, got {speed}")
        self.speed = speed
        self.timeline = timeline
        self.frames = 0
        self._model = model
        self._dir = tempfile.TemporaryDirectory(prefix="trajgen-viewer-")
        path = Path(self._dir.name) / "model.mjb"
        mujoco.mj_saveModel(model, str(path), None)
        env = {**os.environ, "MUJOCO_GL": "glfw"}
        env.pop("PYOPENGL_PLATFORM", None)
        self._proc = subprocess.Popen(
            [sys.executable, "-m", "trajgen.viz.viewer", str(path), ",".join(timeline.overlays)],
            stdin=subprocess.PIPE,
            env=env,
        )
        self._next = 0.0
        self._anchor: tuple[float, float] | None = None  # (sim s, wall s)
        self._last_t = -1.0
        self.broken: str | None = None

    @property
    def period(self) -> float:
        """s of simulated time between frames."""
        return 1.0 / VIEWER_FPS

    def offer(self, d: mujoco.MjData, *, force: bool = False) -> None:
        """Send the state when a frame is due (or now: force), then wait until wall time
        catches up."""
        t = float(d.time)
        if t < self._last_t:  # a re-plan reset the world
            self._next, self._anchor = 0.0, None
        self._last_t = t
        if (t + 1e-9 < self._next and not force) or self.broken is not None:
            return
        self._next = t + self.period
        state = np.empty(mujoco.mj_stateSize(self._model, _STATE))
        mujoco.mj_getState(self._model, d, state, _STATE)
        self.send(state, self.timeline.frame(self.timeline.epoch, t))
        now = time.monotonic()
        if self._anchor is None:
            self._anchor = (t, now)
        due = self._anchor[1] + (t - self._anchor[0]) / self.speed
        if due > now:
            time.sleep(min(due - now, 1.0))

    def send(self, state: NDArray[np.float64], frame: OverlayFrame) -> None:
        """One frame to the viewer (a lost viewer is noted in `broken`, never raised)."""
        stdin = self._proc.stdin
        if stdin is None or self._proc.poll() is not None:
            self.broken = "the viewer window was closed"
            return
        blob = pickle.dumps((state, frame), protocol=pickle.HIGHEST_PROTOCOL)
        try:
            stdin.write(struct.pack("<I", len(blob)) + blob)
            stdin.flush()
        except (BrokenPipeError, OSError):
            self.broken = "the viewer window was closed"
            return
        self.frames += 1

    def close(self, linger_s: float = 0.0) -> None:
        """Tell the viewer the episode ended; keep the window linger_s s, then stop it."""
        if self._proc.stdin is not None:
            try:
                self._proc.stdin.write(struct.pack("<Id", 0, linger_s))
                self._proc.stdin.close()
            except (BrokenPipeError, OSError):
                pass
        try:
            self._proc.wait(timeout=linger_s + 10.0)
        except subprocess.TimeoutExpired:
            self._proc.terminate()
            self._proc.wait(timeout=10)
        self._dir.cleanup()


def _read(stream: IO[bytes]) -> tuple[NDArray[np.float64], OverlayFrame] | float:
    """The next frame, or at the end the s the window should stay open."""
    head = stream.read(4)
    if len(head) < 4:
        return 0.0
    (n,) = struct.unpack("<I", head)
    if n == 0:
        tail = stream.read(8)
        return float(struct.unpack("<d", tail)[0]) if len(tail) == 8 else 0.0
    blob = stream.read(n)
    item: Any = pickle.loads(blob)  # our own parent process wrote it
    return item  # type: ignore[no-any-return]


def _child(model_path: str, overlays: str) -> int:
    import mujoco.viewer

    shown = tuple(o for o in overlays.split(",") if o in OVERLAYS and o != "caption")
    m = mujoco.MjModel.from_binary_path(model_path)
    d = mujoco.MjData(m)
    with mujoco.viewer.launch_passive(m, d, show_left_ui=False, show_right_ui=False) as v:
        v.cam.lookat[:] = (0.0, 0.5, 0.1)
        v.cam.distance, v.cam.azimuth, v.cam.elevation = 1.6, 90.0, -45.0
        stdin = sys.stdin.buffer
        linger = 0.0
        while v.is_running():
            item = _read(stdin)
            if isinstance(item, float):
                linger = item
                break
            state, frame = item
            mujoco.mj_setState(m, d, state, _STATE)
            mujoco.mj_forward(m, d)
            with v.lock():
                v.user_scn.ngeom = 0
                draw(v.user_scn, frame, shown)
            if "caption" in overlays and frame.caption:
                v.set_texts(
                    (
                        mujoco.mjtFont.mjFONT_NORMAL,
                        mujoco.mjtGridPos.mjGRID_TOPLEFT,
                        "\n".join(frame.caption),
                        "",
                    )
                )
            v.sync()
        end = time.monotonic() + linger
        while v.is_running() and time.monotonic() < end:
            v.sync()
            time.sleep(0.05)
    return 0


if __name__ == "__main__":
    raise SystemExit(_child(sys.argv[1], sys.argv[2] if len(sys.argv) > 2 else ""))
