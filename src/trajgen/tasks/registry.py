"""The one registry of benchmark tasks, in the paper's order."""

from __future__ import annotations

from trajgen.tasks.articulated import (
    hang_towel_on_rack,
    insert_bread_into_toaster,
    lower_lamp_brightness,
    open_bottle_cap,
    take_out_tissue,
    unplug_charger,
)
from trajgen.tasks.base import Task
from trajgen.tasks.motion import (
    draw_circle_closed,
    draw_star_with_pen,
    shake_mustard_bottle,
    stir_mug_with_spoon,
    wipe_plate,
    wipe_table_avoid_plate,
)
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

__all__ = ["TASKS", "get_task", "tasks_with_tag"]

TASKS: dict[str, Task] = {
    t.id: t
    for t in (
        pick_left_chip_bag.TASK,
        pick_rightmost_can.TASK,
        pick_middle_fruit.TASK,
        pick_chip_bag_right_of_can.TASK,
        knock_over_left_bottle.TASK,
        move_right_fruit_to_bottle.TASK,
        move_banana_near_pear.TASK,
        push_left_bottle_to_orange.TASK,
        move_can_to_bottom.TASK,
        move_lonely_object.TASK,
        push_can_right.TASK,
        clean_can_with_sponge.TASK,
        place_apple_in_bowl.TASK,
        take_apple_out_of_bowl.TASK,
        drop_ball_into_cup.TASK,
        align_bottle_vertically.TASK,
        pick_up_bowl.TASK,
        move_pan_left.TASK,
        open_bottle_cap.TASK,
        insert_bread_into_toaster.TASK,
        unplug_charger.TASK,
        take_out_tissue.TASK,
        lower_lamp_brightness.TASK,
        hang_towel_on_rack.TASK,
        wipe_plate.TASK,
        shake_mustard_bottle.TASK,
        stir_mug_with_spoon.TASK,
        draw_star_with_pen.TASK,
        wipe_table_avoid_plate.TASK,
        draw_circle_closed.TASK,
    )
}


def get_task(task_id: str) -> Task:
    """The task with this id; KeyError naming the valid ids."""
    try:
        return TASKS[task_id]
    except KeyError:
        raise KeyError(f"unknown task {task_id!r}; valid tasks: {', '.join(TASKS)}") from None


def tasks_with_tag(tag: str) -> list[Task]:
    """Every registered task carrying `tag`, in registry order."""
    return [t for t in TASKS.values() if tag in t.tags]
