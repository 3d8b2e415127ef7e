"""An episode's video, streamed to disk: states at the frame rate, rendered and encoded
off the stepping thread.

At each frame time the world hands the writer its physics state (a few kB); a
background thread with its own MjData and renderer (its own GL context) sets that
state, renders the camera, lets an optional decorate hook add user geoms to the scene
(overlays), and pipes the image to ffmpeg (imageio-ffmpeg), which encodes in its own
process. No frame is kept: memory holds at most QUEUE_STATES pending states, and
stepping waits for the renderer rather than grow beyond that.
"""

from __future__ import annotations

import copy
import queue
import threading
from collections.abc import Callable
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
from numpy.typing import NDArray

from trajgen.sim.cameras import ROBOT_GROUP
from trajgen.sim.scene import HIDDEN_GROUP, BuiltScene, CameraSpec

__all__ = ["QUEUE_STATES", "Decorate", "VideoWriter"]

QUEUE_STATES = 256
"""States waiting to be rendered before the world waits for the renderer."""

Decorate = Callable[[mujoco.MjvScene, float], None]
"""Adds user geoms to a frame's scene (scene, simulated time in s) before it is drawn."""

_STATE = mujoco.mjtState.mjSTATE_FULLPHYSICS


class VideoWriter:
    """Frames of one camera at fps (frames per simulated second), width x height px,
    written to path (mp4, H.264) as they come. Call close() to finish the file.

    side: a second camera drawn as a panel to the right, side_width x height px
    (decorated by side_decorate); the frame is then width + side_width wide.
    samples: multisampling of the video's renderer (0: none; the scene's cameras use 4,
    which on a software renderer doubles the cost of a frame with the robot in it)."""

    def __init__(
        self,
        built: BuiltScene,
        camera: CameraSpec,
        path: str | Path,
        *,
        fps: float,
        width: int,
        height: int,
        decorate: Decorate | None = None,
        side: CameraSpec | None = None,
        side_width: int = 0,
        side_decorate: Decorate | None = None,
        samples: int = 0,
    ) -> None:
        if not fps > 0:
            raise ValueError(f"video fps must be > 0, got {fps}")
        m = built.model
        if width > m.vis.global_.offwidth or height > m.vis.global_.offheight:
            raise ValueError(
                f"video size {width}x{height} exceeds the offscreen buffer "
                f"{m.vis.global_.offwidth}x{m.vis.global_.offheight}"
            )
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.fps = fps
        self.frames = 0
        self._model = m
        self._camera = camera
        self._size = (width, height)
        self._decorate = decorate
        self._side = side
        self._side_width = side_width if side is not None else 0
        self._side_decorate = side_decorate
        if not 0 <= samples <= 16:
            raise ValueError(f"video samples must be in 0..16, got {samples}")
        self._samples = samples
        if side is not None and not 0 < side_width <= m.vis.global_.offwidth:
            raise ValueError(f"side panel width must be in 1..{m.vis.global_.offwidth} px")
        self._queue: queue.Queue[tuple[float, NDArray[np.float64]] | None] = queue.Queue(
            QUEUE_STATES
        )
        self._error: BaseException | None = None
        self._thread = threading.Thread(target=self._run, name="trajgen-video", daemon=True)
        self._thread.start()

    @property
    def period(self) -> float:
        """s of simulated time between frames."""
        return 1.0 / self.fps

    def capture(self, d: mujoco.MjData) -> None:
        """Queue the current state as the next frame (waits if QUEUE_STATES are pending)."""
        if self._error is not None:
            raise RuntimeError(f"the video renderer failed: {self._error}") from self._error
        state = np.empty(mujoco.mj_stateSize(self._model, _STATE))
        mujoco.mj_getState(self._model, d, state, _STATE)
        self._queue.put((float(d.time), state))

    def close(self) -> Path | None:
        """Render what is queued, finish the file; the path, or None when no frame came."""
        if self._thread.is_alive():
            self._queue.put(None)
            self._thread.join()
        if self._error is not None:
            raise RuntimeError(f"the video renderer failed: {self._error}") from self._error
        if self.frames == 0:
            self.path.unlink(missing_ok=True)
            return None
        return self.path

    def _run(self) -> None:
        writer: Any = None
        renderer: mujoco.Renderer | None = None
        side: mujoco.Renderer | None = None
        try:
            import imageio.v2 as imageio

            m = copy.copy(self._model)  # its own render settings
            m.vis.quality.offsamples = self._samples
            d = mujoco.MjData(m)
            width, height = self._size
            renderer = mujoco.Renderer(m, height=height, width=width)
            opt = mujoco.MjvOption()
            opt.geomgroup[ROBOT_GROUP] = 1 if self._camera.show_robot else 0
            opt.geomgroup[HIDDEN_GROUP] = 0
            side_opt = mujoco.MjvOption()
            side_opt.geomgroup[HIDDEN_GROUP] = 0
            if self._side is not None:
                side_opt.geomgroup[ROBOT_GROUP] = 1 if self._side.show_robot else 0
                side = mujoco.Renderer(m, height=height, width=self._side_width)
            while (item := self._queue.get()) is not None:
                t, state = item
                mujoco.mj_setState(m, d, state, _STATE)
                mujoco.mj_forward(m, d)
                renderer.update_scene(d, camera=self._camera.name, scene_option=opt)
                if self._decorate is not None:
                    self._decorate(renderer.scene, t)
                image = renderer.render()
                if side is not None and self._side is not None:
                    side.update_scene(d, camera=self._side.name, scene_option=side_opt)
                    if self._side_decorate is not None:
                        self._side_decorate(side.scene, t)
                    image = np.concatenate([image, side.render()], axis=1)
                if writer is None:
                    writer = imageio.get_writer(
                        str(self.path), fps=self.fps, codec="libx264", quality=7,
                        macro_block_size=8, ffmpeg_log_level="error",
                    )  # fmt: skip
                writer.append_data(image)
                self.frames += 1
        except BaseException as exc:  # reported to the stepping thread by capture/close
            self._error = exc
            while self._queue.get() is not None:  # unblock a waiting capture
                pass
        finally:
            if writer is not None:
                writer.close()
            if renderer is not None:
                renderer.close()
            if side is not None:
                side.close()
