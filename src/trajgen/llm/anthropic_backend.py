"""Anthropic's messages API (optional extra: pip install 'trajgen[anthropic]').

The system prompt goes in the separate `system` field as one text block marked with
cache_control, so the long task-agnostic prompt is cached on the provider side after
the first call. Usage: Anthropic's input_tokens counts only the uncached part, so
prompt_tokens = input + cache_read + cache_creation. This API version accepts no
temperature, top_p or seed; they stay in the cache key but are not sent.
"""

from __future__ import annotations

import base64
import importlib
from collections.abc import Sequence
from types import ModuleType
from typing import Any

from trajgen.llm._sdk_errors import SdkEndpoint, shared_http_client, timed_sdk_call
from trajgen.llm.errors import LLMConfigError
from trajgen.llm.images import ImagePart, ImageSupport
from trajgen.llm.limits import SharedLimiter
from trajgen.llm.providers import PROVIDERS, model_image_support
from trajgen.llm.retry import RetryPolicy
from trajgen.llm.tokens import estimate_tokens
from trajgen.llm.types import (
    BackendKind,
    Completion,
    GenerationParams,
    Message,
    ProviderModel,
    Usage,
)
from trajgen.text import without_surrogates

__all__ = ["EMPTY_TURN_TEXT", "AnthropicLLM", "load_anthropic"]


def load_anthropic() -> ModuleType:
    """Import the anthropic SDK, or say how to install it."""
    try:
        return importlib.import_module("anthropic")
    except ImportError as exc:
        compatible = ", ".join(p.name for p in PROVIDERS.values() if p.api == "openai")
        raise LLMConfigError(
            "the anthropic backend needs the optional 'anthropic' package: "
            "pip install 'trajgen[anthropic]' (or use an OpenAI-compatible provider: "
            f"{compatible}); import failed: {exc}"
        ) from None


class AnthropicLLM(ProviderModel):
    """A Claude model behind /v1/messages. Arguments as for OpenAICompatLLM. A message's
    images go as base64 image blocks after its text block."""

    kind: BackendKind = "model"

    def __init__(
        self,
        *,
        model: str,
        base_url: str,
        api_key: str,
        key_hint: str,
        retry: RetryPolicy,
        timeout_s: float = 120.0,
        provider: str = "anthropic",
        limiter: SharedLimiter | None = None,
    ) -> None:
        self._sdk = load_anthropic()
        self._provider = provider
        self._model = model
        self.base_url = base_url
        self.retry = retry
        self.timeout_s = timeout_s
        self.limiter = limiter
        self.image_support: ImageSupport = model_image_support(provider, model)
        self._client: Any = self._sdk.Anthropic(
            api_key=api_key,
            base_url=base_url,
            max_retries=0,
            timeout=timeout_s,
            http_client=shared_http_client(self._sdk),
        )
        self._endpoint = SdkEndpoint(
            sdk=self._sdk,
            base_error=self._sdk.AnthropicError,
            what=f"{self.name} at {base_url}",
            model=model,
            key_hint=key_hint,
            api_key=api_key,
            list_models=self._list_models,
            timeout_s=timeout_s,
        )

    def __repr__(self) -> str:
        return f"AnthropicLLM({self.name!r}, base_url={self.base_url!r})"

    def _request(self, messages: Sequence[Message], params: GenerationParams) -> dict[str, Any]:
        system = without_surrogates("\n\n".join(m.content for m in messages if m.role == "system"))
        turns = [_turn(m) for m in messages if m.role != "system"]
        if not turns or turns[0]["role"] != "user":
            turns.insert(0, {"role": "user", "content": EMPTY_TURN_TEXT})
        req: dict[str, Any] = {
            "model": self._model,
            "max_tokens": params.max_tokens,
            "messages": turns,
        }
        if system:
            req["system"] = [
                {"type": "text", "text": system, "cache_control": {"type": "ephemeral"}}
            ]
        if params.stop:
            req["stop_sequences"] = list(params.stop)
        return req

    def _list_models(self) -> list[str]:
        return [m.id for m in self._client.with_options(timeout=5.0).models.list()]

    def complete(self, messages: Sequence[Message], *, params: GenerationParams) -> Completion:
        resp, latency, retries = timed_sdk_call(
            self._client.messages.create,
            self._request(messages, params),
            self._endpoint,
            retry=self.retry,
            limiter=self.limiter,
            estimate_tokens=sum(estimate_tokens(m.content) for m in messages),
            tokens_used=lambda r: _usage(r).total_tokens,
            malformed=_malformed,
        )
        text = "".join(b.text for b in resp.content if getattr(b, "type", None) == "text")
        return Completion(
            text=text,
            usage=_usage(resp),
            latency_s=latency,
            provider=self._provider,
            model=self._model,
            stop_reason=resp.stop_reason,
            retries=retries,
        )


def _malformed(resp: Any) -> str | None:
    """What a parsed response lacks that complete reads, or None."""
    if isinstance(getattr(resp, "content", None), list) and getattr(resp, "usage", None):
        return None
    return "no content or usage"


def _image(image: ImagePart) -> dict[str, Any]:
    data = base64.b64encode(image.png).decode("ascii")
    return {
        "type": "image",
        "source": {"type": "base64", "media_type": image.media_type, "data": data},
    }


EMPTY_TURN_TEXT = "(empty message)"
"""What goes in place of a turn with no text (the paper loop's empty message after a block
that printed nothing), and as the first turn of a conversation that opens with the system
text alone (the paper loop's first message): the Messages API refuses a turn without
non-whitespace text and a conversation that does not begin with a user turn. The record
keeps the conversation as sent by the loop."""


def _turn(m: Message) -> dict[str, Any]:
    content = without_surrogates(m.content)  # a reply's lone surrogate cannot go as UTF-8
    if not content.strip():
        content = EMPTY_TURN_TEXT
    if not m.images:
        return {"role": m.role, "content": content}
    blocks = [{"type": "text", "text": content}, *(_image(i) for i in m.images)]
    return {"role": m.role, "content": blocks}


def _usage(resp: Any) -> Usage:
    u = resp.usage
    read = int(getattr(u, "cache_read_input_tokens", None) or 0)
    write = int(getattr(u, "cache_creation_input_tokens", None) or 0)
    return Usage(
        prompt_tokens=int(u.input_tokens) + read + write,
        cached_tokens=read,
        completion_tokens=int(u.output_tokens),
        cache_write_tokens=write,
    )
