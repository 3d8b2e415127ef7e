"""Benchmark tasks: instruction, seeded scene, literal success check, scripted reference.

TASKS is the one explicit registry (id -> Task); get_task names the valid ids
for an unknown one; episode_rng derives the generator every random choice of
an episode comes from.
"""

from trajgen.tasks.base import TAGS, MessageLike, ReferencePolicy, Tag, Task, Verdict
from trajgen.tasks.reference import REFERENCE_LABEL
from trajgen.tasks.registry import TASKS, add_tasks, get_task, load_external_tasks, tasks_with_tag
from trajgen.tasks.seeding import episode_rng

__all__ = [
    "REFERENCE_LABEL",
    "TAGS",
    "TASKS",
    "MessageLike",
    "ReferencePolicy",
    "Tag",
    "Task",
    "Verdict",
    "add_tasks",
    "episode_rng",
    "get_task",
    "load_external_tasks",
    "tasks_with_tag",
]
