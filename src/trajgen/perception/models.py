"""Learned open-vocabulary segmenters for real cameras (optional extra).

ModelSegmenter turns any text-prompted mask model into a Segmenter: it keeps
masks above a score, drops specks and duplicates, orders instances left to
right and names them as SimSegmenter does. Loaders build mask models from
weights in a local directory the user gives; the hub is never contacted
(HF_HUB_OFFLINE=1 and local_files_only=True):

- load_grounded_sam(detector_dir, sam_dir): GroundingDINO boxes prompting SAM
  (or SAM 2) masks, through `transformers`.
- load_owlv2(detector_dir, sam_dir=None): OWLv2 boxes, with SAM masks when
  sam_dir is given, else the boxes filled as masks.
- LangSamModel(model): wraps a user-built `lang_sam.LangSAM`.

Install with `pip install trajgen[segmenters]` (torch, transformers). The
loaders' library calls cannot run in the offline test suite (no weights); the
adapter logic is tested with a fake model.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from trajgen.perception.labels import parse_query
from trajgen.perception.segment import (
    Detection,
    SegmentationError,
    name_instances,
    order_left_to_right,
)
from trajgen.sim.types import Frame

__all__ = [
    "BoxMasks",
    "DetectorThenSam",
    "LangSamModel",
    "MaskModel",
    "ModelSegmenter",
    "load_grounded_sam",
    "load_owlv2",
]

_EXTRA_HINT = "install the optional extra: pip install 'trajgen[segmenters]'"


class MaskModel(Protocol):
    """A text-prompted instance segmenter."""

    def predict(self, rgb: NDArray[np.uint8], text: str) -> list[tuple[NDArray[np.bool_], float]]:
        """(mask (H, W) bool, score in [0, 1]) per instance found for `text`."""
        ...


def _iou(a: NDArray[np.bool_], b: NDArray[np.bool_]) -> float:
    union = int(np.count_nonzero(a | b))
    return int(np.count_nonzero(a & b)) / union if union else 0.0


@dataclass(frozen=True)
class ModelSegmenter:
    """A MaskModel as a Segmenter.

    score_threshold: masks scoring below are dropped. min_pixels: smaller
    masks are dropped. duplicate_iou: a mask overlapping a better-scoring kept
    one by more than this IoU is the same instance found twice.
    """

    model: MaskModel
    score_threshold: float = 0.3
    min_pixels: int = 20
    duplicate_iou: float = 0.7

    def segment(self, frame: Frame, query: str) -> list[Detection]:
        """Every instance the model finds for `query`, left to right."""
        if frame.rgb is None:
            raise SegmentationError("a learned segmenter needs a frame rendered with rgb")
        parsed = parse_query(query)
        prompt = parsed.display
        shape = frame.rgb.shape[:2]
        candidates = []
        for mask, score in self.model.predict(frame.rgb, prompt):
            m = np.asarray(mask, dtype=bool)
            if m.shape != shape:
                raise SegmentationError(f"the model returned a {m.shape} mask for a {shape} image")
            if score >= self.score_threshold and int(np.count_nonzero(m)) >= self.min_pixels:
                candidates.append((float(score), m))
        candidates.sort(key=lambda c: -c[0])
        kept: list[tuple[float, NDArray[np.bool_]]] = []
        for score, m in candidates:
            if all(_iou(m, k) <= self.duplicate_iou for _, k in kept):
                kept.append((score, m))
        order = order_left_to_right(frame, [k[1] for k in kept])
        names = name_instances(prompt, len(kept))
        return [
            Detection(name=names[j], mask=kept[i][1], score=kept[i][0], part=parsed.part)
            for j, i in enumerate(order)
        ]


class BoxDetector(Protocol):
    """Text-prompted boxes: (x0, y0, x1, y1) px and a score per instance."""

    def boxes(
        self, rgb: NDArray[np.uint8], text: str
    ) -> list[tuple[tuple[float, float, float, float], float]]: ...


class BoxPrompter(Protocol):
    """Masks (H, W) bool for box prompts (SAM-like)."""

    def masks(
        self, rgb: NDArray[np.uint8], boxes: Sequence[tuple[float, float, float, float]]
    ) -> list[NDArray[np.bool_]]: ...


@dataclass(frozen=True)
class DetectorThenSam:
    """Boxes from a detector, masks from a box-prompted segmenter."""

    detector: BoxDetector
    sam: BoxPrompter

    def predict(self, rgb: NDArray[np.uint8], text: str) -> list[tuple[NDArray[np.bool_], float]]:
        """Masks for the detector's boxes, with the boxes' scores."""
        found = self.detector.boxes(rgb, text)
        if not found:
            return []
        masks = self.sam.masks(rgb, [b for b, _ in found])
        return [(m, s) for m, (_, s) in zip(masks, found, strict=True)]


@dataclass(frozen=True)
class BoxMasks:
    """A box detector alone: each box filled as the mask (coarser boxes)."""

    detector: BoxDetector

    def predict(self, rgb: NDArray[np.uint8], text: str) -> list[tuple[NDArray[np.bool_], float]]:
        """Filled boxes, clipped to the image."""
        h, w = rgb.shape[:2]
        out = []
        for (x0, y0, x1, y1), score in self.detector.boxes(rgb, text):
            m = np.zeros((h, w), dtype=bool)
            c0, r0 = max(0, int(np.ceil(x0))), max(0, int(np.ceil(y0)))
            c1, r1 = min(w, int(np.floor(x1)) + 1), min(h, int(np.floor(y1)) + 1)
            m[r0:r1, c0:c1] = True
            out.append((m, score))
        return out


@dataclass(frozen=True)
class LangSamModel:
    """A `lang_sam.LangSAM` instance (built by the user from local weights)."""

    model: Any
    box_threshold: float = 0.3
    text_threshold: float = 0.25

    def predict(self, rgb: NDArray[np.uint8], text: str) -> list[tuple[NDArray[np.bool_], float]]:
        """LangSAM's masks and scores for one image."""
        from PIL import Image

        [res] = self.model.predict(
            [Image.fromarray(rgb)], [text], self.box_threshold, self.text_threshold
        )
        masks = np.asarray(res.get("masks", []))
        scores = np.asarray(res.get("scores", []), dtype=np.float64).ravel()
        return [(masks[i] > 0.5, float(scores[i])) for i in range(len(scores))]


def _local_dir(path: str | os.PathLike[str], what: str) -> str:
    p = Path(path).expanduser()
    if not p.is_dir():
        raise FileNotFoundError(
            f"{what} weights directory {str(p)!r} does not exist; give a local directory "
            "holding the model's config and weights (saved with save_pretrained)"
        )
    return str(p)


def _transformers() -> Any:
    os.environ["HF_HUB_OFFLINE"] = "1"
    try:
        import torch  # type: ignore[import-not-found]
        import transformers  # type: ignore[import-not-found]
    except ImportError as exc:
        raise ImportError(f"learned segmenters need torch and transformers: {_EXTRA_HINT}") from exc
    return transformers, torch


def _scored_boxes(res: Any) -> list[tuple[tuple[float, float, float, float], float]]:
    """A transformers post-processing result as (x0, y0, x1, y1) px boxes with scores."""
    return [
        (tuple(float(v) for v in b), float(s))  # type: ignore[misc]
        for b, s in zip(res["boxes"].tolist(), res["scores"].tolist(), strict=True)
    ]


@dataclass(frozen=True)
class _HFGroundingDino:
    processor: Any
    model: Any
    torch: Any
    threshold: float = 0.3
    text_threshold: float = 0.25

    def boxes(
        self, rgb: NDArray[np.uint8], text: str
    ) -> list[tuple[tuple[float, float, float, float], float]]:
        inputs = self.processor(images=rgb, text=text.lower() + ".", return_tensors="pt")
        with self.torch.no_grad():
            outputs = self.model(**inputs)
        [res] = self.processor.post_process_grounded_object_detection(
            outputs,
            inputs.input_ids,
            threshold=self.threshold,
            text_threshold=self.text_threshold,
            target_sizes=[rgb.shape[:2]],
        )
        return _scored_boxes(res)


@dataclass(frozen=True)
class _HFOwlv2:
    processor: Any
    model: Any
    torch: Any
    threshold: float = 0.2

    def boxes(
        self, rgb: NDArray[np.uint8], text: str
    ) -> list[tuple[tuple[float, float, float, float], float]]:
        inputs = self.processor(text=[[text]], images=rgb, return_tensors="pt")
        with self.torch.no_grad():
            outputs = self.model(**inputs)
        side = max(rgb.shape[:2])  # OWLv2 pads to a square: boxes are in the padded frame
        [res] = self.processor.post_process_object_detection(
            outputs, threshold=self.threshold, target_sizes=[(side, side)]
        )
        return _scored_boxes(res)


@dataclass(frozen=True)
class _HFSam:
    processor: Any
    model: Any
    torch: Any

    def masks(
        self, rgb: NDArray[np.uint8], boxes: Sequence[tuple[float, float, float, float]]
    ) -> list[NDArray[np.bool_]]:
        inputs = self.processor(
            images=rgb, input_boxes=[[list(b) for b in boxes]], return_tensors="pt"
        )
        with self.torch.no_grad():
            outputs = self.model(**inputs, multimask_output=False)
        post = getattr(self.processor, "post_process_masks", None) or (
            self.processor.image_processor.post_process_masks
        )
        extra = [inputs["reshaped_input_sizes"]] if "reshaped_input_sizes" in inputs else []
        [masks] = post(outputs.pred_masks, inputs["original_sizes"], *extra)
        arr = np.asarray(masks.cpu().numpy() if hasattr(masks, "cpu") else masks)
        return [arr[i].reshape(-1, *rgb.shape[:2])[0] > 0.5 for i in range(len(boxes))]


def _sam(sam_dir: str | os.PathLike[str], transformers: Any, torch: Any) -> _HFSam:
    path = _local_dir(sam_dir, "SAM")
    return _HFSam(
        processor=transformers.AutoProcessor.from_pretrained(path, local_files_only=True),
        model=transformers.AutoModel.from_pretrained(path, local_files_only=True).eval(),
        torch=torch,
    )


def load_grounded_sam(
    detector_dir: str | os.PathLike[str], sam_dir: str | os.PathLike[str]
) -> DetectorThenSam:
    """GroundingDINO + SAM/SAM 2 from two local `save_pretrained` directories."""
    det_path = _local_dir(detector_dir, "GroundingDINO")
    transformers, torch = _transformers()
    detector = _HFGroundingDino(
        processor=transformers.AutoProcessor.from_pretrained(det_path, local_files_only=True),
        model=transformers.AutoModelForZeroShotObjectDetection.from_pretrained(
            det_path, local_files_only=True
        ).eval(),
        torch=torch,
    )
    return DetectorThenSam(detector, _sam(sam_dir, transformers, torch))


def load_owlv2(
    detector_dir: str | os.PathLike[str], sam_dir: str | os.PathLike[str] | None = None
) -> DetectorThenSam | BoxMasks:
    """OWLv2 from a local directory; masks from SAM when sam_dir is given."""
    det_path = _local_dir(detector_dir, "OWLv2")
    transformers, torch = _transformers()
    detector = _HFOwlv2(
        processor=transformers.Owlv2Processor.from_pretrained(det_path, local_files_only=True),
        model=transformers.Owlv2ForObjectDetection.from_pretrained(
            det_path, local_files_only=True
        ).eval(),
        torch=torch,
    )
    if sam_dir is None:
        return BoxMasks(detector)
    return DetectorThenSam(detector, _sam(sam_dir, transformers, torch))
