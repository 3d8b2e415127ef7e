"""The Code-as-Policies-style baseline as a Method of the episode loop.

"cap": the base prompt (generic pick-and-place examples only), the baseline of the
paper's comparison on all tasks. "cap_10" / "cap_20": the base prompt plus 10 / all
20 task examples from the tasks outside the paper's ten held-out ones, for the
unseen-task study (whose "0 extra" arm is "cap").
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from trajgen.baselines.cap_api import CAP_API
from trajgen.baselines.examples import BASE_EXAMPLES, TASK_EXAMPLES, Example, task_examples
from trajgen.baselines.primitives import CapPrimitives
from trajgen.baselines.prompt import CapPrompts
from trajgen.environments import ToolEnvironment
from trajgen.prompts import PromptVariant, RobotFacts, bind
from trajgen.tasks import REFERENCE_LABEL, MessageLike, ReferencePolicy, Task

__all__ = ["CAP_METHODS", "CodeAsPolicies"]


@dataclass(frozen=True)
class CodeAsPolicies:
    """A CaP-style prompt with motion primitives over ground-truth object poses.

    name: how results refer to it. extra_examples: task examples appended to the base
    examples (0, 10 or 20; see trajgen.baselines.examples.task_examples).
    success_detection: whether the model judges its attempt from the track table; off,
    as the paper ran Code as Policies (the attempt ends when its program calls
    task_completed(), and the episode has no model verdict).
    """

    name: str = "cap"
    extra_examples: int = 0
    success_detection: bool = False

    def __post_init__(self) -> None:
        task_examples(self.extra_examples)

    @property
    def examples(self) -> tuple[Example, ...]:
        """The prompt's examples: the base set, then the extra task examples."""
        return BASE_EXAMPLES + task_examples(self.extra_examples)

    def prompts(self, variant: PromptVariant, facts: RobotFacts) -> CapPrompts:
        _check_variant(variant, self.name)
        return CapPrompts(facts, self.examples)

    def api(self, env: ToolEnvironment, variant: PromptVariant) -> Mapping[str, Callable[..., Any]]:
        _check_variant(variant, self.name)
        return bind(CAP_API, CapPrimitives(env))

    def reference(self, task: Task) -> ReferencePolicy | None:
        """A scripted reference in this method's own form: the task's CaP-style example
        (not a language model), or None when the task has no example."""
        example = next((e for e in TASK_EXAMPLES if e.task == task.instruction), None)
        if example is None:
            return None
        reply = f"{REFERENCE_LABEL}\n```python\n{example.code.strip()}\n```"
        done = f"{REFERENCE_LABEL}\n```python\ntask_completed()\n```"

        def policy(messages: Sequence[MessageLike]) -> str:
            return done if any(m.role == "assistant" for m in messages) else reply

        return policy


def _check_variant(variant: PromptVariant, method: str) -> None:
    if variant.output != "code" or variant.gripper != "functions":
        raise ValueError(
            f"method {method!r} writes code and moves the gripper with functions; prompt "
            f"variant {variant.name!r} asks for output {variant.output!r} and gripper "
            f"{variant.gripper!r}: use a variant with output 'code' and gripper 'functions' "
            "(e.g. 'main')"
        )
    if variant.removed or variant.additions or not variant.headings:
        raise ValueError(
            f"method {method!r} has a prompt of its own, which prompt variant "
            f"{variant.name!r} would not change (its removals, additions and headings are "
            "parts of the zero-shot prompt): use 'main' with this method"
        )


CAP_METHODS: dict[str, CodeAsPolicies] = {
    m.name: m
    for m in (
        CodeAsPolicies("cap", 0),
        CodeAsPolicies("cap_10", 10),
        CodeAsPolicies("cap_20", 20),
    )
}
"""The baseline's methods by name, for trajgen.wiring.methods.METHODS."""
