"""pick the chip bag on the left of the table."""

from __future__ import annotations

import numpy as np

from trajgen.sim.types import SceneSpec, Trace
from trajgen.tasks.base import Task, Verdict
from trajgen.tasks.judge import lifted
from trajgen.tasks.layout import Item, Region, place
from trajgen.tasks.motions import leftmost, pick_up
from trajgen.tasks.reference import Pose, Script, Seen, scripted_policy

INSTRUCTION = "pick the chip bag on the left of the table"


def build_scene(rng: np.random.Generator) -> SceneSpec:
    colours = list(rng.permutation(["yellow", "blue", "green"])[:2])
    return place(
        rng,
        [
            Item("chip_bag_1", "chip_bag", Region(-0.32, -0.08, 0.38, 0.62), colour=colours[0]),
            Item("chip_bag_2", "chip_bag", Region(0.08, 0.32, 0.38, 0.62), colour=colours[1]),
        ],
    )


def target(scene: SceneSpec) -> str:
    return min((o for o in scene.objects if o.kind == "chip_bag"), key=lambda o: o.x).name


def check(trace: Trace, scene: SceneSpec) -> Verdict:
    return lifted(trace, target(scene), "the left chip bag")


def plan(seen: Seen, start: Pose) -> Script:
    bag = leftmost(seen.get("chip bag"))
    s = Script(start).say(
        f"The left chip bag is the one with the smallest x: {bag.name} at x = {bag.x:.3f}. "
        "I will grasp it across its narrow side from above and lift it 15 cm."
    )
    return pick_up(s, bag, what="the left chip bag")


TASK = Task(
    id="pick_left_chip_bag",
    instruction=INSTRUCTION,
    tags=("pick", "spatial-reasoning"),
    criterion="the left chip bag is lifted at least 10cm off the table",
    build_scene=build_scene,
    check=check,
    reference=scripted_policy(INSTRUCTION, plan),
)
