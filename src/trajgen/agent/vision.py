"""Camera images for the model: which images a vision setting sends, drawn and sized.

The environment renders (VisionSource); this module draws detected boxes and time
stamps, sizes images for a provider, turns them into record entries and checks, before
an episode starts, that the backends can take the images the settings promise.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import Protocol

import cv2
import numpy as np
from numpy.typing import NDArray

from trajgen.agent.config import EpisodeConfig
from trajgen.agent.record import ImageRecord, MessageRecord
from trajgen.llm import LLM, ImageLimit, ImagePart, LLMConfigError, Message, fit_image
from trajgen.llm.images import Detail, encode_png, image_support

__all__ = [
    "VisionSource",
    "check_image_support",
    "draw_boxes",
    "fit_for",
    "image_file",
    "image_record",
    "resized",
    "rgb_image",
    "stamp",
    "to_message",
]

_BOX_COLOURS: tuple[tuple[int, int, int], ...] = (
    (255, 64, 64), (64, 160, 255), (64, 200, 64), (255, 200, 0), (200, 64, 255), (0, 220, 220),
)  # fmt: skip
"""RGB colours of drawn boxes, in detection order."""


class VisionSource(Protocol):
    """What an environment renders for the model (px sizes: the longer side)."""

    def start_images(self, size: int, front: bool, detail: Detail) -> list[ImagePart]:
        """The top-down RGB image now (and the front view when front), at size px."""
        ...

    def take_detection_images(self) -> list[ImagePart]:
        """The images of the detect_object calls since the last take (boxes drawn), in
        call order; empty unless the vision setting is every-detect."""
        ...

    def judge_frames(self, n: int, size: int, detail: Detail) -> list[ImagePart]:
        """n time steps over the attempt, each a top-down and a front image, time-stamped."""
        ...


def resized(rgb: NDArray[np.uint8], size: int) -> NDArray[np.uint8]:
    """rgb scaled (aspect kept) so its longer side is size px; unchanged when it is."""
    h, w = rgb.shape[:2]
    if max(h, w) == size:
        return rgb
    scale = size / max(h, w)
    out = cv2.resize(
        rgb,
        (max(1, round(w * scale)), max(1, round(h * scale))),
        interpolation=cv2.INTER_AREA if scale < 1 else cv2.INTER_LINEAR,
    )
    return np.asarray(out, dtype=np.uint8)


def _text(img: NDArray[np.uint8], text: str, org: tuple[int, int], colour: tuple[int, ...]) -> None:
    scale = max(0.35, img.shape[1] / 1200)
    cv2.putText(img, text, org, cv2.FONT_HERSHEY_SIMPLEX, scale, (0, 0, 0), 3, cv2.LINE_AA)
    cv2.putText(img, text, org, cv2.FONT_HERSHEY_SIMPLEX, scale, colour, 1, cv2.LINE_AA)


def draw_boxes(
    rgb: NDArray[np.uint8], boxes: Sequence[tuple[str, NDArray[np.bool_]]]
) -> NDArray[np.uint8]:
    """A copy of rgb with each (name, mask)'s bounding rectangle drawn and labelled."""
    out = np.array(rgb, dtype=np.uint8, copy=True)
    for k, (name, mask) in enumerate(boxes):
        ys, xs = np.nonzero(mask)
        if len(xs) == 0:
            continue
        colour = _BOX_COLOURS[k % len(_BOX_COLOURS)]
        x0, y0, x1, y1 = int(xs.min()), int(ys.min()), int(xs.max()), int(ys.max())
        cv2.rectangle(out, (x0, y0), (x1, y1), colour, 2)
        _text(out, name, (x0, max(12, y0 - 4)), colour)
    return out


def stamp(rgb: NDArray[np.uint8], text: str) -> NDArray[np.uint8]:
    """A copy of rgb with text (e.g. "t=1.20 s") in its top-left corner."""
    out = np.array(rgb, dtype=np.uint8, copy=True)
    _text(out, text, (6, 18), (255, 255, 255))
    return out


def check_image_support(llm: LLM, judge_llm: LLM, config: EpisodeConfig) -> None:
    """LLMConfigError before an episode when a backend cannot take the images the
    settings send (planning images to llm, judge frames to judge_llm)."""
    wanted = []
    if config.vision != "none":
        wanted.append((llm, f"--vision {config.vision}"))
    if config.judge != "tracks":
        wanted.append((judge_llm, f"--judge {config.judge}"))
    for backend, setting in wanted:
        support = image_support(backend)
        if support.accepts == "no":
            raise LLMConfigError(
                f"{setting} sends camera images, but {backend.name} takes none: "
                f"{support.reason}. Valid without images: --vision none and --judge tracks."
            )


def fit_for(llm: LLM, images: Iterable[ImagePart]) -> list[ImagePart]:
    """images, each downscaled to llm's provider limit where it exceeds it (with a note)."""
    limit: ImageLimit | None = image_support(llm).limit
    return [fit_image(i, limit) for i in images]


def image_file(image: ImagePart) -> str:
    """The file name an image is kept under beside the record (its hash, so the same
    image is stored once)."""
    return f"{image.sha256[:20]}.png"


def image_record(image: ImagePart) -> ImageRecord:
    """The record's entry for image (the bytes go to image_file(image))."""
    return ImageRecord(
        file=image_file(image),
        label=image.label,
        width=image.width,
        height=image.height,
        bytes=len(image.png),
        sha256=image.sha256,
        detail=image.detail,
        note=image.note,
    )


def to_message(record: MessageRecord, pool: Mapping[str, ImagePart]) -> Message:
    """The message as sent: the record's text with its images from pool (by sha256)."""
    return Message(record.role, record.content, tuple(pool[i.sha256] for i in record.images))


def rgb_image(rgb: NDArray[np.uint8], size: int, label: str, detail: Detail) -> ImagePart:
    """rgb scaled to size px (longer side) as a PNG image part."""
    return encode_png(resized(rgb, size), label, detail)
