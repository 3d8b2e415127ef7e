"""Map the (Stainless-generated) openai and anthropic SDK errors onto ours.

Both SDKs define the same exception names; the module is passed in so that the
anthropic package is imported only when its backend is used.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from types import ModuleType
from typing import Any

from trajgen.llm.errors import LLMAuthError, LLMError, ModelNotFoundError
from trajgen.llm.retry import RetryPolicy, TransientError, call_with_retries

__all__ = ["redact", "translate_error"]


def redact(text: str, secret: str | None) -> str:
    """text with every occurrence of secret (an API key) replaced by ***."""
    if secret and len(secret) >= 4:
        return text.replace(secret, "***")
    return text


def _retry_after(exc: Any) -> float | None:
    response = getattr(exc, "response", None)
    headers = getattr(response, "headers", None)
    if headers is None:
        return None
    for header, scale in (("retry-after-ms", 0.001), ("retry-after", 1.0)):
        raw = headers.get(header)
        if raw is not None:
            try:
                return float(raw) * scale
            except ValueError:
                return None
    return None


def _error_code(exc: Any) -> str | None:
    body = getattr(exc, "body", None)
    if isinstance(body, dict):
        inner = body.get("error", body)
        if isinstance(inner, dict):
            for field in ("code", "type"):
                if isinstance(inner.get(field), str):
                    return str(inner[field])
    return None


def translate_error(
    exc: Exception,
    sdk: ModuleType,
    *,
    what: str,
    model: str,
    key_hint: str,
    api_key: str | None,
    list_models: Callable[[], list[str]],
) -> Exception:
    """The exception to raise for an SDK error: ours, or TransientError to retry.

    what: "<provider>:<model> at <base_url>" for messages. key_hint: how to fix bad
    credentials ("set OPENAI_API_KEY to a valid key"). list_models: best-effort list of
    the server's model ids, called only on HTTP 404.
    """
    message = redact(str(getattr(exc, "message", None) or exc), api_key)
    status = getattr(exc, "status_code", None)
    if isinstance(exc, sdk.APITimeoutError):
        return TransientError("timed out")
    if isinstance(exc, sdk.APIConnectionError):
        cause = redact(str(exc.__cause__ or exc), api_key)
        return TransientError(f"could not connect ({cause}); is the server running?")
    if isinstance(exc, sdk.AuthenticationError | sdk.PermissionDeniedError):
        return LLMAuthError(
            f"{what} rejected the credentials (HTTP {status}): {message}. {key_hint}"
        )
    if isinstance(exc, sdk.NotFoundError):
        try:
            available = list_models()
        except Exception:  # the listing is only a hint; its failure must not hide the 404
            available = []
        hint = (
            f" Models this server offers: {', '.join(sorted(available)[:30])}."
            if available
            else " Check the model name (for ollama: `ollama pull <model>`)."
        )
        return ModelNotFoundError(f"{what}: model {model!r} not found (HTTP 404): {message}.{hint}")
    if isinstance(exc, sdk.RateLimitError):
        if _error_code(exc) == "insufficient_quota":
            return LLMError(f"{what}: the account has no quota left (HTTP 429): {message}")
        return TransientError(f"HTTP 429 rate limited: {message}", _retry_after(exc))
    if isinstance(status, int) and (status >= 500 or status in (408, 409)):
        return TransientError(f"HTTP {status}: {message}", _retry_after(exc))
    retryable = getattr(sdk, "RetryableError", None)
    if isinstance(retryable, type) and isinstance(exc, retryable):
        return TransientError(f"retryable error: {message}")
    if isinstance(exc, sdk.APIStatusError):
        return LLMError(f"{what}: request rejected (HTTP {status}): {message}")
    return exc


def timed_sdk_call(
    create: Callable[..., Any],
    request: dict[str, Any],
    *,
    sdk: ModuleType,
    base_error: type[Exception],
    what: str,
    model: str,
    key_hint: str,
    api_key: str | None,
    list_models: Callable[[], list[str]],
    retry: RetryPolicy,
) -> tuple[Any, float]:
    """create(**request) with retries, SDK errors translated to ours; returns (response, s)."""

    def attempt() -> Any:
        try:
            return create(**request)
        except base_error as exc:
            raise translate_error(
                exc, sdk, what=what, model=model, key_hint=key_hint, api_key=api_key,
                list_models=list_models,
            ) from None  # fmt: skip

    t0 = time.perf_counter()
    response = call_with_retries(attempt, retry, what=what)
    return response, time.perf_counter() - t0
