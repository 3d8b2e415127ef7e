"""The paper's task lists: all 30 instructions and the subsets its experiments use.

Instructions are quoted word for word from the paper's appendix; experiments and
baselines name tasks by them, so a task is found whatever id it is registered under.
"""

from __future__ import annotations

__all__ = ["ABLATION_TASKS", "ALL_TASKS", "OUTPUT_TASKS", "UNSEEN_TASKS"]

ALL_TASKS: tuple[str, ...] = (
    "pick the chip bag on the left of the table",
    "pick the rightmost can",
    "pick the fruit in the middle",
    "pick the chip bag which is to the right of the can",
    "knock over the left bottle",
    "move the fruit which is on the right towards the bottle",
    "move the banana near the pear",
    "push the bottle on the left side to the orange",
    "move the can to the bottom of the table",
    "move the lonely object to the others",
    "push the can towards the right",
    "use the sponge to clean the can",
    "place the apple in the bowl",
    "pick the apple from the bowl and place it on the table",
    "wipe the plate with the sponge",
    "shake the mustard bottle",
    "stir the mug with the spoon",
    "draw a five-pointed star 10cm wide on the table with a pen",
    "drop the ball into the cup",
    "align the bottle vertically",
    "open the bottle cap",
    "insert the bread into the toaster",
    "pick up the bowl",
    "move the pan to the left",
    "wipe the table with the sponge, while avoiding the plate on the table",
    "draw a circle 10cm wide with its centre at [0.0,0.3,0.0] with the gripper closed",
    "unplug the charger",
    "take out tissue from the dispenser",
    "lower the brightness of the lamp",
    "hang the towel on the rack",
)
"""The paper's 30 tasks, in the order of its success-criteria appendix."""

ABLATION_TASKS: tuple[str, ...] = (
    "pick the chip bag which is to the right of the can",
    "place the apple in the bowl",
    "shake the mustard bottle",
    "open the bottle cap",
    "move the pan to the left",
)
"""Appendix: ablations of the main prompt and the LLM comparison."""

OUTPUT_TASKS: tuple[str, ...] = (
    *ABLATION_TASKS,
    "draw a five-pointed star 10cm wide on the table with a pen",
    "draw a circle 10cm wide with its centre at [0.0,0.3,0.0] with the gripper closed",
)
"""Appendix: ablations of the action output (output mode and gripper mode)."""

UNSEEN_TASKS: tuple[str, ...] = (
    "open the bottle cap",
    "insert the bread into the toaster",
    "pick up the bowl",
    "move the pan to the left",
    "wipe the table with the sponge, while avoiding the plate on the table",
    "draw a circle 10cm wide with its centre at [0.0,0.3,0.0] with the gripper closed",
    "unplug the charger",
    "take out tissue from the dispenser",
    "lower the brightness of the lamp",
    "hang the towel on the rack",
)
"""Appendix: the Code-as-Policies comparison's 10 held-out tasks."""
