"""Controls: scripted policies that must fail, to show that a verdict carries information.

A control is not a language model and never counts as one's result. "null" does
nothing meaningful and claims completion at once; "near-miss" is the task's own
near miss: its reference policy with one thing wrong, by a small margin of the
criterion where it has one (a lift of 8.5 cm of the 10 needed, a shake too few, a
turn a little the wrong way ...; where it has no near side, the nearest wrong thing,
such as the other bottle knocked over), written beside the task (module attribute
NEAR_MISS) and failing its check for a named reason.
"""

from __future__ import annotations

from collections.abc import Sequence

from trajgen.errors import InvalidValueError, UnknownNameError
from trajgen.llm.factory import CONTROLS, Control
from trajgen.tasks.base import MessageLike, ReferencePolicy
from trajgen.tasks.reference import REFERENCE_LABEL
from trajgen.tasks.registry import PAPER_MODULES

__all__ = [
    "CONTROLS",
    "CONTROL_LABEL",
    "NEAR_MISSES",
    "NULL_REPLY",
    "Control",
    "control_policy",
    "near_miss",
    "null_policy",
]


CONTROL_LABEL = "[control policy, not a language model]"

NULL_REPLY = (
    f"{CONTROL_LABEL}\nThe null control does nothing and claims completion.\n\n"
    "```python\ntask_completed()\n```"
)

NEAR_MISSES: dict[str, ReferencePolicy] = {
    m.TASK.id: m.NEAR_MISS for m in PAPER_MODULES if hasattr(m, "NEAR_MISS")
}
"""Task id -> its near miss (the policy as the task module wrote it), for every task that
has one."""


def null_policy(messages: Sequence[MessageLike]) -> str:
    """The null control: claims completion without doing anything."""
    return NULL_REPLY


def near_miss(task_id: str) -> ReferencePolicy:
    """The task's near miss, its replies labelled as a control's; KeyError naming the
    tasks that have one."""
    try:
        policy = NEAR_MISSES[task_id]
    except KeyError:
        raise UnknownNameError(
            f"task {task_id!r} has no near-miss control; tasks with one: {sorted(NEAR_MISSES)}"
        ) from None

    def labelled(messages: Sequence[MessageLike]) -> str:
        return policy(messages).replace(REFERENCE_LABEL, f"{CONTROL_LABEL} near miss:", 1)

    return labelled


def control_policy(name: str, task_id: str) -> ReferencePolicy:
    """The control `name` ("null" or "near-miss") for a task; ValueError naming the controls."""
    if name == "null":
        return null_policy
    if name == "near-miss":
        return near_miss(task_id)
    raise InvalidValueError(f"unknown control {name!r}; controls: {', '.join(CONTROLS)}")
