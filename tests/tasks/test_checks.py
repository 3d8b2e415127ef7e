"""Each task's success check on synthetic traces: a success, a null trace, a near miss."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pytest
from synthetic import Motion, Plan, lying_quat, make_trace, yaw_quat

from trajgen.sim.scene import TABLE
from trajgen.sim.types import SceneSpec
from trajgen.tasks import TASKS, episode_rng, get_task
from trajgen.tasks.geometry import surface_gap
from trajgen.tasks.kinds import kind_info
from trajgen.tasks.rigid import (
    knock_over_left_bottle,
    move_lonely_object,
    move_right_fruit_to_bottle,
    pick_chip_bag_right_of_can,
    pick_left_chip_bag,
    pick_middle_fruit,
    pick_rightmost_can,
    push_left_bottle_to_orange,
)

PlanFn = Callable[[SceneSpec], Plan]


def obj(scene: SceneSpec, name: str):  # type: ignore[no-untyped-def]
    return next(o for o in scene.objects if o.name == name)


def lift(name_of: Callable[[SceneSpec], str], h: float) -> PlanFn:
    return lambda sc: Plan({name_of(sc): Motion(lift=h, held_at_end=True)})


def beside(mover: Callable[[SceneSpec], str], anchor: str, gap: float) -> PlanFn:
    """Move `mover` so its centre is at centre distance r_a + r_m + gap from the anchor."""

    def plan(sc: SceneSpec) -> Plan:
        m, a = obj(sc, mover(sc)), obj(sc, anchor)
        im, ia = kind_info(m.kind), kind_info(a.kind)
        d = math.hypot(m.x - a.x, m.y - a.y)
        ux, uy = (m.x - a.x) / d, (m.y - a.y) / d
        r = ia.footprint_radius + im.footprint_radius + gap
        pa = np.array([a.x, a.y, ia.centre_height])
        for _ in range(4):  # slide along the line until the surface gap is `gap`
            pm = np.array([a.x + ux * r, a.y + uy * r, im.centre_height])
            g = surface_gap(im.shape, pm, yaw_quat(m.yaw), ia.shape, pa, yaw_quat(a.yaw))
            r += gap - g
        return Plan({m.name: Motion(xy=(a.x + ux * r, a.y + uy * r))})

    return plan


def wrong_lift(name_of: Callable[[SceneSpec], str], kind: str) -> PlanFn:
    """Lift another object of the same kind instead (the wrong one)."""

    def plan(sc: SceneSpec) -> Plan:
        other = next(o.name for o in sc.objects if o.kind == kind and o.name != name_of(sc))
        return Plan({other: Motion(lift=0.15, held_at_end=True)})

    return plan


def _const(name: str) -> Callable[[SceneSpec], str]:
    return lambda sc: name


def _left_bottle(sc: SceneSpec) -> str:
    return knock_over_left_bottle.target(sc)


def _lifted_beside(sc: SceneSpec) -> Plan:
    """The left bottle carried (lifted 5 cm) to beside the orange instead of pushed."""
    name = push_left_bottle_to_orange.target(sc)
    xy = beside(_const(name), "orange", 0.02)(sc).motions[name].xy
    return Plan({name: Motion(xy=xy, lift=0.05)})


def _bottom(sc: SceneSpec, y_gap: float) -> Plan:
    can = obj(sc, "can")
    return Plan({"can": Motion(xy=(can.x, TABLE.y_min + 0.033 + y_gap), lift=0.1)})


def _in_bowl(sc: SceneSpec, dx: float) -> Plan:
    b = obj(sc, "bowl")
    return Plan({"apple": Motion(xy=(b.x + dx, b.y), lift=0.1, rest_z=0.045)})


def _out_of_bowl(sc: SceneSpec, dx: float, rest_z: float | None = None) -> Plan:
    b = obj(sc, "bowl")
    return Plan({"apple": Motion(xy=(b.x + dx, b.y - 0.05), lift=0.1, rest_z=rest_z)})


def _in_cup(sc: SceneSpec, dx: float, rest_z: float) -> Plan:
    c = obj(sc, "cup")
    return Plan({"ball": Motion(xy=(c.x + dx, c.y), lift=0.12, rest_z=rest_z)})


def _align(sc: SceneSpec, yaw: float) -> Plan:
    return Plan({"bottle": Motion(quat=lying_quat(yaw), lift=0.04)})


SUCCESS: dict[str, PlanFn] = {
    "pick_left_chip_bag": lift(pick_left_chip_bag.target, 0.15),
    "pick_rightmost_can": lift(pick_rightmost_can.target, 0.15),
    "pick_middle_fruit": lift(pick_middle_fruit.target, 0.15),
    "pick_chip_bag_right_of_can": lift(pick_chip_bag_right_of_can.target, 0.15),
    "knock_over_left_bottle": lambda sc: Plan(
        {_left_bottle(sc): Motion(quat=lying_quat(math.pi / 2))}
    ),
    "move_right_fruit_to_bottle": beside(move_right_fruit_to_bottle.target, "bottle", 0.02),
    "move_banana_near_pear": beside(_const("banana"), "pear", 0.03),
    "push_left_bottle_to_orange": beside(push_left_bottle_to_orange.target, "orange", 0.02),
    "move_can_to_bottom": lambda sc: _bottom(sc, 0.05),
    "move_lonely_object": lambda sc: beside(
        move_lonely_object.lonely,
        min(
            (o for o in sc.objects if o.name != move_lonely_object.lonely(sc)),
            key=lambda o: math.hypot(
                o.x - obj(sc, move_lonely_object.lonely(sc)).x,
                o.y - obj(sc, move_lonely_object.lonely(sc)).y,
            ),
        ).name,
        0.02,
    )(sc),
    "push_can_right": lambda sc: Plan(
        {"can": Motion(xy=(obj(sc, "can").x + 0.14, obj(sc, "can").y))}
    ),
    "clean_can_with_sponge": lambda sc: Plan({"sponge": Motion(lift=0.05)}, [("sponge", "can")]),
    "place_apple_in_bowl": lambda sc: _in_bowl(sc, 0.01),
    "take_apple_out_of_bowl": lambda sc: _out_of_bowl(sc, -0.17),
    "drop_ball_into_cup": lambda sc: _in_cup(sc, 0.005, 0.03),
    "align_bottle_vertically": lambda sc: _align(sc, math.pi / 2 + 0.1),
    "pick_up_bowl": lift(_const("bowl"), 0.2),
    "move_pan_left": lambda sc: Plan(
        {"pan": Motion(xy=(obj(sc, "pan").x - 0.15, obj(sc, "pan").y))}
    ),
}

NEAR_MISS: dict[str, tuple[PlanFn, str]] = {
    "pick_left_chip_bag": (lift(pick_left_chip_bag.target, 0.05), "only"),
    "pick_rightmost_can": (wrong_lift(pick_rightmost_can.target, "can"), "only"),
    "pick_middle_fruit": (lift(lambda sc: min(sc.objects, key=lambda o: o.x).name, 0.15), "only"),
    "pick_chip_bag_right_of_can": (
        wrong_lift(pick_chip_bag_right_of_can.target, "chip_bag"),
        "only",
    ),
    "knock_over_left_bottle": (
        lambda sc: Plan({_left_bottle(sc): Motion(xy=(obj(sc, _left_bottle(sc)).x, 0.6))}),
        "not lying",
    ),
    "move_right_fruit_to_bottle": (
        beside(move_right_fruit_to_bottle.target, "bottle", 0.08),
        "away (>",
    ),
    "move_banana_near_pear": (beside(_const("banana"), "pear", 0.09), "away (>"),
    "push_left_bottle_to_orange": (_lifted_beside, "not pushed"),
    "move_can_to_bottom": (lambda sc: _bottom(sc, 0.14), "> 0.1"),
    "move_lonely_object": (
        lambda sc: Plan({move_lonely_object.lonely(sc): Motion(lift=0.1)}),
        "away (>",
    ),
    "push_can_right": (
        lambda sc: Plan({"can": Motion(xy=(obj(sc, "can").x + 0.14, obj(sc, "can").y), lift=0.03)}),
        "not pushed",
    ),
    "clean_can_with_sponge": (lambda sc: Plan({"sponge": Motion(lift=0.05)}), "never touched"),
    "place_apple_in_bowl": (lambda sc: _out_of_bowl(sc, 0.13), "not inside"),
    "take_apple_out_of_bowl": (lambda sc: _in_bowl(sc, 0.0), "still in"),
    "drop_ball_into_cup": (lambda sc: _in_cup(sc, 0.07, 0.0), "not inside"),
    "align_bottle_vertically": (lambda sc: _align(sc, math.pi / 2 + 0.5), "away from"),
    "pick_up_bowl": (lift(_const("bowl"), 0.05), "only"),
    "move_pan_left": (
        lambda sc: Plan({"pan": Motion(xy=(obj(sc, "pan").x - 0.06, obj(sc, "pan").y))}),
        "only",
    ),
}

SEEDS = (0, 1, 2)


SECOND_SUITE = ("trajgen.tasks.motion", "trajgen.tasks.articulated")
"""Their checks are tested on their own mechanisms in test_motion.py and test_articulated.py."""
FIRST_SUITE = [t for t in TASKS if not TASKS[t].check.__module__.startswith(SECOND_SUITE)]


def test_every_first_suite_task_has_cases() -> None:
    assert len(FIRST_SUITE) == 18
    assert set(SUCCESS) == set(FIRST_SUITE) == set(NEAR_MISS)


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("task_id", FIRST_SUITE)
def test_success_null_and_near_miss(task_id: str, seed: int) -> None:
    task = get_task(task_id)
    scene = task.build_scene(episode_rng(task_id, 0, seed))
    ok = task.check(make_trace(scene, SUCCESS[task_id](scene)), scene)
    assert ok.success, ok.reason
    null = task.check(make_trace(scene), scene)
    assert not null.success, null.reason
    plan, why = NEAR_MISS[task_id]
    miss = task.check(make_trace(scene, plan(scene)), scene)
    assert not miss.success, miss.reason
    assert why in miss.reason, miss.reason
    for v in (ok, null, miss):
        assert "\n" not in v.reason
        assert all(isinstance(x, float) for x in v.measured.values())
