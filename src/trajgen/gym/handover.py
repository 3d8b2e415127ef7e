"""The hand-over between an episode's loop and a Gymnasium policy.

The episode runs unchanged (trajgen.wiring.run_parts) in a thread of its own; the model
it talks to is a PolicyLLM, whose complete() hands the request to the environment and
blocks until step() brings the policy's reply. One Handover per episode carries the
requests one way and the replies the other; EpisodeThread runs the episodes of one
environment, one after another, in one thread (so that the sandbox's pre-started worker
serves the next episode, and dies with the thread).
"""

from __future__ import annotations

import queue
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

from trajgen.agent import EpisodeRecord
from trajgen.errors import HarnessError
from trajgen.llm import (
    BackendKind,
    Completion,
    GenerationParams,
    ImageSupport,
    LLMError,
    Message,
    Usage,
    parse_spec,
)
from trajgen.llm.tokens import estimate_tokens
from trajgen.sandbox import discard_spare
from trajgen.tasks import Task
from trajgen.wiring import EpisodeParts, RunOptions, run_parts

__all__ = [
    "Ended",
    "EpisodeInterrupted",
    "EpisodeThread",
    "Failed",
    "Handover",
    "HandoverTimeoutError",
    "Phase",
    "PolicyIdentity",
    "PolicyLLM",
    "PolicyTimeoutError",
    "Request",
    "Stopped",
    "policy_identity",
]

Phase = Literal["plan", "judge", "summary"]
"""What a request asks for. plan: the next reply of an attempt's conversation. judge: the
success-detection verdict (a conversation of its own). summary: what went wrong in a
failed attempt, for the re-plan."""


@dataclass(frozen=True)
class Request:
    """The loop asks the policy. messages: exactly what a model would be sent. params:
    the sampling settings a model would get (the response cache's key holds them).
    attempt: 0-based. index: the request's place in the episode, 0-based."""

    phase: Phase
    messages: tuple[Message, ...]
    params: GenerationParams
    attempt: int
    index: int


@dataclass(frozen=True)
class Ended:
    """The episode finished. record_path: where its record was written (None: kept
    nowhere). policy_timed_out: it ended because the policy gave no reply in time."""

    record: EpisodeRecord
    record_path: Path | None
    policy_timed_out: bool


@dataclass(frozen=True)
class Failed:
    """The episode raised error (its record, when it had begun, is written)."""

    error: BaseException


@dataclass(frozen=True)
class Stopped:
    """The episode ended as interrupted, as asked (reset or close)."""


Event = Request | Ended | Failed | Stopped


class EpisodeInterrupted(KeyboardInterrupt):
    """Raised in the episode's thread when reset() or close() ends an episode before it
    finished: the loop records it as it records Ctrl-C (end reason "interrupted")."""


class PolicyTimeoutError(LLMError):
    """The policy gave no reply within the episode's time budget (max_model_s)."""


class HandoverTimeoutError(HarnessError, TimeoutError):
    """The episode sent no request and did not end within the time it was given."""


@dataclass(frozen=True)
class PolicyIdentity:
    """Who the policy is, for the record: provider and model as the record names them,
    and its kind (a model, or a stand-in labelled as one)."""

    provider: str
    model: str
    kind: BackendKind


def policy_identity(llm: str | None, task: Task, method: str) -> PolicyIdentity:
    """The policy named by the spec's llm field. None: an unnamed policy ("gym:policy",
    counted as a model). "reference" and the controls are named as trajgen.run names
    them, so that their records say what they are."""
    if llm is None:
        return PolicyIdentity("gym", "policy", "model")
    spec = parse_spec(llm)
    if spec.kind == "reference":
        default = task.id if method == "zero_shot" else f"{task.id}/{method}"
        return PolicyIdentity(
            "reference", default if spec.model == "policy" else spec.model, "reference"
        )
    if spec.kind == "control":
        return PolicyIdentity("control", f"{spec.model}/{task.id}", "control")
    return PolicyIdentity(spec.provider, spec.model, spec.kind)


class Handover:
    """One episode's requests to the policy and its replies, one at a time.

    budget_s: the episode's time budget (max_model_s), which the policy's replies use up as
    they take time, as a model's latency does; the loop's wait for a reply ends when it is
    spent (PolicyTimeoutError, the episode ends as llm_error)."""

    def __init__(self, budget_s: float) -> None:
        self._events: queue.Queue[Event] = queue.Queue()
        self._replies: queue.Queue[str | None] = queue.Queue()
        self._cancelled = threading.Event()
        self.waited_s = 0.0
        self.budget_s = budget_s
        self.timed_out = False
        self._requests = 0
        self._attempt = 0
        self._last: Phase | None = None

    def remaining_s(self) -> float:
        """s left of the episode's time budget for the policy's replies (>= 0)."""
        return max(0.0, self.budget_s - self.waited_s)

    # --- the episode's side ---------------------------------------------------------
    def ask(self, phase: Phase, messages: Sequence[Message], params: GenerationParams) -> str:
        """The policy's reply to messages; EpisodeInterrupted when the episode is being
        stopped, PolicyTimeoutError when no reply came within the time budget."""
        if self._cancelled.is_set():
            raise EpisodeInterrupted("reset() or close() ended the episode")
        if phase == "plan" and self._last == "judge":
            phase = "summary"  # after a verdict the loop asks only for the re-plan's summary
        elif phase == "plan" and self._last == "summary":
            self._attempt += 1
        self._last = phase
        self._events.put(Request(phase, tuple(messages), params, self._attempt, self._requests))
        self._requests += 1
        t0 = time.monotonic()
        try:
            reply = self._replies.get(timeout=self.remaining_s())
        except queue.Empty:
            self.timed_out = True
            raise PolicyTimeoutError(
                f"the policy gave no reply within the episode's time budget "
                f"(max_model_s = {self.budget_s:g} s)"
            ) from None
        finally:
            self.waited_s += time.monotonic() - t0
        if reply is None:
            raise EpisodeInterrupted("reset() or close() ended the episode")
        return reply

    def finish(self, event: Ended | Failed | Stopped) -> None:
        self._events.put(event)

    # --- the environment's side -----------------------------------------------------
    def answer(self, reply: str) -> None:
        self._replies.put(reply)

    def next_event(self, timeout_s: float) -> Event:
        """The loop's next request or the episode's end; HandoverTimeoutError after
        timeout_s s without either."""
        try:
            return self._events.get(timeout=timeout_s)
        except queue.Empty:
            raise HandoverTimeoutError(
                f"the episode neither asked the policy nor ended within {timeout_s:.0f} s"
            ) from None

    def cancel(self) -> None:
        """Stop the episode at its next request (or the one it waits on)."""
        self._cancelled.set()
        self._replies.put(None)


class PolicyLLM:
    """The LLM an episode talks to: each request goes to the policy through handover,
    tagged with phase (plan for the model's conversation, judge for the verdict). It takes
    images (the policy gets them in its observation). Usage: none for a stand-in's label
    (as the stand-ins report), else estimated from the text (the policy reports none), so
    that the token budget applies."""

    image_support = ImageSupport("yes")

    def __init__(self, identity: PolicyIdentity, handover: Handover, phase: Phase) -> None:
        self._identity = identity
        self._handover = handover
        self._phase: Phase = phase

    @property
    def name(self) -> str:
        return f"{self.provider}:{self.model}"

    @property
    def provider(self) -> str:
        return self._identity.provider

    @property
    def model(self) -> str:
        return self._identity.model

    @property
    def kind(self) -> BackendKind:
        return self._identity.kind

    def complete(self, messages: Sequence[Message], *, params: GenerationParams) -> Completion:
        t0 = time.perf_counter()
        text = self._handover.ask(self._phase, messages, params)
        usage = Usage()
        if self.kind not in ("reference", "control"):
            usage = Usage(
                prompt_tokens=sum(estimate_tokens(m.content) for m in messages),
                completion_tokens=estimate_tokens(text),
            )
        return Completion(
            text=text,
            usage=usage,
            latency_s=time.perf_counter() - t0,
            provider=self.provider,
            model=self.model,
            stop_reason="stop",
        )


@dataclass(frozen=True)
class _Job:
    parts: EpisodeParts
    handover: Handover
    run_id: str
    record_path: Path | None


class EpisodeThread:
    """Runs an environment's episodes, one at a time, in one daemon thread; stop() ends
    it (after the episode it runs, which the caller has stopped) and, with it, the
    sandbox worker it kept ready."""

    def __init__(self) -> None:
        self._jobs: queue.Queue[_Job | None] = queue.Queue()
        self._thread: threading.Thread | None = None

    def submit(
        self, parts: EpisodeParts, handover: Handover, run_id: str, record_path: Path | None
    ) -> None:
        if self._thread is None:
            self._thread = threading.Thread(
                target=self._serve, name="trajgen-gym-episode", daemon=True
            )
            self._thread.start()
        self._jobs.put(_Job(parts, handover, run_id, record_path))

    def _serve(self) -> None:
        try:
            while (job := self._jobs.get()) is not None:
                _run(job)
        finally:
            discard_spare()

    def stop(self, timeout_s: float) -> bool:
        """End the thread; whether it ended within timeout_s s."""
        if self._thread is None:
            return True
        self._jobs.put(None)
        if self._thread is threading.current_thread():
            return False  # collected in its own thread: it ends after this episode
        self._thread.join(timeout_s)
        alive = self._thread.is_alive()
        if not alive:
            self._thread = None
        return not alive


def _run(job: _Job) -> None:
    handover = job.handover
    try:
        record = run_parts(job.parts, RunOptions(run_id=job.run_id))
    except EpisodeInterrupted:
        handover.finish(Stopped())
    except BaseException as exc:  # the environment raises it from step or reset
        handover.finish(Failed(exc))
    else:
        handover.finish(Ended(record, job.record_path, handover.timed_out))
