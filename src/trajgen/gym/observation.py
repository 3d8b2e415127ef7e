"""What the policy of a Gymnasium episode sees: the conversation as one text, and the
characters that text and a reply are written in.

The text view is for reading and for text-in, text-out policies: every message is a
line `␞<role>` followed by its content; an image is a line `␞image <n>: <label>, <w>x<h>
px` (n: its index in the observation's images). A character outside CHARSET (control
characters but newline and tab, and scripts outside the ranges below) is written as a
visible escape (\\xNN, \\uNNNN, \\UNNNNNNNN), and `␞` inside a message is escaped too, so
no message can forge a role line. The conversation itself, exact, is info["messages"].
"""

from __future__ import annotations

import re
from collections.abc import Sequence

import cv2
import numpy as np
from numpy.typing import NDArray

from trajgen.llm import ImagePart, Message

__all__ = [
    "CHARSET",
    "OBSERVATION_CHARSET",
    "OBSERVATION_MAX_CHARS",
    "ROLE_MARK",
    "conversation_text",
    "escaped",
    "image_array",
]

ROLE_MARK = "\u241e"
"""Starts each role and image line of the text view (SYMBOL FOR RECORD SEPARATOR); never
part of a message as shown (escaped there)."""

_RANGES: tuple[tuple[int, int], ...] = (
    (0x20, 0x7E),  # printable ASCII
    (0xA0, 0x17F),  # Latin-1 supplement, Latin extended-A
    (0x370, 0x3FF),  # Greek (theta, pi, ...)
    (0x2010, 0x205E),  # dashes, quotes, bullets, ellipsis, primes
    (0x2070, 0x209F),  # superscripts and subscripts
    (0x20AC, 0x20AC),  # euro sign
    (0x2190, 0x21FF),  # arrows
    (0x2200, 0x22FF),  # mathematical operators
    (0x2500, 0x257F),  # box drawing
    (0x25A0, 0x25FF),  # geometric shapes
    (0x2713, 0x2718),  # check and cross marks
)
CHARSET: frozenset[str] = frozenset(
    "\n\t" + "".join(chr(c) for lo, hi in _RANGES for c in range(lo, hi + 1))
)
"""The characters of a reply (the action space's charset): newline, tab, printable ASCII
and the common Latin, Greek, punctuation, arrow, mathematical and box-drawing ranges
(1,100 characters). A reply with others is still run as it is (stored losslessly); only
its text view escapes them."""

OBSERVATION_CHARSET: frozenset[str] = CHARSET | {ROLE_MARK}
"""The characters of the text view: CHARSET and ROLE_MARK."""

OBSERVATION_MAX_CHARS = 16_000_000
"""The longest text view, in characters (twice a record file's cap); a longer one keeps
its beginning and its end, with a marker in the middle saying how much was left out."""

_OUTSIDE = re.compile("[^\n\t" + "".join(f"\\u{lo:04x}-\\u{hi:04x}" for lo, hi in _RANGES) + "]")


def _escape(match: re.Match[str]) -> str:
    code = ord(match.group())
    if code < 0x100:
        return f"\\x{code:02x}"
    return f"\\u{code:04x}" if code < 0x10000 else f"\\U{code:08x}"


def escaped(text: str) -> str:
    """text with every character outside CHARSET (ROLE_MARK too) as a visible escape
    ("\\x1b", "\\u4e2d", "\\U0001f600"). Linear in len(text)."""
    return _OUTSIDE.sub(_escape, text)


def _fitted(text: str, limit: int) -> str:
    if len(text) <= limit:
        return text
    marker = f"\n[... {{}} characters of the conversation left out here (the view holds {limit})]\n"
    room = limit - len(marker) - 12
    head, tail = room // 4, room - room // 4
    cut = len(text) - head - tail
    return text[:head] + marker.format(cut) + text[len(text) - tail :]


def conversation_text(
    messages: Sequence[Message], limit: int = OBSERVATION_MAX_CHARS
) -> tuple[str, list[ImagePart]]:
    """The text view of messages (see the module's docstring) and their images in the
    order the view numbers them. limit: chars of the view at most."""
    lines: list[str] = []
    images: list[ImagePart] = []
    for m in messages:
        lines.append(f"{ROLE_MARK}{m.role}\n{escaped(m.content)}")
        for image in m.images:
            label = escaped(image.label)
            lines.append(
                f"{ROLE_MARK}image {len(images)}: {label}, {image.width}x{image.height} px"
            )
            images.append(image)
    return _fitted("\n".join(lines), limit), images


def image_array(image: ImagePart, side: int) -> NDArray[np.uint8]:
    """image as a (side, side, 3) uint8 RGB array: its pixels at the top left, the rest
    black (its own size is on its line of the text view). ValueError when it is larger."""
    bgr = cv2.imdecode(np.frombuffer(image.png, dtype=np.uint8), cv2.IMREAD_COLOR)
    if bgr is None:
        raise ValueError(f"image {image.label!r} is not a PNG that can be read")
    h, w = bgr.shape[:2]
    if h > side or w > side:
        raise ValueError(
            f"image {image.label!r} is {w}x{h} px, larger than the observation's {side} px"
        )
    out = np.zeros((side, side, 3), dtype=np.uint8)
    out[:h, :w] = cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)
    return out
