"""Backends in front of the response cache: record-through and replay-only."""

from __future__ import annotations

import time
from collections.abc import Sequence

from trajgen.llm.cache import CacheEntry, ResponseCache, first_words, request_key
from trajgen.llm.errors import CacheMissError, LLMConfigError
from trajgen.llm.images import ImageSupport, image_support
from trajgen.llm.types import LLM, BackendKind, Completion, GenerationParams, Message, ProviderModel

__all__ = ["CachedLLM", "ReplayLLM"]


def _check(messages: Sequence[Message]) -> None:
    if not messages:
        raise ValueError("a request needs at least one message")


class CachedLLM:
    """Wraps a live backend: answers from the cache when it can, records what it cannot.

    In cache mode "replay" it never calls the inner backend (a miss is CacheMissError).
    """

    def __init__(self, inner: LLM, cache: ResponseCache) -> None:
        self.inner = inner
        self.cache = cache

    @property
    def name(self) -> str:
        return self.inner.name

    @property
    def provider(self) -> str:
        return self.inner.provider

    @property
    def model(self) -> str:
        return self.inner.model

    @property
    def kind(self) -> BackendKind:
        return self.inner.kind

    @property
    def image_support(self) -> ImageSupport:
        return image_support(self.inner)

    def complete(self, messages: Sequence[Message], *, params: GenerationParams) -> Completion:
        _check(messages)
        t0 = time.perf_counter()
        key = request_key(self.provider, self.model, messages, params)
        entry = self.cache.get(self.provider, self.model, key)
        if entry is not None:
            return entry.completion(time.perf_counter() - t0)
        if self.cache.mode == "replay":
            raise _miss(self.cache, self.provider, self.model, key, messages)
        completion = self.inner.complete(messages, params=params)
        self.cache.put(
            CacheEntry(
                key=key,
                provider=self.provider,
                model=self.model,
                params=params.as_dict(),
                n_messages=len(messages),
                last_message=messages[-1],
                text=completion.text,
                usage=completion.usage,
                latency_s=completion.latency_s,
                stop_reason=completion.stop_reason,
            )
        )
        return completion


class ReplayLLM(ProviderModel):
    """Answers only from recorded replies of (provider, model); opens no connection.
    Images count only through their hashes in the request key, so any recording replays."""

    kind: BackendKind = "model"
    image_support = ImageSupport("yes")

    def __init__(self, provider: str, model: str, cache: ResponseCache) -> None:
        if cache.mode == "off":
            raise LLMConfigError(
                "a replay backend needs a response cache in mode 'replay' or 'record', "
                "got mode 'off'"
            )
        self._provider = provider
        self._model = model
        self.cache = cache

    @property
    def name(self) -> str:
        return f"replay:{self._provider}:{self._model}"

    def complete(self, messages: Sequence[Message], *, params: GenerationParams) -> Completion:
        _check(messages)
        t0 = time.perf_counter()
        key = request_key(self._provider, self._model, messages, params)
        entry = self.cache.get(self._provider, self._model, key)
        if entry is None:
            raise _miss(self.cache, self._provider, self._model, key, messages)
        return entry.completion(time.perf_counter() - t0)


def _miss(
    cache: ResponseCache, provider: str, model: str, key: str, messages: Sequence[Message]
) -> CacheMissError:
    last = messages[-1]
    return CacheMissError(
        f"no recorded reply for request {key[:16]} ({provider}:{model}, {len(messages)} "
        f"messages, last {last.role} message begins {first_words(last.content)!r}) in "
        f"{cache.root}; expected file {cache.path_for(provider, model, key)}. Record it by "
        "running once with a live backend and the cache in mode 'record' (the request must "
        "match exactly: same prompt, messages and generation parameters).",
        key=key,
    )
