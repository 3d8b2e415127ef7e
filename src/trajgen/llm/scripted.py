"""Stand-ins for a model: replies given in advance, and a task's reference policy."""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable, Sequence

from trajgen.llm.errors import ScriptExhaustedError
from trajgen.llm.providers import PROVIDERS
from trajgen.llm.tokens import estimate_tokens
from trajgen.llm.types import BackendKind, Completion, GenerationParams, Message, Usage

__all__ = ["ControlLLM", "ReferenceLLM", "ReplyFn", "ScriptedLLM"]

ReplyFn = Callable[[Sequence[Message]], str]


class ScriptedLLM:
    """Returns the given replies in order; a callable reply is called with the messages.

    Usage is estimated from text length (estimate_tokens) so token budgets can be
    exercised. Asking past the last reply raises ScriptExhaustedError. calls holds
    every request received, in order. It takes no images (image_support "no"): a
    test that needs image input goes through a stand-in HTTP endpoint instead.
    """

    provider = "scripted"
    kind: BackendKind = PROVIDERS[provider].kind
    image_support = PROVIDERS[provider].image_support("")

    def __init__(self, replies: Iterable[str | ReplyFn], *, model: str = "scripted") -> None:
        self._replies = list(replies)
        self._model = model
        self._next = 0
        self.calls: list[tuple[Message, ...]] = []

    @property
    def model(self) -> str:
        return self._model

    @property
    def name(self) -> str:
        return "scripted" if self._model == "scripted" else f"scripted:{self._model}"

    @property
    def remaining(self) -> int:
        return len(self._replies) - self._next

    def complete(self, messages: Sequence[Message], *, params: GenerationParams) -> Completion:
        t0 = time.perf_counter()
        self.calls.append(tuple(messages))
        if self._next >= len(self._replies):
            raise ScriptExhaustedError(
                f"scripted backend has no reply left: it was given {len(self._replies)} "
                f"and this is request {self._next + 1}"
            )
        reply = self._replies[self._next]
        self._next += 1
        text = reply if isinstance(reply, str) else reply(messages)
        return Completion(
            text=text,
            usage=Usage(
                prompt_tokens=sum(estimate_tokens(m.content) for m in messages),
                completion_tokens=estimate_tokens(text),
            ),
            latency_s=time.perf_counter() - t0,
            provider=self.provider,
            model=self._model,
            stop_reason="stop",
        )


class ReferenceLLM:
    """A task's scripted reference policy behind the LLM interface. It is not an LLM.

    policy(messages) -> reply text, written in the format a model would use. Usage is
    all zeros (no model is called). policy_name names the policy (e.g. the task id).
    Images are accepted and ignored (image_support "ignored"): the policy reads only the
    printed text, so a vision variant still runs end to end with it as a control.
    """

    provider = "reference"
    kind: BackendKind = PROVIDERS[provider].kind
    image_support = PROVIDERS[provider].image_support("")

    def __init__(self, policy: ReplyFn, *, policy_name: str = "policy") -> None:
        self._policy = policy
        self._model = policy_name

    @property
    def model(self) -> str:
        return self._model

    @property
    def name(self) -> str:
        return f"reference:{self._model} (scripted reference policy, not an LLM)"

    def complete(self, messages: Sequence[Message], *, params: GenerationParams) -> Completion:
        t0 = time.perf_counter()
        text = self._policy(messages)
        if not isinstance(text, str):
            raise TypeError(
                f"reference policy {self._model!r} returned {type(text).__name__}, expected str"
            )
        return Completion(
            text=text,
            usage=Usage(),
            latency_s=time.perf_counter() - t0,
            provider=self.provider,
            model=self._model,
            stop_reason="stop",
        )


class ControlLLM(ReferenceLLM):
    """A control policy behind the LLM interface ("null", "near-miss"): scripted to fail,
    to show that a verdict carries information. It is not an LLM and never counts as one."""

    provider = "control"
    kind: BackendKind = PROVIDERS[provider].kind
    image_support = PROVIDERS[provider].image_support("")

    @property
    def name(self) -> str:
        return f"control:{self._model} (control policy, not an LLM)"
