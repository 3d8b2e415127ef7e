"""The values that cross the llm package boundary: messages in, a completion out."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import Literal, Protocol, runtime_checkable

from trajgen.llm.images import ImagePart

__all__ = [
    "BACKEND_KINDS",
    "LLM",
    "ROLES",
    "BackendKind",
    "Completion",
    "GenerationParams",
    "Message",
    "ProviderModel",
    "Role",
    "Usage",
]

BackendKind = Literal["model", "reference", "control", "scripted", "client"]
"""What answers behind the LLM interface. model: a language model (live, cached or
replayed). reference: a task's scripted reference policy. control: a policy scripted to
fail (null, near-miss). scripted: replies given in advance (a harness check). client: an
MCP client calling the API as tools (an agent, a script or a person: the server cannot
tell which). Only "model" results count as a model's; the others are labelled as what
they are."""
BACKEND_KINDS: tuple[BackendKind, ...] = ("model", "reference", "control", "scripted", "client")

Role = Literal["system", "user", "assistant"]
ROLES: tuple[Role, ...] = ("system", "user", "assistant")


@dataclass(frozen=True)
class Message:
    """One turn of a conversation.

    role: "system" (at most one, first), "user" or "assistant". content: plain text.
    images: sent after the text, in order (user messages only).
    """

    role: Role
    content: str
    images: tuple[ImagePart, ...] = ()

    def __post_init__(self) -> None:
        if self.role not in ROLES:
            raise ValueError(f"unknown message role {self.role!r}; valid roles: {', '.join(ROLES)}")
        if not isinstance(self.content, str):
            raise TypeError(f"message content must be str, got {type(self.content).__name__}")
        if self.images and self.role != "user":
            raise ValueError(f"only user messages carry images; got {self.role} message with some")


@dataclass(frozen=True)
class GenerationParams:
    """Sampling settings for one call; all of them are part of the cache key.

    temperature: None = the provider's default (not sent). max_tokens: upper bound on
    generated tokens. top_p: None = not sent. seed: sent where the API accepts it, and
    part of the cache key so that repeated trials of one request (same prompt, different
    trial seed) get their own recorded replies. stop: stop sequences.
    The Anthropic messages API accepts neither temperature nor top_p nor seed; they are
    kept in the cache key but not sent there.
    """

    temperature: float | None = 0.0
    max_tokens: int = 4096
    top_p: float | None = None
    seed: int | None = None
    stop: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if self.max_tokens <= 0:
            raise ValueError(f"max_tokens must be positive, got {self.max_tokens}")
        if self.temperature is not None and not 0.0 <= self.temperature <= 2.0:
            raise ValueError(f"temperature must be in [0, 2] or None, got {self.temperature}")
        if self.top_p is not None and not 0.0 < self.top_p <= 1.0:
            raise ValueError(f"top_p must be in (0, 1] or None, got {self.top_p}")

    def as_dict(self) -> dict[str, object]:
        """JSON-ready form (stop as a list), used for the cache key and records."""
        d = asdict(self)
        d["stop"] = list(self.stop)
        return d


@dataclass(frozen=True)
class Usage:
    """Token counts of one call, as reported by the provider.

    prompt_tokens: all input tokens, including cached ones. cached_tokens: the part of
    prompt_tokens read from the provider's prompt cache (OpenAI
    usage.prompt_tokens_details.cached_tokens; Anthropic usage.cache_read_input_tokens).
    cache_write_tokens: input tokens written to the provider's prompt cache (Anthropic
    cache_creation_input_tokens; 0 where not reported). completion_tokens: generated.
    """

    prompt_tokens: int = 0
    cached_tokens: int = 0
    completion_tokens: int = 0
    cache_write_tokens: int = 0

    @property
    def total_tokens(self) -> int:
        return self.prompt_tokens + self.completion_tokens

    def __add__(self, other: Usage) -> Usage:
        return Usage(
            self.prompt_tokens + other.prompt_tokens,
            self.cached_tokens + other.cached_tokens,
            self.completion_tokens + other.completion_tokens,
            self.cache_write_tokens + other.cache_write_tokens,
        )


@dataclass(frozen=True)
class Completion:
    """The model's reply to one request.

    text: the reply. usage: token counts (see Usage). latency_s: wall time of this call
    in s (for a cache hit, the time to read the cache). provider, model: who answered
    (e.g. "openai", "gpt-4o"). cached: True when the reply came from our response cache
    rather than a live call. stop_reason: the provider's finish reason ("stop",
    "length", "end_turn", "max_tokens", ...) or None. retries: HTTP requests sent again
    before this reply came (0 for a cache hit or a stand-in).
    """

    text: str
    usage: Usage
    latency_s: float
    provider: str
    model: str
    cached: bool = False
    stop_reason: str | None = None
    retries: int = 0


class ProviderModel:
    """The identity part of a backend: provider and model, named "<provider>:<model>"."""

    _provider: str
    _model: str

    @property
    def name(self) -> str:
        return f"{self._provider}:{self._model}"

    @property
    def provider(self) -> str:
        return self._provider

    @property
    def model(self) -> str:
        return self._model


@runtime_checkable
class LLM(Protocol):
    """A chat model (or a stand-in for one): messages in, a Completion out.

    name: "<provider>:<model>", e.g. "openai:gpt-4o". provider, model: the parts of the
    name that identify recorded replies in the cache. kind: what answers (BackendKind);
    records, rows and reports read it from here, so stand-ins never mix with model rows.
    """

    @property
    def name(self) -> str: ...

    @property
    def provider(self) -> str: ...

    @property
    def model(self) -> str: ...

    @property
    def kind(self) -> BackendKind: ...

    def complete(self, messages: Sequence[Message], *, params: GenerationParams) -> Completion: ...
