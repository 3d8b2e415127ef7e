"""Text from a model or its endpoint, made safe to show and to store, in one place.

Such text is data: a terminal must show it, not obey it, and a file must keep it
exactly. `shown` turns every control character (C0 except newline and tab, DEL,
C1, and so ESC) and every lone surrogate into a visible escape (``\\x1b``,
``\\x9b``, ``\\ud800``); `capped` cuts text to a size with a visible marker that
states what was cut (its size and hash). Both run in one pass over the text.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass

__all__ = [
    "Cut",
    "capped",
    "cut_marker",
    "has_surrogates",
    "json_lossless",
    "shown",
    "without_surrogates",
]


def _escape(code: int) -> str:
    return f"\\x{code:02x}" if code < 0x100 else f"\\u{code:04x}"


_CONTROLS = [*range(0x00, 0x09), *range(0x0B, 0x20), *range(0x7F, 0xA0)]
_SURROGATES = range(0xD800, 0xE000)
_TABLE: dict[int, str] = {c: _escape(c) for c in (*_CONTROLS, *_SURROGATES)}


def shown(text: str) -> str:
    """text as a terminal, a log or a window title may show it: control characters (all
    of C0 but newline and tab, DEL, C1) and lone surrogates as visible escapes
    ("\\x1b[2J" shows as the seven characters ``\\x1b[2J``). Linear in len(text)."""
    return text.translate(_TABLE)


_SURROGATE_ESCAPES: dict[int, str] = {c: _escape(c) for c in _SURROGATES}


def without_surrogates(text: str) -> str:
    """text with each lone surrogate as its visible escape ("\\ud800"), for a channel that
    must be valid UTF-8 (a request to a model's endpoint); other text as it is."""
    return text.translate(_SURROGATE_ESCAPES) if has_surrogates(text) else text


_JSON_SURROGATES: dict[int, str] = {c: f"\\u{c:04x}" for c in _SURROGATES}


def json_lossless(json_text: str) -> str:
    """JSON text (as json.dumps(..., ensure_ascii=False) writes it) with each lone
    surrogate as its JSON escape, so that it can be written as UTF-8 and json.loads
    gives back exactly the same strings. Only for JSON text: a surrogate can only stand
    inside a JSON string, where the escape means the same character."""
    return json_text.translate(_JSON_SURROGATES) if has_surrogates(json_text) else json_text


def has_surrogates(text: str) -> bool:
    """Whether text holds a lone surrogate (which no UTF-8 file or stream can carry)."""
    try:
        text.encode("utf-8")
    except UnicodeEncodeError:
        return True
    return False


@dataclass(frozen=True)
class Cut:
    """What capped removed: chars of it and the sha256 of its UTF-8 bytes (lone
    surrogates as surrogatepass), so a record can prove what was there."""

    chars: int
    sha256: str


def cut_marker(cut: Cut, why: str) -> str:
    """The marker put where text was cut, e.g. "[... 12345 characters cut here (a reply
    is read up to 100000 characters); sha256 of the cut part: ab12...]"."""
    return (
        f"\n[... {cut.chars} characters cut here ({why}); sha256 of the cut part: {cut.sha256}]\n"
    )


def capped(text: str, limit: int, why: str) -> tuple[str, Cut | None]:
    """text cut to at most limit chars (its head, then a marker saying what was cut and
    why, e.g. "a reply is read up to 100000 characters"), and what was cut (None when
    text fits). limit: chars, >= 0."""
    if limit < 0:
        raise ValueError(f"a text cap must be >= 0 characters, got {limit}")
    if len(text) <= limit:
        return text, None
    rest = text[limit:]
    digest = hashlib.sha256(rest.encode("utf-8", "surrogatepass")).hexdigest()
    cut = Cut(chars=len(rest), sha256=digest)
    return text[:limit] + cut_marker(cut, why), cut
