"""Any OpenAI-compatible chat endpoint through the openai SDK.

Covers OpenAI, Gemini's OpenAI-compatible endpoint, Ollama, vLLM, llama.cpp server,
LM Studio and any base URL. OpenAI caches long prompt prefixes by itself; the cached
part is read from usage.prompt_tokens_details.cached_tokens. The SDK is imported when the
first backend is built (it takes about a second), so a command that calls no model does
not wait for it.
"""

from __future__ import annotations

import base64
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, cast

from trajgen.llm._sdk_errors import SdkEndpoint, shared_http_client, timed_sdk_call
from trajgen.llm.images import ImagePart, ImageSupport
from trajgen.llm.limits import SharedLimiter
from trajgen.llm.providers import model_image_support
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

if TYPE_CHECKING:
    import openai

__all__ = ["OpenAICompatLLM"]

_NO_KEY = "no-key-required"


class OpenAICompatLLM(ProviderModel):
    """A chat model behind /v1/chat/completions.

    provider: the provider's name (trajgen.llm.providers), recorded with replies
    ("openai", "ollama", ...); whether the model takes images is read from it. base_url:
    the endpoint including /v1. api_key: None for servers that need none (never logged
    or recorded). key_hint: how to fix rejected credentials. timeout_s: per request, s.
    use_max_completion_tokens: send max_completion_tokens (OpenAI's current name) rather
    than max_tokens (what most compatible servers read). limiter: holds requests to the
    backend's rate limits (None = no limits). A message's images go as image_url parts
    (PNG data URLs with their detail) after its text; image_support says whether the
    model takes them and the provider's limit on one.
    """

    kind: BackendKind = "model"

    def __init__(
        self,
        *,
        provider: str,
        model: str,
        base_url: str,
        api_key: str | None,
        key_hint: str,
        retry: RetryPolicy,
        timeout_s: float = 120.0,
        use_max_completion_tokens: bool = False,
        limiter: SharedLimiter | None = None,
    ) -> None:
        self._provider = provider
        self._model = model
        self.base_url = base_url
        self.retry = retry
        self._max_completion = use_max_completion_tokens
        self.timeout_s = timeout_s
        self.limiter = limiter
        self.image_support: ImageSupport = model_image_support(provider, model)
        import openai

        self._client: openai.OpenAI = openai.OpenAI(
            api_key=api_key or _NO_KEY,
            base_url=base_url,
            max_retries=0,
            timeout=timeout_s,
            http_client=shared_http_client(openai),
        )
        self._endpoint = SdkEndpoint(
            sdk=openai,
            base_error=openai.OpenAIError,
            what=f"{self.name} at {base_url}",
            model=model,
            key_hint=key_hint,
            api_key=api_key,
            list_models=self._list_models,
            timeout_s=timeout_s,
        )

    def __repr__(self) -> str:
        return f"OpenAICompatLLM({self.name!r}, base_url={self.base_url!r})"

    def _request(self, messages: Sequence[Message], params: GenerationParams) -> dict[str, Any]:
        req: dict[str, Any] = {
            "model": self._model,
            "messages": [_message(m) for m in messages],
        }
        req["max_completion_tokens" if self._max_completion else "max_tokens"] = params.max_tokens
        if params.temperature is not None:
            req["temperature"] = params.temperature
        if params.top_p is not None:
            req["top_p"] = params.top_p
        if params.seed is not None:
            req["seed"] = params.seed
        if params.stop:
            req["stop"] = list(params.stop)
        return req

    def _list_models(self) -> list[str]:
        return [m.id for m in self._client.with_options(timeout=5.0).models.list()]

    def complete(self, messages: Sequence[Message], *, params: GenerationParams) -> Completion:
        if not messages:
            raise ValueError("a request needs at least one message")
        resp, latency, retries = timed_sdk_call(
            self._client.chat.completions.create,
            self._request(messages, params),
            self._endpoint,
            retry=self.retry,
            limiter=self.limiter,
            estimate_tokens=sum(estimate_tokens(m.content) for m in messages),
            tokens_used=lambda r: _usage(r).total_tokens,
            malformed=lambda r: None if getattr(r, "choices", None) else "no choices",
        )
        choice = resp.choices[0] if resp.choices else None
        text = (choice.message.content if choice is not None else None) or ""
        return Completion(
            text=text,
            usage=_usage(resp),
            latency_s=latency,
            provider=self._provider,
            model=self._model,
            stop_reason=cast(str | None, choice.finish_reason if choice is not None else None),
            retries=retries,
        )


def _image(image: ImagePart) -> dict[str, Any]:
    data = base64.b64encode(image.png).decode("ascii")
    url = f"data:{image.media_type};base64,{data}"
    return {"type": "image_url", "image_url": {"url": url, "detail": image.detail}}


def _message(m: Message) -> dict[str, Any]:
    content = without_surrogates(m.content)  # a reply's lone surrogate cannot go as UTF-8
    if not m.images:
        return {"role": m.role, "content": content}
    parts = [{"type": "text", "text": content}, *(_image(i) for i in m.images)]
    return {"role": m.role, "content": parts}


def _usage(resp: Any) -> Usage:
    usage = getattr(resp, "usage", None)
    if usage is None:
        return Usage()
    details = getattr(usage, "prompt_tokens_details", None)
    cached = int(details.cached_tokens or 0) if details is not None else 0
    return Usage(
        prompt_tokens=int(usage.prompt_tokens or 0),
        cached_tokens=cached,
        completion_tokens=int(usage.completion_tokens or 0),
    )
