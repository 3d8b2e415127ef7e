"""Controls: scripted policies that must fail, to show that a verdict carries information.

A control is not a language model and never counts as one's result. "null" does
nothing meaningful and claims completion at once; "near-miss" is the task's own
near miss: its reference policy with one thing wrong (a lift too low, the wrong
instance, a shake too few, a turn the wrong way ...), written beside the task
(module attribute NEAR_MISS) and failing its check for a named reason.
"""

from __future__ import annotations

from collections.abc import Sequence
from types import ModuleType
from typing import Literal

from trajgen.tasks.articulated import (
    hang_towel_on_rack,
    insert_bread_into_toaster,
    lower_lamp_brightness,
    open_bottle_cap,
    take_out_tissue,
    unplug_charger,
)
from trajgen.tasks.base import MessageLike, ReferencePolicy
from trajgen.tasks.motion import (
    draw_circle_closed,
    draw_star_with_pen,
    shake_mustard_bottle,
    stir_mug_with_spoon,
    wipe_plate,
    wipe_table_avoid_plate,
)
from trajgen.tasks.reference import REFERENCE_LABEL
from trajgen.tasks.rigid import (
    align_bottle_vertically,
    clean_can_with_sponge,
    drop_ball_into_cup,
    knock_over_left_bottle,
    move_banana_near_pear,
    move_can_to_bottom,
    move_lonely_object,
    move_pan_left,
    move_right_fruit_to_bottle,
    pick_chip_bag_right_of_can,
    pick_left_chip_bag,
    pick_middle_fruit,
    pick_rightmost_can,
    pick_up_bowl,
    place_apple_in_bowl,
    push_can_right,
    push_left_bottle_to_orange,
    take_apple_out_of_bowl,
)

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

Control = Literal["null", "near-miss"]
CONTROLS: tuple[Control, ...] = ("null", "near-miss")
"""The names a control is selected by (e.g. `--llm near-miss`)."""

CONTROL_LABEL = "[control policy, not a language model]"

NULL_REPLY = (
    f"{CONTROL_LABEL}\nThe null control does nothing and claims completion.\n\n"
    "```python\ntask_completed()\n```"
)

_MODULES: tuple[ModuleType, ...] = (
    pick_left_chip_bag, pick_rightmost_can, pick_middle_fruit, pick_chip_bag_right_of_can,
    knock_over_left_bottle, move_right_fruit_to_bottle, move_banana_near_pear,
    push_left_bottle_to_orange, move_can_to_bottom, move_lonely_object, push_can_right,
    clean_can_with_sponge, place_apple_in_bowl, take_apple_out_of_bowl, drop_ball_into_cup,
    align_bottle_vertically, pick_up_bowl, move_pan_left, open_bottle_cap,
    insert_bread_into_toaster, unplug_charger, take_out_tissue, lower_lamp_brightness,
    hang_towel_on_rack, wipe_plate, shake_mustard_bottle, stir_mug_with_spoon,
    draw_star_with_pen, wipe_table_avoid_plate, draw_circle_closed,
)  # fmt: skip


NEAR_MISSES: dict[str, ReferencePolicy] = {
    m.TASK.id: m.NEAR_MISS for m in _MODULES if hasattr(m, "NEAR_MISS")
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
        raise KeyError(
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
    raise ValueError(f"unknown control {name!r}; controls: {', '.join(CONTROLS)}")
