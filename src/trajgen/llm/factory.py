"""Build a backend from a spec string such as "openai:gpt-4o" or "replay:ollama:llama3.1"."""

from __future__ import annotations

import importlib.util
import os
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, replace
from typing import Literal

from trajgen.llm.anthropic_backend import AnthropicLLM
from trajgen.llm.cache import ResponseCache
from trajgen.llm.caching import CachedLLM, ReplayLLM
from trajgen.llm.errors import LLMConfigError
from trajgen.llm.limits import CallSettings, RateLimits, SharedLimiter
from trajgen.llm.openai_backend import OpenAICompatLLM
from trajgen.llm.providers import PROVIDERS, Provider, find_api_key, get_provider
from trajgen.llm.retry import RetryPolicy
from trajgen.llm.scripted import ReferenceLLM, ReplyFn, ScriptedLLM
from trajgen.llm.types import LLM, BackendKind

__all__ = [
    "CONTROLS",
    "BackendSpec",
    "Control",
    "DefaultChoice",
    "choose_default_llm",
    "make_llm",
    "parse_spec",
]

Control = Literal["null", "near-miss"]
CONTROLS: tuple[Control, ...] = ("null", "near-miss")
"""The control policies, by the names `--llm` selects them with; built per task by the
episode (trajgen.tasks.controls), never a model."""
SPEC_FORMS = "; ".join(
    (
        "<provider>:<model> with provider one of "
        + ", ".join(p.name for p in PROVIDERS.values() if p.is_model),
        *(p.name for p in PROVIDERS.values() if p.in_spec and not p.is_model),
        "replay:<provider>:<model>",
        "the controls " + ", ".join(CONTROLS),
    )
)


@dataclass(frozen=True)
class BackendSpec:
    """A parsed spec. provider: a name in PROVIDERS ("control": then model is the
    control's name, one of CONTROLS). model: the model id (may itself contain ':', e.g.
    "llama3.1:8b"). replay: answer from the cache only."""

    provider: str
    model: str
    replay: bool = False

    @property
    def kind(self) -> BackendKind:
        """What answers: the provider's kind (a model, or which stand-in)."""
        return get_provider(self.provider).kind

    @property
    def text(self) -> str:
        base = f"{self.provider}:{self.model}"
        return f"replay:{base}" if self.replay else base


def parse_spec(spec: str) -> BackendSpec:
    """Parse "provider:model", "scripted[:name]", "reference[:name]" or "replay:<spec>"."""
    text = spec.strip()
    replay = False
    if text.startswith("replay:"):
        replay, text = True, text[len("replay:") :]
    name, _, model = text.partition(":")
    if text in CONTROLS and not replay:
        return BackendSpec("control", text)
    provider = PROVIDERS.get(name)
    if provider is None or not provider.in_spec:
        raise LLMConfigError(f"unknown backend {spec!r}; valid forms: {SPEC_FORMS}")
    if not provider.is_model:
        return BackendSpec(name, model or provider.default_model or name, replay)
    if not model:
        raise LLMConfigError(
            f"backend {spec!r} names no model; write {name}:<model>, e.g. "
            f"{name}:{provider.default_model or 'llama3.1'}"
        )
    return BackendSpec(name, model, replay)


def make_llm(
    spec: str,
    *,
    cache: ResponseCache | None = None,
    base_url: str | None = None,
    replies: Iterable[str | ReplyFn] | None = None,
    policy: ReplyFn | None = None,
    retry: RetryPolicy | None = None,
    timeout_s: float | None = None,
    env: Mapping[str, str] | None = None,
    calls: CallSettings | None = None,
) -> LLM:
    """The backend for spec, behind the response cache when one is given.

    cache: None or mode "off" = every call is live; "record" = hits answered, misses
    recorded; "replay" = answered from the cache only, so no client is even built (no
    key needed, no socket opened). base_url: overrides the provider's endpoint (any
    OpenAI-compatible server). replies: for "scripted". policy: for "reference" (the
    task's scripted reference policy, policy(messages) -> str). retry: backoff policy
    for live calls. timeout_s: per request, s (default: calls.timeout_s, else the
    provider's). env: where API keys are read (default os.environ). calls: timeout and
    rate-limit overrides and the file where limits are shared (see CallSettings); the
    provider's limits apply only to its own endpoint (not with base_url). Raises
    LLMConfigError naming what would be valid.
    """
    parsed = parse_spec(spec)
    use_cache = cache is not None and cache.mode != "off"
    if parsed.replay or (cache is not None and cache.mode == "replay"):
        if cache is None or cache.mode == "off":
            raise LLMConfigError(
                f"backend {spec!r} replays recorded replies and needs a response cache "
                "(a directory of recordings) in mode 'replay'"
            )
        return ReplayLLM(parsed.provider, parsed.model, cache)
    settings = calls or CallSettings()
    if timeout_s is not None:
        settings = replace(settings, timeout_s=timeout_s)
    if retry is None:
        retry = RetryPolicy() if settings.max_retries is None else RetryPolicy(settings.max_retries)
    inner = _live(parsed, base_url, replies, policy, retry, settings, env)
    return CachedLLM(inner, cache) if use_cache and cache is not None else inner


def _live(
    parsed: BackendSpec,
    base_url: str | None,
    replies: Iterable[str | ReplyFn] | None,
    policy: ReplyFn | None,
    retry: RetryPolicy,
    calls: CallSettings,
    env: Mapping[str, str] | None,
) -> LLM:
    provider = get_provider(parsed.provider)
    if provider.kind == "scripted":
        if replies is None:
            raise LLMConfigError(
                "backend 'scripted' needs its replies: make_llm(..., replies=[...])"
            )
        return ScriptedLLM(replies, model=parsed.model)
    if provider.kind == "control":
        raise LLMConfigError(
            f"the control {parsed.model!r} is built per task by the episode, not here: "
            f"run_episode(task, {parsed.model!r}) or --llm " + parsed.model
        )
    if provider.kind == "reference":
        if policy is None:
            raise LLMConfigError(
                "backend 'reference' needs the task's reference policy: "
                "make_llm('reference', policy=...) (the task suite provides one per task)"
            )
        return ReferenceLLM(policy, policy_name=parsed.model)
    return _model(provider, parsed, base_url, retry, calls, env)


def _model(
    provider: Provider,
    parsed: BackendSpec,
    base_url: str | None,
    retry: RetryPolicy,
    calls: CallSettings,
    env: Mapping[str, str] | None,
) -> LLM:
    """The live backend of a language model's provider."""
    environ = os.environ if env is None else env
    key = find_api_key(provider, environ)
    names = " or ".join(provider.key_envs)
    if key is None and provider.key_required:
        raise LLMConfigError(
            f"backend {parsed.text!r} needs an API key: set {names} "
            "(or run without --llm to use the scripted reference policy)"
        )
    hint = f"Set {names} to a valid key." if provider.key_envs else "Check the server's auth."
    url = base_url or provider.base_url
    assert url is not None  # a model's provider has its endpoint (Provider.__post_init__)
    timeout_s = calls.timeout_s or provider.timeout_s
    limiter = _limiter(provider, parsed, url, base_url is None, calls, timeout_s, retry)
    if provider.api == "anthropic":
        assert key is not None
        return AnthropicLLM(
            model=parsed.model,
            base_url=url,
            api_key=key,
            key_hint=hint,
            retry=retry,
            timeout_s=timeout_s,
            limiter=limiter,
        )
    return OpenAICompatLLM(
        provider=parsed.provider,
        model=parsed.model,
        base_url=url,
        api_key=key,
        key_hint=hint,
        retry=retry,
        timeout_s=timeout_s,
        use_max_completion_tokens=provider.max_completion_tokens and base_url is None,
        limiter=limiter,
    )


def _limiter(
    provider: Provider,
    parsed: BackendSpec,
    url: str,
    own_endpoint: bool,
    calls: CallSettings,
    timeout_s: float,
    retry: RetryPolicy,
) -> SharedLimiter | None:
    """The limiter of a live backend, or None when it has no limits."""
    limits = calls.limits(provider.limits if own_endpoint else RateLimits())
    if limits.unlimited:
        return None
    stale_s = timeout_s + retry.max_delay_s + 60.0
    key = f"{parsed.provider}:{parsed.model}@{url}"
    return SharedLimiter(calls.limits_file, key, limits, stale_s=stale_s)


@dataclass(frozen=True)
class DefaultChoice:
    """The backend picked from the environment and why (for the user to read)."""

    spec: str
    reason: str

    @property
    def is_reference(self) -> bool:
        return parse_spec(self.spec).kind == "reference"


def choose_default_llm(env: Mapping[str, str] | None = None) -> DefaultChoice:
    """Pick a backend when none is given: TRAJGEN_LLM, else the first cloud provider in
    PROVIDERS (openai, anthropic, gemini) whose key is set and whose SDK is installed,
    else the scripted reference policy."""
    environ = os.environ if env is None else env
    chosen = environ.get("TRAJGEN_LLM", "").strip()
    if chosen:
        parse_spec(chosen)
        return DefaultChoice(chosen, f"TRAJGEN_LLM is set to {chosen!r}")
    looked: list[str] = []
    for provider in PROVIDERS.values():
        if not provider.key_required or provider.default_model is None:
            continue
        looked.extend(provider.key_envs)
        var = next((v for v in provider.key_envs if environ.get(v, "").strip()), None)
        if var is None or provider.api is None or importlib.util.find_spec(provider.api) is None:
            continue
        spec = f"{provider.name}:{provider.default_model}"
        return DefaultChoice(spec, f"{var} is set, so using {spec}")
    return DefaultChoice(
        "reference",
        f"no API key found ({', '.join(looked)} are unset) and TRAJGEN_LLM is unset: using "
        "the task's scripted reference policy, which is not an LLM",
    )
