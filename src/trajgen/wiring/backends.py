"""Which backend answers an episode: a model from a spec, or a stand-in built per task
(the scripted reference, a control, the table-only judge). trajgen.wiring.assemble
resolves an episode's backend with these.

What a backend is (model, reference, control, scripted) is carried by the backend
itself (LLM.kind); records and rows read it from there.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence

from rich.console import Console
from rich.logging import RichHandler

from trajgen.agent.nomodel import NoModelError, no_model_help
from trajgen.errors import InvalidValueError
from trajgen.llm import (
    LLM,
    BackendKind,
    ControlLLM,
    Message,
    ReferenceLLM,
    parse_spec,
)
from trajgen.tasks import Task
from trajgen.tasks.controls import control_policy
from trajgen.text import shown
from trajgen.wiring.methods import Method, get_method

__all__ = [
    "FRAMES_JUDGE_REPLY",
    "NO_DETECTION_LABEL",
    "REFERENCE_JUDGE_REPLY",
    "TABLE_JUDGE_LABEL",
    "backend_line",
    "control_llm",
    "no_detection_llm",
    "reference_llm",
    "show_retries",
    "spec_kind",
    "table_judge_llm",
]

REFERENCE_JUDGE_REPLY = (
    "[scripted reference policy, not a language model] This task has no table-only judge; "
    "the scripted reference reports completion.\n```python\ntask_completed()\n```"
)
TABLE_JUDGE_LABEL = "[table-only scripted judge, not a language model]"
FRAMES_JUDGE_REPLY = (
    "[scripted reference policy, not a language model] No scripted judge reads camera "
    "frames and this message has no track table; the scripted reference reports "
    "completion.\n```python\ntask_completed()\n```"
)


NO_DETECTION_LABEL = "[no success detection in this method; nobody judged]"
NO_DETECTION_REPLY = (
    f"{NO_DETECTION_LABEL} The attempt ends where the program called task_completed()."
    "\n```python\ntask_completed()\n```"
)


def no_detection_llm() -> ReferenceLLM:
    """The stand-in that ends an attempt of a method without success detection (the
    paper's Code as Policies): it answers the detection message with task_completed(),
    labelled, at no tokens; the record then holds no model verdict."""
    return ReferenceLLM(lambda messages: NO_DETECTION_REPLY, policy_name="no-success-detection")


def reference_llm(task: Task, method: Method | None = None) -> ReferenceLLM:
    """The task's scripted reference policy for method (default: the paper's zero-shot
    prompt) behind the LLM interface. It is not a language model."""
    chosen = method or get_method("zero_shot")
    if task.reference is None:
        raise NoModelError(no_model_help(task.instruction))
    policy = chosen.reference(task)
    if policy is None:
        raise InvalidValueError(
            f"method {chosen.name!r} has no scripted reference for task {task.id!r}; give a "
            "language model (e.g. --llm openai:gpt-4o)"
        )
    name = task.id if chosen.name == "zero_shot" else f"{task.id}/{chosen.name}"
    return ReferenceLLM(policy, policy_name=name)


def control_llm(task: Task, name: str) -> ControlLLM:
    """The control `name` (trajgen.tasks.controls.CONTROLS) for task behind the LLM
    interface. It is not a language model."""
    return ControlLLM(control_policy(name, task.id), policy_name=f"{name}/{task.id}")


def table_judge_llm(task: Task, judge_mode: str = "tracks") -> ReferenceLLM:
    """The task's table-only judge behind the LLM interface: it reads only the
    judge's conversation (its own, every message of it) and answers task_completed() or
    task_failed().
    In judge mode "frames" that message has no table and it cannot judge: it reports
    completion, labelled as such (no scripted judge reads images)."""
    judge = task.table_judge

    def reply(messages: Sequence[Message]) -> str:
        if judge_mode == "frames":
            return FRAMES_JUDGE_REPLY
        if judge is None:
            return REFERENCE_JUDGE_REPLY
        ok = judge("\n\n".join(m.content for m in messages))
        verdict = "task_completed()" if ok else "task_failed()"
        return (
            f"{TABLE_JUDGE_LABEL} The task's table-only judge read the track table and "
            f"found the criterion {'met' if ok else 'not met'}.\n```python\n{verdict}\n```"
        )

    return ReferenceLLM(reply, policy_name=f"{task.id}/table-judge")


def spec_kind(spec: str) -> BackendKind:
    """The kind of backend a spec names (for a row written before any backend could be
    built, e.g. a crashed episode); a built backend says it itself (LLM.kind)."""
    return parse_spec(spec).kind


def backend_line(model: LLM | None) -> str:
    """Which backend, model and endpoint an episode talks to, in one line."""
    if model is None:
        return "backend: scripted reference policy (not a language model; no endpoint)"
    url = getattr(model, "base_url", None) or getattr(
        getattr(model, "inner", None), "base_url", None
    )
    where = f", endpoint: {url}" if url else ""
    return f"backend: {model.provider}, model: {model.model}{where}"


def _shown_filter(record: logging.LogRecord) -> bool:
    """A log record's message with its control characters escaped (an endpoint's error
    text is not the terminal's to obey)."""
    record.msg, record.args = shown(record.getMessage()), None
    return True


def show_retries(console: Console) -> None:
    """Print the backends' retry warnings ("HTTP 500 ...; retry 1 of 4 in 1.0 s") on console."""
    logger = logging.getLogger("trajgen.llm")
    for old in [h for h in logger.handlers if isinstance(h, RichHandler)]:
        logger.removeHandler(old)  # an earlier command's console (tests run several)
    handler = RichHandler(console=console, show_time=False, show_path=False, markup=False)
    handler.setLevel(logging.WARNING)
    handler.addFilter(_shown_filter)
    logger.addHandler(handler)
    logger.propagate = False
