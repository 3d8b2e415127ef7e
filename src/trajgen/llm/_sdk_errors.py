"""Map the (Stainless-generated) openai and anthropic SDK errors onto ours, and share
one HTTP client per SDK and process.

Both SDKs define the same exception names; the module is passed in so that the
anthropic package is imported only when its backend is used.
"""

from __future__ import annotations

import json
import re
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from types import ModuleType
from typing import Any

from trajgen.llm.errors import LLMAuthError, LLMError, ModelNotFoundError
from trajgen.llm.limits import SharedLimiter
from trajgen.llm.retry import RetryPolicy, TransientError, call_with_retries

__all__ = [
    "SdkEndpoint",
    "connection_problem",
    "redact",
    "shared_http_client",
    "timed_sdk_call",
    "translate_error",
]

_http_clients: dict[str, Any] = {}
_http_lock = threading.Lock()


def shared_http_client(sdk: ModuleType) -> Any:
    """This process's one HTTP client of sdk (its DefaultHttpxClient: the SDK's own
    settings), made on first use. An SDK client made without one builds its own, whose
    TLS context (the CA certificates loaded) costs ~40 ms of CPU per backend; httpx
    clients are thread-safe and take any base URL. Never closed: it lives as the process
    does."""
    with _http_lock:
        client = _http_clients.get(sdk.__name__)
        if client is None:
            client = _http_clients[sdk.__name__] = sdk.DefaultHttpxClient()
        return client


_PARTIAL_BODY = re.compile(r"received (\d+) bytes, expected (\d+)")
_NO_CONNECTION = ("ConnectError", "ConnectTimeout", "UnsupportedProtocol")


@dataclass(frozen=True)
class SdkEndpoint:
    """One backend's SDK and endpoint, as its calls and their error messages need them.

    sdk: the SDK module (its exception classes are read from it). base_error: the SDK's
    base exception class. what: "<provider>:<model> at <base_url>" for messages. model:
    the model id. key_hint: how to fix bad credentials ("Set OPENAI_API_KEY to a valid
    key."). api_key: redacted from every message (None: none sent). list_models:
    best-effort list of the server's model ids, called only on HTTP 404. timeout_s: the
    per-request timeout, s, for the message (None: not named).
    """

    sdk: ModuleType
    base_error: type[Exception]
    what: str
    model: str
    key_hint: str
    api_key: str | None
    list_models: Callable[[], list[str]]
    timeout_s: float | None = None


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


def translate_error(exc: Exception, endpoint: SdkEndpoint) -> Exception:
    """The exception to raise for an SDK error of endpoint: ours, or TransientError to
    retry."""
    sdk, what, api_key = endpoint.sdk, endpoint.what, endpoint.api_key
    message = redact(str(getattr(exc, "message", None) or exc), api_key)
    status = getattr(exc, "status_code", None)
    if isinstance(exc, sdk.APITimeoutError):
        timeout_s = endpoint.timeout_s
        limit = "" if timeout_s is None else f" within {timeout_s:g} s (--timeout)"
        return TransientError(f"timed out: no response{limit}")
    if isinstance(exc, sdk.APIConnectionError):
        return TransientError(connection_problem(exc.__cause__ or exc, api_key))
    if isinstance(exc, sdk.AuthenticationError | sdk.PermissionDeniedError):
        return LLMAuthError(
            f"{what} rejected the credentials (HTTP {status}): {message}. {endpoint.key_hint}"
        )
    if isinstance(exc, sdk.NotFoundError):
        try:
            available = endpoint.list_models()
        except Exception:  # the listing is only a hint; its failure must not hide the 404
            available = []
        hint = (
            f" Models this server offers: {', '.join(sorted(available)[:30])}."
            if available
            else " Check the model name (for ollama: `ollama pull <model>`)."
        )
        return ModelNotFoundError(
            f"{what}: model {endpoint.model!r} not found (HTTP 404): {message}.{hint}"
        )
    if isinstance(exc, sdk.RateLimitError):
        if _error_code(exc) == "insufficient_quota":
            return LLMError(f"{what}: the account has no quota left (HTTP 429): {message}")
        return TransientError(
            f"HTTP 429 rate limited: {message}", _retry_after(exc), rate_limited=True
        )
    if isinstance(status, int) and (status >= 500 or status in (408, 409)):
        return TransientError(f"HTTP {status}: {message}", _retry_after(exc))
    retryable = getattr(sdk, "RetryableError", None)
    if isinstance(retryable, type) and isinstance(exc, retryable):
        return TransientError(f"retryable error: {message}")
    if isinstance(exc, sdk.APIStatusError):
        return LLMError(f"{what}: request rejected (HTTP {status}): {message}")
    return exc


def connection_problem(cause: BaseException, api_key: str | None = None) -> str:
    """What went wrong on the connection, from the HTTP client's exception: refused or
    unreachable ("could not connect"), or closed by the server (after how many bytes)."""
    text = redact(str(cause), api_key)
    name = type(cause).__name__
    if name in _NO_CONNECTION or isinstance(cause, ConnectionRefusedError):
        return f"could not connect ({text}); is the server running?"
    partial = _PARTIAL_BODY.search(text)
    if partial:
        got, expected = partial.groups()
        return (
            f"the server closed the connection after {got} of the {expected} bytes of its "
            "response body"
        )
    if "without sending a response" in text or "disconnected" in text.lower():
        return "the server closed the connection before sending a complete response"
    if name == "ReadError" or isinstance(cause, ConnectionResetError):
        return f"the connection was reset while waiting for the response ({text})"
    return f"the connection failed ({name}: {text})"


def _cut_off(exc: json.JSONDecodeError) -> TransientError:
    return TransientError(
        f"HTTP 200 with a body that is not complete JSON ({len(exc.doc.encode())} bytes; "
        f"parser: {exc.msg}, char {exc.pos}): the response was cut off"
    )


def timed_sdk_call(
    create: Callable[..., Any],
    request: dict[str, Any],
    endpoint: SdkEndpoint,
    *,
    retry: RetryPolicy,
    limiter: SharedLimiter | None = None,
    estimate_tokens: int = 0,
    tokens_used: Callable[[Any], int] = lambda _resp: 0,
    malformed: Callable[[Any], str | None] = lambda _resp: None,
) -> tuple[Any, float, int]:
    """create(**request) with retries, the SDK errors of endpoint translated to ours, each
    request held to the limiter's limits; returns (response, s, retries).

    A 200 whose body is cut off (not complete JSON) is retried like a 5xx. An HTTP 429
    pauses every client of the limiter for the retry's wait. estimate_tokens: the
    request's expected tokens (taken from the limiter up front); tokens_used(response):
    what it really used. malformed(response): what is wrong with a parsed response that
    lacks what the backend reads (retried like a 5xx), or None.
    """

    def send() -> Any:
        try:
            response = create(**request)
        except json.JSONDecodeError as exc:
            raise _cut_off(exc) from None
        except endpoint.base_error as exc:
            raise translate_error(exc, endpoint) from None
        problem = malformed(response)
        if problem is not None:
            raise TransientError(f"HTTP 200 with an unusable body: {problem}")
        return response

    def limited() -> Any:
        if limiter is None:
            return send()
        with limiter.request(estimate_tokens) as permit:
            response = send()
            permit.settle(tokens_used(response))
            return response

    def on_transient(exc: TransientError, delay_s: float) -> None:
        if limiter is not None and exc.rate_limited:
            limiter.pause(delay_s)

    t0 = time.perf_counter()
    response, retries = call_with_retries(
        limited, retry, what=endpoint.what, on_transient=on_transient
    )
    return response, time.perf_counter() - t0, retries
