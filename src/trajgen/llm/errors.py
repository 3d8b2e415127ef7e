"""Errors of the llm package; each message says what would have worked instead."""

from __future__ import annotations

from trajgen.errors import ModelEndpointError, UsageError

__all__ = [
    "CacheMissError",
    "LLMAuthError",
    "LLMConfigError",
    "LLMError",
    "LLMUnavailableError",
    "ModelNotFoundError",
    "ScriptExhaustedError",
]


class LLMError(ModelEndpointError, RuntimeError):
    """Base class of every error raised by a backend.

    retries: HTTP retries spent on the failed call before this error (0 when none).
    """

    retries: int = 0


class LLMConfigError(UsageError, LLMError, ValueError):
    """A backend spec, provider or option that cannot work (unknown provider, no key, ...)."""


class LLMAuthError(LLMError):
    """The provider rejected the credentials (HTTP 401 or 403)."""


class ModelNotFoundError(LLMError):
    """The provider does not serve the requested model (HTTP 404)."""


class LLMUnavailableError(LLMError):
    """The provider kept failing (rate limits, 5xx, timeouts, cut-off or dropped responses,
    no connection) past all retries."""


class CacheMissError(LLMError):
    """A replay-only backend was asked for a request that was never recorded."""

    def __init__(self, message: str, key: str) -> None:
        super().__init__(message)
        self.key = key


class ScriptExhaustedError(LLMError):
    """A scripted backend was asked for more replies than it was given."""
