"""The images a simulated world sends the model (agent.vision.VisionSource): the start
of each attempt from the top (and front) camera, the frame each detect_object measured
in with its masks drawn (vision "every-detect"), and time-stamped frames for a judge
that sees frames."""

from __future__ import annotations

import numpy as np

from trajgen.agent.config import EpisodeConfig
from trajgen.agent.vision import draw_boxes, resized, rgb_image, stamp
from trajgen.llm import Detail, ImagePart
from trajgen.perception import DetectionResult
from trajgen.sim import Frame, World

__all__ = ["DETECTION_SIZE", "ModelImages"]

DETECTION_SIZE = (640, 480)
"""px of the top-down image detect_object segments (and of the start images)."""


class ModelImages:
    """The images of one episode's world for the model; detail: config.vision_detail."""

    def __init__(self, world: World, config: EpisodeConfig, detail: Detail) -> None:
        self.world = world
        self.config = config
        self.detail = detail
        self._seen: list[ImagePart] = []
        self._t0 = world.time

    def begin_attempt(self) -> None:
        """A new attempt: its frames are timed from now; detection images not taken are
        dropped."""
        self._seen = []
        self._t0 = self.world.time

    def detected(self, frame: Frame, query: str, result: DetectionResult) -> None:
        """Keep the frame detect_object(query) measured in, its masks drawn, when
        config.vision is "every-detect"."""
        if self.config.vision != "every-detect" or frame.rgb is None:
            return
        drawn = draw_boxes(
            frame.rgb, [(d.name, d.mask) for d in result.detections if d.mask is not None]
        )
        label = f"top camera, the frame detect_object({query!r}) was measured in"
        self._seen.append(rgb_image(drawn, self.config.vision_size, label, self.detail))

    def start_images(self, size: int, front: bool, detail: Detail) -> list[ImagePart]:
        cameras = ("top", "front") if front else ("top",)
        w, h = DETECTION_SIZE
        out = []
        for camera in cameras:
            frame = self.world.render(camera, width=w, height=h, depth=False, segmentation=False)
            assert frame.rgb is not None
            view = "top-down camera" if camera == "top" else "front camera"
            out.append(rgb_image(frame.rgb, size, f"{view} at the start of the attempt", detail))
        return out

    def take_detection_images(self) -> list[ImagePart]:
        seen, self._seen = self._seen, []
        return seen

    def judge_frames(self, n: int, size: int, detail: Detail) -> list[ImagePart]:
        frames = self.world.recording().frames
        top = [f for f in frames.get("top", ()) if f.rgb is not None]
        front = [f for f in frames.get("front", ()) if f.rgb is not None]
        if not top:
            return []
        picks = sorted({round(i) for i in np.linspace(0, len(top) - 1, min(n, len(top)))})
        out = []
        for i in picks:
            t = top[i].time
            shots = [("top-down camera", top[i])]
            if front:
                shots.append(("front camera", min(front, key=lambda f: abs(f.time - t))))
            for view, frame in shots:
                assert frame.rgb is not None
                rel = frame.time - self._t0
                img = stamp(resized(frame.rgb, size), f"t={rel:.2f} s")
                out.append(rgb_image(img, size, f"{view} at t={rel:.2f} s", detail))
        return out
