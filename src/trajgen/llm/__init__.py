"""Language-model backends behind one interface (messages in; text, usage, timing out),
and the on-disk response cache that makes episodes replayable offline."""

from trajgen.llm.anthropic_backend import AnthropicLLM
from trajgen.llm.cache import (
    CACHE_MODES,
    CacheEntry,
    CacheMode,
    ResponseCache,
    as_cache_mode,
    request_key,
)
from trajgen.llm.caching import CachedLLM, ReplayLLM
from trajgen.llm.errors import (
    CacheMissError,
    LLMAuthError,
    LLMConfigError,
    LLMError,
    LLMUnavailableError,
    ModelNotFoundError,
    ScriptExhaustedError,
)
from trajgen.llm.factory import (
    CONTROLS,
    BackendSpec,
    DefaultChoice,
    choose_default_llm,
    make_llm,
    parse_spec,
)
from trajgen.llm.images import (
    DETAILS,
    Detail,
    ImageLimit,
    ImagePart,
    ImageSupport,
    encode_png,
    fit_image,
    image_support,
)
from trajgen.llm.limits import CallSettings, RateLimits, SharedLimiter
from trajgen.llm.openai_backend import OpenAICompatLLM
from trajgen.llm.providers import PROVIDERS, Provider, get_provider, model_image_support
from trajgen.llm.retry import RetryPolicy
from trajgen.llm.scripted import ControlLLM, ReferenceLLM, ReplyFn, ScriptedLLM
from trajgen.llm.types import (
    BACKEND_KINDS,
    LLM,
    ROLES,
    BackendKind,
    Completion,
    GenerationParams,
    Message,
    Role,
    Usage,
)

__all__ = [
    "BACKEND_KINDS",
    "CACHE_MODES",
    "CONTROLS",
    "DETAILS",
    "LLM",
    "PROVIDERS",
    "ROLES",
    "AnthropicLLM",
    "BackendKind",
    "BackendSpec",
    "CacheEntry",
    "CacheMissError",
    "CacheMode",
    "CachedLLM",
    "CallSettings",
    "Completion",
    "ControlLLM",
    "DefaultChoice",
    "Detail",
    "GenerationParams",
    "ImageLimit",
    "ImagePart",
    "ImageSupport",
    "LLMAuthError",
    "LLMConfigError",
    "LLMError",
    "LLMUnavailableError",
    "Message",
    "ModelNotFoundError",
    "OpenAICompatLLM",
    "Provider",
    "RateLimits",
    "ReferenceLLM",
    "ReplayLLM",
    "ReplyFn",
    "ResponseCache",
    "RetryPolicy",
    "Role",
    "ScriptExhaustedError",
    "ScriptedLLM",
    "SharedLimiter",
    "Usage",
    "as_cache_mode",
    "choose_default_llm",
    "encode_png",
    "fit_image",
    "get_provider",
    "image_support",
    "make_llm",
    "model_image_support",
    "parse_spec",
    "request_key",
]
