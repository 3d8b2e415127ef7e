"""Methods: what the model is prompted with and which functions its code may call.

The paper's method is "zero_shot": the task-agnostic prompt and the five
functions. A baseline (e.g. a Code-as-Policies-style prompt with motion
primitives) is another Method: its own prompts and its own API built on the
same environment, run by the same loop, sandbox and success checks.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Protocol

from trajgen.agent.prompting import VariantPrompts
from trajgen.agent.protocols import LoopPrompts
from trajgen.baselines.method import CAP_METHODS
from trajgen.environments import ToolEnvironment
from trajgen.errors import UnknownNameError
from trajgen.prompts import PromptVariant, RobotFacts, api_tools, bind
from trajgen.tasks import ReferencePolicy, Task

__all__ = ["METHODS", "Method", "ZeroShot", "get_method"]


class Method(Protocol):
    """name: how results refer to it. success_detection: whether the model judges each
    attempt (False: the attempt ends at task_completed(), with no verdict)."""

    @property
    def name(self) -> str: ...

    @property
    def success_detection(self) -> bool: ...

    def prompts(self, variant: PromptVariant, facts: RobotFacts) -> LoopPrompts:
        """The loop's texts (system prompt, feedback, success detection, summary)."""
        ...

    def api(self, env: ToolEnvironment, variant: PromptVariant) -> Mapping[str, Callable[..., Any]]:
        """The functions the model's code may call, by the names it calls them (handlers
        run in the host)."""
        ...

    def reference(self, task: Task) -> ReferencePolicy | None:
        """The scripted reference policy written for this method's prompt and API (not a
        language model), or None when there is none for this task."""
        ...


@dataclass(frozen=True)
class ZeroShot:
    """The paper's method: the task-agnostic prompt and its five functions."""

    name: str = "zero_shot"
    success_detection: bool = True

    def prompts(self, variant: PromptVariant, facts: RobotFacts) -> LoopPrompts:
        return VariantPrompts(variant, facts)

    def api(self, env: ToolEnvironment, variant: PromptVariant) -> Mapping[str, Callable[..., Any]]:
        return bind(api_tools(variant), env)

    def reference(self, task: Task) -> ReferencePolicy | None:
        return task.reference


METHODS: dict[str, Method] = {"zero_shot": ZeroShot(), **CAP_METHODS}
"""Every method by name. "cap", "cap_10", "cap_20": the Code-as-Policies-style
baseline with its base examples only, or with 10 / all 20 examples of the tasks outside
the paper's ten held-out ones (trajgen.baselines)."""


def get_method(name: str) -> Method:
    """The method called name; KeyError naming the valid ones."""
    try:
        return METHODS[name]
    except KeyError:
        raise UnknownNameError(
            f"unknown method {name!r}; valid methods: {', '.join(METHODS)}"
        ) from None
