"""Stand-ins for learned segmenters that see only what a real camera gives (RGB and depth,
never the simulator's ids), for tests on recorded frames; and a fake of SAM 2's video
predictor (the third-party model's API shape)."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

from trajgen.perception import Camera, Detection, parse_query
from trajgen.perception.segment import name_instances, order_left_to_right
from trajgen.sim.types import Frame

HUES = {"red": ((0, 8), (172, 180)), "yellow": ((18, 35),), "green": ((50, 85),)}
"""OpenCV hue ranges (0-180) of the colour words."""


@dataclass(frozen=True)
class ColourModel:
    """A MaskModel (RGB only): `text` names a kind (words: kind -> colour word); each
    connected blob of that strongly saturated colour is one instance (score 0.9)."""

    words: dict[str, str] = field(default_factory=dict)
    min_saturation: int = 130
    min_area: int = 6

    def predict(self, rgb: np.ndarray, text: str) -> list[tuple[np.ndarray, float]]:
        if text not in self.words:
            return []
        hsv = cv2.cvtColor(np.ascontiguousarray(rgb), cv2.COLOR_RGB2HSV)
        hue, sat, val = hsv[..., 0], hsv[..., 1], hsv[..., 2]
        inside = np.zeros(hue.shape, bool)
        for lo, hi in HUES[self.words[text]]:
            inside |= (hue >= lo) & (hue <= hi)
        blob = (inside & (sat >= self.min_saturation) & (val >= 20)).astype(np.uint8)
        n, labels, stats, _ = cv2.connectedComponentsWithStats(blob, connectivity=8)
        return [
            (labels == k, 0.9) for k in range(1, n) if stats[k, cv2.CC_STAT_AREA] >= self.min_area
        ]


@dataclass(frozen=True)
class DepthBlobSegmenter:
    """A Segmenter from depth alone: every connected region standing more than min_height
    m above the table (z = 0) is one object. It cannot tell kinds apart, so any query
    returns every object, left to right."""

    min_height: float = 0.005
    min_pixels: int = 20

    def segment(self, frame: Frame, query: str) -> list[Detection]:
        assert frame.depth is not None
        z = Camera.from_info(frame.camera).deproject(frame.depth)[..., 2]
        above = (np.nan_to_num(z, nan=-1.0) > self.min_height).astype(np.uint8)
        n, labels, stats, _ = cv2.connectedComponentsWithStats(above, connectivity=8)
        masks = [labels == k for k in range(1, n) if stats[k, cv2.CC_STAT_AREA] >= self.min_pixels]
        order = order_left_to_right(frame, masks)
        names = name_instances(parse_query(query).display, len(masks))
        return [Detection(name=names[j], mask=masks[i]) for j, i in enumerate(order)]


class FakeTensor:
    """What a torch tensor offers the adapter: .cpu() and .numpy()."""

    def __init__(self, array: np.ndarray) -> None:
        self.array = array

    def cpu(self) -> FakeTensor:
        return self

    def numpy(self) -> np.ndarray:
        return self.array


@dataclass
class FakeSam2Predictor:
    """SAM 2's video predictor API shape (init_state / add_new_mask / propagate_in_video),
    answering with the given masks per frame (e.g. the simulator's ground truth):
    masks[frame][obj_id] (H, W) bool. It checks what the adapter hands it: a directory of
    JPEG frames named 00000.jpg, ... of the right size, and initial masks on frame 0."""

    masks: list[dict[int, np.ndarray]]
    added: dict[int, np.ndarray] = field(default_factory=dict)
    frame_files: list[str] = field(default_factory=list)

    def init_state(self, video_path: str) -> dict[str, object]:
        files = sorted(p.name for p in Path(video_path).iterdir())
        assert files == [f"{i:05d}.jpg" for i in range(len(self.masks))], files
        img = cv2.imread(str(Path(video_path) / files[0]))
        h, w = next(iter(self.masks[0].values())).shape
        assert img is not None and img.shape == (h, w, 3)
        self.frame_files = files
        return {"video_path": video_path}

    def add_new_mask(
        self, inference_state: dict[str, object], frame_idx: int, obj_id: int, mask: np.ndarray
    ) -> tuple[int, list[int], FakeTensor]:
        assert frame_idx == 0 and mask.dtype == bool
        self.added[obj_id] = mask
        ids = sorted(self.added)
        return frame_idx, ids, FakeTensor(self._logits(0, ids))

    def propagate_in_video(
        self, inference_state: dict[str, object]
    ) -> Iterator[tuple[int, list[int], FakeTensor]]:
        ids = sorted(self.added)
        for i in range(len(self.masks)):
            yield i, ids, FakeTensor(self._logits(i, ids))

    def _logits(self, i: int, ids: list[int]) -> np.ndarray:
        h, w = next(iter(self.masks[0].values())).shape
        out = np.full((len(ids), 1, h, w), -8.0, np.float32)
        for j, obj in enumerate(ids):
            m = self.masks[i].get(obj)
            if m is not None:
                out[j, 0][m] = 8.0
        return out
