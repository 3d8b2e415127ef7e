"""move the banana near the pear."""

from __future__ import annotations

import math

import numpy as np

from trajgen.sim.types import SceneSpec, Trace
from trajgen.tasks.base import Task, Verdict
from trajgen.tasks.judge import near
from trajgen.tasks.layout import Item, Region, place
from trajgen.tasks.motions import carry_to, grasp_height, pick_up
from trajgen.tasks.reference import Pose, Script, Seen, scripted_policy

INSTRUCTION = "move the banana near the pear"


def build_scene(rng: np.random.Generator) -> SceneSpec:
    other = str(rng.choice(["apple", "orange"]))
    first, second = rng.permutation([(-0.30, -0.06), (0.06, 0.30)])
    return place(
        rng,
        [
            Item("banana", "banana", Region(float(first[0]), float(first[1]), 0.36, 0.62)),
            Item("pear", "pear", Region(float(second[0]), float(second[1]), 0.36, 0.62)),
            Item(other, other, Region(-0.30, 0.30, 0.36, 0.64)),
        ],
    )


def check(trace: Trace, scene: SceneSpec) -> Verdict:
    return near(trace, scene, "banana", "pear", "the banana")


def plan(seen: Seen, start: Pose) -> Script:
    (banana,), (pear,) = seen.need("banana", "pear")
    d = math.hypot(banana.x - pear.x, banana.y - pear.y)
    ux, uy = (banana.x - pear.x) / d, (banana.y - pear.y) / d
    r = pear.width / 2 + banana.width / 2 + 0.02
    gx, gy = pear.x + ux * r, pear.y + uy * r
    yaw = math.remainder(math.atan2(uy, ux), math.pi)
    s = Script(start).say(
        f"The banana is at ({banana.x:.3f}, {banana.y:.3f}) and the pear at ({pear.x:.3f}, "
        f"{pear.y:.3f}). I will pick the banana across its narrow side, turn it so its long side "
        f"faces the pear, and put it down 2 cm from the pear at ({gx:.3f}, {gy:.3f})."
    )
    pick_up(s, banana, lift_to=0.15, what="the banana")
    return carry_to(s, gx, gy, grasp_height(banana) + 0.01, what="the banana", yaw=yaw)


TASK = Task(
    id="move_banana_near_pear",
    instruction=INSTRUCTION,
    tags=("pick", "place"),
    criterion="the banana is placed within 5cm of the pear",
    build_scene=build_scene,
    check=check,
    reference=scripted_policy(INSTRUCTION, plan),
)
