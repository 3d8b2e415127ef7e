"""The values a task is made of: Task, Verdict and the message shape its reference reads."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Literal, Protocol, get_args

import numpy as np

from trajgen.sim.types import SceneSpec, Trace

__all__ = ["TAGS", "MessageLike", "ReferencePolicy", "TableJudge", "Tag", "Task", "Verdict"]


class MessageLike(Protocol):
    """One chat message as the reference policy reads it: role ("system", "user",
    "assistant") and its text. Any message type with these two attributes fits."""

    @property
    def role(self) -> str: ...

    @property
    def content(self) -> str: ...


Tag = Literal[
    "pick",
    "place",
    "push",
    "spatial-reasoning",
    "object-part",
    "articulated",
    "rotation",
    "insertion",
    "deformable",
    "tool-use",
    "motion-shape",
    "obstacle-avoidance",
    "freeform",
    "user",
]
"""A task's selection label: the skills of the paper's task list, "freeform" for an
instruction typed by a user, "user" for a task defined outside the package."""

TAGS: tuple[Tag, ...] = get_args(Tag)


ReferencePolicy = Callable[[Sequence[MessageLike]], str]
"""The conversation so far -> the next assistant reply (reasoning + ```python blocks)."""

TableJudge = Callable[[str], bool]
"""The judge message the model's judge receives (its text only) -> True when the
tracked motion shows the task achieved. Scripted, not a language model."""


@dataclass(frozen=True)
class Verdict:
    """A check's verdict on one episode (the ground truth).

    success: whether the paper's criterion holds. reason: one line saying why.
    measured: the numbers the check computed (m, rad, s or counts, as named by
    the key's suffix: "_m", "_rad", "_s"), e.g. {"lift_m": 0.123, "required_m": 0.1}.
    """

    success: bool
    reason: str
    measured: Mapping[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if "\n" in self.reason:
            raise ValueError(f"a verdict reason is one line; got {self.reason!r}")
        object.__setattr__(self, "measured", {k: float(v) for k, v in self.measured.items()})


@dataclass(frozen=True)
class Task:
    """One benchmark task.

    id: snake_case key of the registry. instruction: the paper's words, given to
    the model verbatim. tags: selection labels (Tag: "pick", "push",
    "place", "spatial-reasoning", ...; TAGS lists them). criterion: the paper's
    success criterion, one line.
    build_scene: the episode's generator -> the scene (positions and yaw drawn
    per trial). check: (recorded trace, the scene it ran on) -> Verdict, or None
    for a free-form instruction (no ground truth: the model's verdict only).
    reference: the scripted reference policy (not a language model): the
    conversation so far -> the next reply, written as a model would write it; None
    when there is none (a free-form instruction). source: where the task came
    from ("trajgen" for the package's own, else the module or file that defined it).
    table_judge: the scripted verdict from the judge message alone (the
    track table the model's judge reads, never the simulator): the scripted
    reference's and the controls' verdict, so that verdict-vs-ground-truth
    agreement is measured offline. None: the task has none yet.
    track_gripper: the track table also follows the robot's own end effector
    (position, yaw, fingers closed) for a criterion about the gripper or a turn
    the camera's boxes cannot show (a round knob or cap).
    """

    id: str
    instruction: str
    tags: tuple[Tag, ...]
    criterion: str
    build_scene: Callable[[np.random.Generator], SceneSpec]
    check: Callable[[Trace, SceneSpec], Verdict] | None
    reference: ReferencePolicy | None
    source: str = "trajgen"
    table_judge: TableJudge | None = None
    track_gripper: bool = False

    def __post_init__(self) -> None:
        if not self.id.isidentifier() or self.id.lower() != self.id:
            raise ValueError(f"a task id is snake_case; got {self.id!r}")
        if "\n" in self.criterion:
            raise ValueError(f"a criterion is one line; got {self.criterion!r}")
        unknown = [t for t in self.tags if t not in TAGS]
        if unknown:
            raise ValueError(
                f"task {self.id!r}: unknown tags {unknown}; valid tags: {', '.join(TAGS)}"
            )
