"""Images in a message: PNG bytes with their size, and what each backend accepts.

An image travels as PNG bytes (lossless, so the same render always gives the same
hash and the response cache stays exact). Each backend states whether it takes
images and its provider's limits (read from trajgen.llm.providers); an image above a
limit is downscaled, with a note, before it is sent or recorded.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from typing import Literal

import cv2
import numpy as np
from numpy.typing import NDArray

__all__ = [
    "DETAILS",
    "Detail",
    "ImageLimit",
    "ImagePart",
    "ImageSupport",
    "encode_png",
    "fit_image",
    "image_support",
]

Detail = Literal["low", "high", "auto"]
DETAILS: tuple[Detail, ...] = ("low", "high", "auto")
"""OpenAI's image detail levels (sent as image_url.detail; other APIs ignore it)."""


@dataclass(frozen=True)
class ImagePart:
    """One image of a message.

    png: the PNG file's bytes. width, height: px. label: what it shows, for records and
    for the text beside it ("top camera at t=0.00 s"). detail: OpenAI's detail level.
    note: why it differs from what was rendered (e.g. downscaled to a provider's
    limit), or None.
    """

    png: bytes
    width: int
    height: int
    label: str
    detail: Detail = "auto"
    note: str | None = None

    media_type = "image/png"

    @property
    def sha256(self) -> str:
        """Hex SHA-256 of the PNG bytes (part of the response-cache key)."""
        return hashlib.sha256(self.png).hexdigest()


@dataclass(frozen=True)
class ImageLimit:
    """A provider's limits on one image: max_side_px (the longer side, px; larger ones
    are resized by the provider anyway) and max_bytes (of the encoded file)."""

    max_side_px: int
    max_bytes: int


@dataclass(frozen=True)
class ImageSupport:
    """Whether a backend takes images. accepts: "yes" (sends them), "ignored" (a
    scripted stand-in that reads only the text), "no" (refused before an episode).
    limit: the provider's limit (None = none known). reason: for "no", why and what
    would work."""

    accepts: Literal["yes", "ignored", "no"]
    limit: ImageLimit | None = None
    reason: str = ""


def image_support(llm: object) -> ImageSupport:
    """What llm does with images: its `image_support` attribute, or "no" for a backend
    that declares nothing."""
    support = getattr(llm, "image_support", None)
    if isinstance(support, ImageSupport):
        return support
    name = getattr(llm, "name", type(llm).__name__)
    return ImageSupport("no", reason=f"the backend {name} declares no image input")


def encode_png(rgb: NDArray[np.uint8], label: str, detail: Detail = "auto") -> ImagePart:
    """An (H, W, 3) uint8 RGB array as a PNG ImagePart."""
    if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.dtype != np.uint8:
        raise ValueError(f"an image must be (H, W, 3) uint8 RGB; got {rgb.shape} {rgb.dtype}")
    ok, buf = cv2.imencode(".png", cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))
    if not ok:
        raise ValueError(f"could not encode image {label!r} as PNG")
    h, w = rgb.shape[:2]
    return ImagePart(bytes(buf.tobytes()), w, h, label, detail)


def _decode(image: ImagePart) -> NDArray[np.uint8]:
    arr = cv2.imdecode(np.frombuffer(image.png, dtype=np.uint8), cv2.IMREAD_COLOR)
    if arr is None:
        raise ValueError(f"image {image.label!r} is not a readable PNG")
    return np.ascontiguousarray(cv2.cvtColor(arr, cv2.COLOR_BGR2RGB), dtype=np.uint8)


def fit_image(image: ImagePart, limit: ImageLimit | None) -> ImagePart:
    """image, downscaled (aspect kept, area interpolation) until it is within limit; the
    result's note says from what size and why. Unchanged when it already fits."""
    if limit is None:
        return image
    if max(image.width, image.height) <= limit.max_side_px and len(image.png) <= limit.max_bytes:
        return image
    rgb = _decode(image)
    scale = min(1.0, limit.max_side_px / max(image.width, image.height))
    out = image
    while True:
        w = max(1, int(image.width * scale))
        h = max(1, int(image.height * scale))
        small = cv2.resize(rgb, (w, h), interpolation=cv2.INTER_AREA)
        out = encode_png(np.asarray(small, dtype=np.uint8), image.label, image.detail)
        if len(out.png) <= limit.max_bytes or w == 1 or h == 1:
            break
        scale *= 0.8
    note = (
        f"downscaled from {image.width}x{image.height} px ({len(image.png)} bytes) to "
        f"{w}x{h} px ({len(out.png)} bytes) to fit the provider's limit of "
        f"{limit.max_side_px} px per side and {limit.max_bytes} bytes per image"
    )
    return ImagePart(out.png, w, h, image.label, image.detail, note)


OPENAI_LIMIT = ImageLimit(max_side_px=2048, max_bytes=20 * 1024 * 1024)
"""OpenAI's chat API: 20 MB per image; a longer side above 2048 px is resized by the API."""
ANTHROPIC_LIMIT = ImageLimit(max_side_px=1568, max_bytes=5 * 1024 * 1024)
"""Anthropic's messages API: 5 MB per image; a longer side above 1568 px is resized."""

TEXT_ONLY_MODELS: tuple[str, ...] = (
    "gpt-3.5", "gpt-4-0314", "gpt-4-0613", "gpt-4-32k", "o1-mini", "o3-mini", "davinci",
    "babbage", "deepseek-r1", "deepseek-chat", "deepseek-coder", "codellama", "llama2",
    "llama3:", "llama3.1", "llama3.3", "mistral:", "mixtral", "phi3", "qwen2.5-coder",
)  # fmt: skip
"""Model-name prefixes of known text-only chat models (refused with vision on)."""
VISION_MARKERS: tuple[str, ...] = (
    "vision", "-vl", "vl-", "llava", "pixtral", "gemma3", "minicpm-v", "moondream",
    "qwen2.5vl", "llama4", "internvl", "molmo", "smolvlm",
)  # fmt: skip
"""Parts of a local model's name that mark it as taking images."""
