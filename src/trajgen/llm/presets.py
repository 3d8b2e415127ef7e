"""Where each provider lives and which environment variables hold its key."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from trajgen.llm.errors import LLMConfigError

__all__ = ["PRESETS", "Preset", "find_api_key", "get_preset"]


@dataclass(frozen=True)
class Preset:
    """A provider's defaults.

    name: the spec prefix ("openai", "gemini", ...). api: which SDK speaks to it
    ("openai" = any OpenAI-compatible /v1/chat/completions server, "anthropic").
    base_url: default endpoint. key_envs: environment variables read for the API key,
    in order. key_required: False for local servers that accept any key.
    default_model: used when a default backend is picked from the environment.
    """

    name: str
    api: str
    base_url: str
    key_envs: tuple[str, ...]
    key_required: bool
    default_model: str | None = None


PRESETS: Mapping[str, Preset] = {
    p.name: p
    for p in (
        Preset(
            "openai", "openai", "https://api.openai.com/v1", ("OPENAI_API_KEY",), True, "gpt-4o"
        ),
        Preset(
            "gemini",
            "openai",
            "https://generativelanguage.googleapis.com/v1beta/openai/",
            ("GEMINI_API_KEY", "GOOGLE_API_KEY"),
            True,
            "gemini-2.5-pro",
        ),
        Preset(
            "anthropic",
            "anthropic",
            "https://api.anthropic.com",
            ("ANTHROPIC_API_KEY",),
            True,
            "claude-sonnet-4-5",
        ),
        Preset("ollama", "openai", "http://localhost:11434/v1", (), False),
        Preset("vllm", "openai", "http://localhost:8000/v1", ("VLLM_API_KEY",), False),
        Preset("llamacpp", "openai", "http://localhost:8080/v1", ("LLAMA_API_KEY",), False),
        Preset("lmstudio", "openai", "http://localhost:1234/v1", (), False),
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
