"""Every provider an --llm spec names, one entry each, holding all its facts: the protocol
and endpoint of a language model's provider, where its key is read, whether it runs on
the user's machine (and so is free), its limits, and whether it takes images; and the
stand-ins for a model (the scripted reference, scripted replies, the controls). Whatever
differs between providers is read from here, never branched on by name elsewhere."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Literal

from trajgen.llm.errors import LLMConfigError
from trajgen.llm.images import (
    ANTHROPIC_LIMIT,
    OPENAI_LIMIT,
    TEXT_ONLY_MODELS,
    VISION_MARKERS,
    ImageLimit,
    ImageSupport,
)
from trajgen.llm.limits import RateLimits
from trajgen.llm.types import BackendKind

__all__ = [
    "PROVIDERS",
    "Provider",
    "ProviderApi",
    "find_api_key",
    "get_provider",
    "model_image_support",
]

ProviderApi = Literal["openai", "anthropic"]
"""The protocol a model's endpoint speaks, named by the SDK package that speaks it:
"openai" = /v1/chat/completions (any OpenAI-compatible server), "anthropic" =
/v1/messages (the optional extra trajgen[anthropic])."""

_NO_LIMITS = RateLimits()
_ONE_AT_A_TIME = RateLimits(max_concurrent=1)
_CLOUD_TIMEOUT_S = 120.0
_LOCAL_TIMEOUT_S = 600.0
"""A local model on a CPU or a small GPU can take minutes for a long reply."""


@dataclass(frozen=True)
class Provider:
    """One provider of replies.

    name: the --llm prefix ("openai" in "openai:gpt-4o"); for a stand-in, its spec
    ("reference", "scripted"). kind: what answers (BackendKind): "model" for a language
    model's provider, else the stand-in's kind. api: the protocol of a model provider's
    endpoint (None for a stand-in). base_url: its own endpoint (None for a stand-in).
    key_envs: environment variables read for the API key, in order. local: a server on the
    user's own machine: it accepts any key, costs nothing per token, and its model takes
    images only when its name marks it as a vision model. default_model: the model meant
    when none is named: a cloud provider's is what the default choice from the environment
    picks (cloud providers are tried in this table's order); a stand-in's is its name in a
    spec that gives none (a model provider's spec must name one). limits: rate limits
    assumed on its own endpoint (a first paid tier for the cloud providers), not applied
    when another base URL is given. timeout_s: per request, s. image_limit: the provider's
    limit on one image (None: none known). images: a stand-in's fixed answer on images
    (None: by the model's name, see image_support). max_completion_tokens: its own endpoint
    reads max_completion_tokens (OpenAI's current name) rather than max_tokens. in_spec:
    whether "<name>[:<model>]" is a spec; False for the controls, which a spec names by
    themselves ("null", "near-miss").
    """

    name: str
    kind: BackendKind
    api: ProviderApi | None = None
    base_url: str | None = None
    key_envs: tuple[str, ...] = ()
    local: bool = False
    default_model: str | None = None
    limits: RateLimits = _NO_LIMITS
    timeout_s: float = _CLOUD_TIMEOUT_S
    image_limit: ImageLimit | None = None
    images: ImageSupport | None = None
    max_completion_tokens: bool = False
    in_spec: bool = True

    def __post_init__(self) -> None:
        if self.is_model != (self.api is not None and self.base_url is not None):
            raise ValueError(
                f"provider {self.name!r}: a model's provider has an api and a base URL, a "
                "stand-in neither"
            )

    @property
    def is_model(self) -> bool:
        """Whether a language model answers (not a stand-in)."""
        return self.kind == "model"

    @property
    def key_required(self) -> bool:
        """Whether a call needs an API key: a cloud provider's does; a local server
        accepts any key and a stand-in calls nothing."""
        return self.is_model and not self.local

    @property
    def priced(self) -> bool:
        """Whether its tokens have a price: a cloud provider's do; a local server's and a
        stand-in's cost nothing per token (the machine's cost is not counted)."""
        return self.is_model and not self.local

    def image_support(self, model: str) -> ImageSupport:
        """Whether this provider's model takes images: a stand-in as it declares (images,
        whatever the model); a model unless its name is a known text-only one; a local
        server's model only when its name marks it as a vision model."""
        if self.images is not None:
            return self.images
        name = model.lower()
        if any(name.startswith(p) for p in TEXT_ONLY_MODELS):
            return ImageSupport(
                "no",
                reason=f"{self.name}:{model} is a text-only model; use a vision model (e.g. "
                "openai:gpt-4o, anthropic:claude-sonnet-4-5, ollama:llava) or --vision none",
            )
        if self.local and not any(m in name for m in VISION_MARKERS):
            return ImageSupport(
                "no",
                reason=f"{self.name}:{model} is not known to take images (a local model counts "
                f"as a vision model when its name contains one of: {', '.join(VISION_MARKERS)}); "
                "serve a vision model or use --vision none",
            )
        return ImageSupport("yes", self.image_limit)


def _local(name: str, base_url: str, key_envs: tuple[str, ...], limits: RateLimits) -> Provider:
    """A local OpenAI-compatible server."""
    return Provider(
        name,
        "model",
        "openai",
        base_url,
        key_envs,
        local=True,
        limits=limits,
        timeout_s=_LOCAL_TIMEOUT_S,
        image_limit=OPENAI_LIMIT,
    )


PROVIDERS: Mapping[str, Provider] = {
    p.name: p
    for p in (
        Provider(
            "openai",
            "model",
            "openai",
            "https://api.openai.com/v1",
            ("OPENAI_API_KEY",),
            default_model="gpt-4o",
            limits=RateLimits(requests_per_minute=500, tokens_per_minute=30_000),
            image_limit=OPENAI_LIMIT,
            max_completion_tokens=True,
        ),
        Provider(
            "anthropic",
            "model",
            "anthropic",
            "https://api.anthropic.com",
            ("ANTHROPIC_API_KEY",),
            default_model="claude-sonnet-4-5",
            limits=RateLimits(requests_per_minute=50, tokens_per_minute=30_000),
            image_limit=ANTHROPIC_LIMIT,
        ),
        Provider(
            "gemini",
            "model",
            "openai",
            "https://generativelanguage.googleapis.com/v1beta/openai/",
            ("GEMINI_API_KEY", "GOOGLE_API_KEY"),
            default_model="gemini-2.5-pro",
            limits=RateLimits(requests_per_minute=150, tokens_per_minute=2_000_000),
            image_limit=OPENAI_LIMIT,
        ),
        _local("ollama", "http://localhost:11434/v1", (), _ONE_AT_A_TIME),
        _local("vllm", "http://localhost:8000/v1", ("VLLM_API_KEY",), _NO_LIMITS),
        _local("llamacpp", "http://localhost:8080/v1", ("LLAMA_API_KEY",), _ONE_AT_A_TIME),
        _local("lmstudio", "http://localhost:1234/v1", (), _ONE_AT_A_TIME),
        Provider(
            "scripted",
            "scripted",
            default_model="scripted",
            images=ImageSupport(
                "no", reason="scripted replies stand in for a text model and read no images"
            ),
        ),
        Provider("reference", "reference", default_model="policy", images=ImageSupport("ignored")),
        Provider("control", "control", images=ImageSupport("ignored"), in_spec=False),
    )
}
"""Every provider by name. The cloud providers come first, in the order the default
choice tries them; the local servers answer one request at a time except vLLM, which
batches."""


def get_provider(name: str) -> Provider:
    """The provider called name; LLMConfigError names the valid ones."""
    try:
        return PROVIDERS[name]
    except KeyError:
        raise LLMConfigError(
            f"unknown provider {name!r}; valid providers: {', '.join(PROVIDERS)}"
        ) from None


def model_image_support(provider: str, model: str) -> ImageSupport:
    """Whether provider:model takes images (Provider.image_support)."""
    return get_provider(provider).image_support(model)


def find_api_key(provider: Provider, env: Mapping[str, str]) -> str | None:
    """The first non-empty key among provider.key_envs, or None."""
    for var in provider.key_envs:
        value = env.get(var, "").strip()
        if value:
            return value
    return None
