"""An episode's video, streamed to disk: states at the frame rate, rendered and encoded
off the stepping thread.

At each frame time the world hands the writer its physics state (a few kB); a
background thread with its own MjData and renderer (its own GL context, made from a
model copy whose robot meshes are decimated, dropped once the context is made) sets
that state, renders the camera, lets an optional decorate hook add user geoms to the
scene and an annotate hook draw on the image (overlays), and pipes the image to ffmpeg
(imageio-ffmpeg), which encodes in its own process. No frame is kept: memory holds at
most QUEUE_STATES pending states, and stepping waits for the renderer rather than grow
beyond that. A deferred writer keeps every state instead and renders them at close(),
or never (discard()).
"""

from __future__ import annotations

import queue
import threading
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
from numpy.typing import NDArray

from trajgen.sim.cameras import ROBOT_GROUP, RenderContext, camera_info
from trajgen.sim.heap import return_free_memory
from trajgen.sim.lod import decimated
from trajgen.sim.scene import HIDDEN_GROUP, BuiltScene, CameraSpec
from trajgen.sim.threads import leave_signals_to_main
from trajgen.sim.types import CameraInfo

__all__ = [
    "MESH_DETAIL",
    "QUEUE_STATES",
    "Annotate",
    "Decorate",
    "Panel",
    "VideoWriter",
    "mp4_writer",
]

MESH_DETAIL = 0.15
"""Share of the robot's mesh triangles the video draws (trajgen.sim.lod.decimated):
the arm looks the same at video size and a frame costs a third."""


def mp4_writer(path: str | Path, fps: float) -> Any:
    """An imageio writer of an H.264 mp4 at fps; x264's veryfast preset encodes these
    frames at ~60% of the default preset's CPU time into files of the same size."""
    import imageio.v2 as imageio

    return imageio.get_writer(
        str(path),
        fps=fps,
        codec="libx264",
        quality=7,
        macro_block_size=8,
        ffmpeg_log_level="error",
        output_params=["-preset", "veryfast"],
    )


QUEUE_STATES = 256
"""States waiting to be rendered before the world waits for the renderer."""

Decorate = Callable[[mujoco.MjvScene, float], None]
"""Adds user geoms to a frame's scene (scene, simulated time in s) before it is drawn."""

Annotate = Callable[[NDArray[np.uint8], CameraInfo, float], None]
"""Draws on a rendered panel in place (image (H, W, 3), its camera, simulated time in s)."""


@dataclass(frozen=True)
class Panel:
    """One camera's panel of a video frame. camera: the camera's name; width: px (the
    frame's height is the video's); decorate: adds geoms to the panel's scene at each
    frame; annotate: draws on the rendered panel (text, after decorate's geoms)."""

    camera: str
    width: int
    decorate: Decorate | None = None
    annotate: Annotate | None = None


_STATE = mujoco.mjtState.mjSTATE_FULLPHYSICS


class VideoWriter:
    """Frames of one or two cameras at fps (frames per simulated second), written to
    path (mp4, H.264) as they come. Call close() to finish the file.

    views: each panel with its camera, left to right (the frame is their widths wide and
    height px high). samples: multisampling of the video's renderer (0: none; the
    scene's cameras use 4, which on a software renderer doubles the cost of a frame with
    the robot in it). mesh_detail: share (0..1] of the robot's mesh triangles drawn (1:
    its full meshes). The video is for people: perception never sees these frames.
    deferred: keep the states (a few kB each) and render nothing until close(); discard()
    drops them unrendered (a video wanted only if the episode fails costs nothing when
    it succeeds)."""

    def __init__(
        self,
        built: BuiltScene,
        path: str | Path,
        views: Sequence[tuple[CameraSpec, Panel]],
        *,
        fps: float,
        height: int,
        samples: int = 0,
        mesh_detail: float = MESH_DETAIL,
        deferred: bool = False,
    ) -> None:
        if not fps > 0:
            raise ValueError(f"video fps must be > 0, got {fps}")
        m = built.model
        if not 1 <= len(views) <= 2:
            raise ValueError(f"a video has one or two panels, got {len(views)}")
        for _cam, panel in views:
            if not 0 < panel.width <= m.vis.global_.offwidth or height > m.vis.global_.offheight:
                raise ValueError(
                    f"video panel {panel.camera!r} of {panel.width}x{height} px exceeds the "
                    f"offscreen buffer {m.vis.global_.offwidth}x{m.vis.global_.offheight}"
                )
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.fps = fps
        self.frames = 0
        self._model = m
        self._views = tuple(views)
        self._height = height
        if not 0 <= samples <= 16:
            raise ValueError(f"video samples must be in 0..16, got {samples}")
        self._samples = samples
        if not 0.0 < mesh_detail <= 1.0:
            raise ValueError(f"video mesh_detail must be in (0, 1], got {mesh_detail}")
        self._mesh_detail = mesh_detail
        self._queue: queue.Queue[tuple[float, NDArray[np.float64], int] | None] = queue.Queue(
            QUEUE_STATES
        )
        self._error: BaseException | None = None
        self._held: list[tuple[float, NDArray[np.float64], int]] | None = [] if deferred else None
        self._thread = threading.Thread(target=self._run, name="trajgen-video", daemon=True)
        if not deferred:
            self._thread.start()

    @property
    def period(self) -> float:
        """s of simulated time between frames."""
        return 1.0 / self.fps

    def capture(self, d: mujoco.MjData, repeat: int = 1) -> None:
        """Queue the current state as the next frame (waits if QUEUE_STATES are pending).
        repeat: frames showing it, a still (rendered once, overlays as at d.time)."""
        if self._error is not None:
            raise RuntimeError(f"the video renderer failed: {self._error}") from self._error
        if repeat < 1:
            raise ValueError(f"repeat must be >= 1 frame, got {repeat}")
        state = np.empty(mujoco.mj_stateSize(self._model, _STATE))
        mujoco.mj_getState(self._model, d, state, _STATE)
        if self._held is not None:
            self._held.append((float(d.time), state, repeat))
        else:
            self._queue.put((float(d.time), state, repeat))

    def discard(self) -> None:
        """Drop the video: nothing more is rendered and no file is left."""
        self._held = []
        if self._thread.is_alive():
            self._queue.put(None)
            self._thread.join()
        self.frames = 0
        self.path.unlink(missing_ok=True)

    def close(self) -> Path | None:
        """Render what is queued (or held), finish the file; the path, or None when no
        frame came."""
        if self._held:
            self._thread.start()
            for item in self._held:
                self._queue.put(item)
            self._held = []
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
        ctx: RenderContext | None = None
        leave_signals_to_main()
        try:
            m = self._model
            upload = decimated(m, (ROBOT_GROUP,), self._mesh_detail)
            upload.vis.quality.offsamples = self._samples
            # the buffer as large as one panel, not as the model allows
            upload.vis.global_.offwidth = max(panel.width for _cam, panel in self._views)
            upload.vis.global_.offheight = self._height
            ctx = RenderContext(m, upload)  # one GL context for both panels
            del upload  # the context has its meshes; it draws states of the world's model
            return_free_memory()
            d = mujoco.MjData(m)
            height = self._height
            views = [(cam, p.width, p.decorate, p.annotate) for cam, p in self._views]
            options = []
            for cam, _w, _dec, _ann in views:
                opt = mujoco.MjvOption()
                opt.geomgroup[ROBOT_GROUP] = 1 if cam.show_robot else 0
                opt.geomgroup[HIDDEN_GROUP] = 0
                options.append((m.camera(cam.name).id, opt))
            while (item := self._queue.get()) is not None:
                t, state, repeat = item
                mujoco.mj_setState(m, d, state, _STATE)
                mujoco.mj_forward(m, d)
                panels = []
                for (cam, w, decorate, annotate), (cid, opt) in zip(views, options, strict=True):
                    ctx.update(d, cid, opt)
                    if decorate is not None:
                        decorate(ctx.scene, t)
                    panel = ctx.rgb(w, height)
                    if annotate is not None:
                        annotate(panel, camera_info(m, d, cam, w, height), t)
                    panels.append(panel)
                image = panels[0] if len(panels) == 1 else np.concatenate(panels, axis=1)
                if writer is None:
                    writer = mp4_writer(self.path, self.fps)
                for _ in range(repeat):
                    writer.append_data(image)
                self.frames += repeat
        except BaseException as exc:  # reported to the stepping thread by capture/close
            self._error = exc
            while self._queue.get() is not None:  # unblock a waiting capture
                pass
        finally:
            if writer is not None:
                writer.close()
            if ctx is not None:
                ctx.close()
