"""move the pan to the left."""

from __future__ import annotations

import math

import numpy as np

from trajgen.sim.types import SceneSpec, Trace
from trajgen.tasks.base import Task, Verdict
from trajgen.tasks.judge import moved_along
from trajgen.tasks.layout import Item, Region, place
from trajgen.tasks.motions import APPROACH_M
from trajgen.tasks.reference import Pose, Script, Seen, scripted_policy

INSTRUCTION = "move the pan to the left"


def build_scene(rng: np.random.Generator) -> SceneSpec:
    return place(
        rng,
        [
            Item(
                "pan",
                "pan",
                Region(0.0, 0.15, 0.50, 0.58),
                yaw=-math.pi / 2,
                yaw_spread=math.radians(35),
            )
        ],
    )


def check(trace: Trace, scene: SceneSpec) -> Verdict:
    return moved_along(trace, "pan", (-1.0, 0.0), "the pan")


def plan(seen: Seen, start: Pose) -> Script:
    (handle,) = seen.get("handle of the pan")
    z = handle.top - 0.012
    yaw = handle.yaw_width
    s = Script(start).say(
        f"The pan is moved by its handle, at ({handle.x:.3f}, {handle.y:.3f}). I will grasp the "
        "handle across its narrow side and slide the pan 18 cm to the left (-x) along the table."
    )
    s.move("move above the handle", handle.x, handle.y, handle.top + APPROACH_M, yaw)
    s.grip(False, "open before descending")
    s.move("lower around the handle", handle.x, handle.y, z, yaw, spacing=0.004)
    s.grip(True, "grasp the handle")
    s.move("slide the pan to the left", handle.x - 0.18, handle.y, z + 0.005, yaw, spacing=0.003)
    s.grip(False, "let go of the handle")
    return s.move("rise clear", handle.x - 0.18, handle.y, handle.top + APPROACH_M, yaw)


TASK = Task(
    id="move_pan_left",
    instruction=INSTRUCTION,
    tags=("pick", "object-part"),
    criterion="the pan is moved to the left by at least 10cm",
    build_scene=build_scene,
    check=check,
    reference=scripted_policy(INSTRUCTION, plan),
)
