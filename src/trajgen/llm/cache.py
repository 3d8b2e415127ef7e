"""The response cache: recorded replies on disk, one small JSON file per request.

A request is identified by the SHA-256 of a canonical JSON of (provider, model,
messages with the SHA-256 of each of their images, generation parameters); API keys
and base URLs are never part of it, so a recording can be committed and replayed
anywhere. Layout: ``<root>/<provider>/<model>/<key>.json`` (model sanitised for file names).
An entry keeps the reply, its usage and only the last message of the request (the
whole conversation is in the episode record), so files stay small and diff well.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Literal, get_args

from trajgen.llm.errors import LLMConfigError
from trajgen.llm.types import Completion, GenerationParams, Message, Usage
from trajgen.text import json_lossless, without_surrogates

__all__ = [
    "CACHE_MODES",
    "CacheEntry",
    "CacheMode",
    "ResponseCache",
    "as_cache_mode",
    "request_key",
]

CacheMode = Literal["record", "replay", "off"]
CACHE_MODES: tuple[CacheMode, ...] = get_args(CacheMode)


def as_cache_mode(value: str) -> CacheMode:
    """value as a CacheMode; LLMConfigError naming the valid modes otherwise."""
    for mode in CACHE_MODES:
        if value == mode:
            return mode
    raise LLMConfigError(f"unknown cache mode {value!r}; valid modes: {', '.join(CACHE_MODES)}")


_FORMAT = 1
_UNSAFE = re.compile(r"[^A-Za-z0-9._-]+")


def request_key(
    provider: str, model: str, messages: Sequence[Message], params: GenerationParams
) -> str:
    """Hex SHA-256 identifying a request (never includes credentials or URLs)."""
    payload = {
        "format": _FORMAT,
        "provider": provider,
        "model": model,
        "messages": [_message_key(m) for m in messages],
        "params": params.as_dict(),
    }
    blob = json.dumps(payload, sort_keys=True, ensure_ascii=False, separators=(",", ":"))
    return hashlib.sha256(without_surrogates(blob).encode("utf-8")).hexdigest()


def _message_key(m: Message) -> list[str]:
    """[role, content] (the key of a text-only message, unchanged since format 1), plus
    "<sha256>:<detail>" of each image in order."""
    return [m.role, m.content, *(f"{i.sha256}:{i.detail}" for i in m.images)]


def first_words(text: str, n: int = 12) -> str:
    """The first n words of text on one line, with an ellipsis if cut."""
    words = text.split()
    return " ".join(words[:n]) + (" ..." if len(words) > n else "")


@dataclass(frozen=True)
class CacheEntry:
    """One recorded reply. latency_s: the wall time of the original live call, s."""

    key: str
    provider: str
    model: str
    params: dict[str, object]
    n_messages: int
    last_message: Message
    text: str
    usage: Usage
    latency_s: float
    stop_reason: str | None

    def to_json(self) -> dict[str, object]:
        return {
            "format": _FORMAT,
            "key": self.key,
            "provider": self.provider,
            "model": self.model,
            "params": self.params,
            "request": {
                "n_messages": self.n_messages,
                "last_message": {
                    "role": self.last_message.role,
                    "content": self.last_message.content,
                },
            },
            "response": {
                "text": self.text,
                "usage": {
                    "prompt_tokens": self.usage.prompt_tokens,
                    "cached_tokens": self.usage.cached_tokens,
                    "completion_tokens": self.usage.completion_tokens,
                    "cache_write_tokens": self.usage.cache_write_tokens,
                },
                "latency_s": round(self.latency_s, 4),
                "stop_reason": self.stop_reason,
            },
        }

    @classmethod
    def from_json(cls, data: dict[str, object], path: Path) -> CacheEntry:
        try:
            if data.get("format") != _FORMAT:
                raise ValueError(f"format {data.get('format')!r}, expected {_FORMAT}")
            req = data["request"]
            resp = data["response"]
            assert isinstance(req, dict) and isinstance(resp, dict)
            last = req["last_message"]
            usage = resp["usage"]
            params = data["params"]
            assert isinstance(last, dict) and isinstance(usage, dict)
            assert isinstance(params, dict)
            return cls(
                key=str(data["key"]),
                provider=str(data["provider"]),
                model=str(data["model"]),
                params=params,
                n_messages=int(req["n_messages"]),
                last_message=Message(last["role"], last["content"]),
                text=str(resp["text"]),
                usage=Usage(**{k: int(v) for k, v in usage.items()}),
                latency_s=float(resp["latency_s"]),
                stop_reason=None if resp["stop_reason"] is None else str(resp["stop_reason"]),
            )
        except (KeyError, TypeError, ValueError, AssertionError) as exc:
            raise LLMConfigError(f"response cache entry {path} is malformed: {exc!r}") from None

    def completion(self, latency_s: float) -> Completion:
        return Completion(
            text=self.text,
            usage=self.usage,
            latency_s=latency_s,
            provider=self.provider,
            model=self.model,
            cached=True,
            stop_reason=self.stop_reason,
        )


class ResponseCache:
    """Recorded replies under `root`, used according to `mode`.

    mode "record": a hit is returned, a miss goes to the model and is written.
    "replay": a hit is returned, a miss is an error (no network). "off": never read or
    written. hits and writes count this object's lookups that were answered and entries
    it wrote; missed: the keys of the lookups that were not, in order.
    """

    def __init__(self, root: str | os.PathLike[str], mode: CacheMode = "record") -> None:
        self.root = Path(root)
        self.mode: CacheMode = as_cache_mode(mode)
        self.hits = 0
        self.misses = 0
        self.writes = 0
        self.missed: list[str] = []

    def __repr__(self) -> str:
        return f"ResponseCache({str(self.root)!r}, mode={self.mode!r})"

    def path_for(self, provider: str, model: str, key: str) -> Path:
        return self.root / _UNSAFE.sub("_", provider) / _UNSAFE.sub("_", model) / f"{key}.json"

    def get(self, provider: str, model: str, key: str) -> CacheEntry | None:
        """The recorded entry for key, or None (always None in mode "off")."""
        if self.mode == "off":
            return None
        path = self.path_for(provider, model, key)
        try:
            text = path.read_text(encoding="utf-8")
        except FileNotFoundError:
            self.misses += 1
            self.missed.append(key)
            return None
        entry = CacheEntry.from_json(json.loads(text), path)
        if entry.key != key:
            raise LLMConfigError(f"response cache entry {path} holds key {entry.key}, not {key}")
        self.hits += 1
        return entry

    def put(self, entry: CacheEntry) -> Path | None:
        """Write entry atomically (mode "record" only); returns its path."""
        if self.mode != "record":
            return None
        path = self.path_for(entry.provider, entry.model, entry.key)
        path.parent.mkdir(parents=True, exist_ok=True)
        text = json_lossless(
            json.dumps(entry.to_json(), indent=2, sort_keys=True, ensure_ascii=False) + "\n"
        )
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".tmp-", suffix=".json")
        try:
            with os.fdopen(fd, "w", encoding="utf-8") as f:
                f.write(text)
            Path(tmp).replace(path)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
        self.writes += 1
        return path

    def __len__(self) -> int:
        return sum(1 for _ in self.root.glob("*/*/*.json")) if self.root.exists() else 0
