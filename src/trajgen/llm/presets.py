"""Where each provider lives and which environment variables hold its key."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from trajgen.llm.errors import LLMConfigError
from trajgen.llm.limits import RateLimits

__all__ = ["PRESETS", "Preset", "find_api_key", "get_preset"]


_NO_LIMITS = RateLimits()


@dataclass(frozen=True)
class Preset:
    """A provider's defaults.

    name: the spec prefix ("openai", "gemini", ...). api: which SDK speaks to it
    ("openai" = any OpenAI-compatible /v1/chat/completions server, "anthropic").
    base_url: default endpoint. key_envs: environment variables read for the API key,
    in order. key_required: False for local servers that accept any key.
    default_model: used when a default backend is picked from the environment.
    limits: rate limits assumed for the preset's own endpoint (a first paid tier for the
    cloud providers; one request at a time for local servers that answer one by one);
    not applied when another base URL is given. timeout_s: per request, s.
    """

    name: str
    api: str
    base_url: str
    key_envs: tuple[str, ...]
    key_required: bool
    default_model: str | None = None
    limits: RateLimits = _NO_LIMITS
    timeout_s: float = 120.0


_ONE_AT_A_TIME = RateLimits(max_concurrent=1)
_LOCAL_TIMEOUT_S = 600.0
"""A local model on a CPU or a small GPU can take minutes for a long reply."""

PRESETS: Mapping[str, Preset] = {
    p.name: p
    for p in (
        Preset(
            "openai",
            "openai",
            "https://api.openai.com/v1",
            ("OPENAI_API_KEY",),
            True,
            "gpt-4o",
            RateLimits(requests_per_minute=500, tokens_per_minute=30_000),
        ),
        Preset(
            "gemini",
            "openai",
            "https://generativelanguage.googleapis.com/v1beta/openai/",
            ("GEMINI_API_KEY", "GOOGLE_API_KEY"),
            True,
            "gemini-2.5-pro",
            RateLimits(requests_per_minute=150, tokens_per_minute=2_000_000),
        ),
        Preset(
            "anthropic",
            "anthropic",
            "https://api.anthropic.com",
            ("ANTHROPIC_API_KEY",),
            True,
            "claude-sonnet-4-5",
            RateLimits(requests_per_minute=50, tokens_per_minute=30_000),
        ),
        Preset(
            "ollama",
            "openai",
            "http://localhost:11434/v1",
            (),
            False,
            None,
            _ONE_AT_A_TIME,
            _LOCAL_TIMEOUT_S,
        ),
        Preset(
            "vllm",
            "openai",
            "http://localhost:8000/v1",
            ("VLLM_API_KEY",),
            False,
            None,
            _NO_LIMITS,
            _LOCAL_TIMEOUT_S,
        ),
        Preset(
            "llamacpp",
            "openai",
            "http://localhost:8080/v1",
            ("LLAMA_API_KEY",),
            False,
            None,
            _ONE_AT_A_TIME,
            _LOCAL_TIMEOUT_S,
        ),
        Preset(
            "lmstudio",
            "openai",
            "http://localhost:1234/v1",
            (),
            False,
            None,
            _ONE_AT_A_TIME,
            _LOCAL_TIMEOUT_S,
        ),
    )
}


def get_preset(name: str) -> Preset:
    try:
        return PRESETS[name]
    except KeyError:
        raise LLMConfigError(
            f"unknown provider {name!r}; valid providers: {', '.join(PRESETS)}"
        ) from None


def find_api_key(preset: Preset, env: Mapping[str, str]) -> str | None:
    """The first non-empty key among preset.key_envs, or None."""
    for var in preset.key_envs:
        value = env.get(var, "").strip()
        if value:
            return value
    return None
