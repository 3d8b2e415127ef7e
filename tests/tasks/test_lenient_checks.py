"""The ground-truth checks read the appendix's criteria as leniently as is physically
meaningful: motions the appendix's words allow pass, the nearest motions they do not
allow fail. Traces are written by hand (no physics): only the samples a check reads."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace

import numpy as np
import pytest

from trajgen.sim.types import ObjectSpec, SceneSpec, Trace
from trajgen.tasks import get_task
from trajgen.tasks.base import Verdict
from trajgen.tasks.kinds import kind_info

DT = 0.01


def trace_of(
    scene: SceneSpec,
    pos: dict[str, np.ndarray],
    *,
    lowest: dict[str, np.ndarray] | None = None,
    held: dict[str, np.ndarray] | None = None,
    touching: dict[tuple[str, str], np.ndarray] | None = None,
    on_table: dict[str, np.ndarray] | None = None,
    signals: dict[str, np.ndarray] | None = None,
) -> Trace:
    """A trace of T samples from per-object (T, 3) positions (upright, no turn); the
    robot's own columns are zeros unless given."""
    names = tuple(o.name for o in scene.objects)
    t_len = len(next(iter(pos.values())))
    n = len(names)
    p = np.zeros((t_len, n, 3))
    low = np.zeros((t_len, n))
    for k, o in enumerate(scene.objects):
        info = kind_info(o.kind, o.scale)
        p[:, k] = pos.get(o.name, np.tile([o.x, o.y, info.centre_height], (t_len, 1)))
        low[:, k] = p[:, k, 2] - info.centre_height
        if lowest and o.name in lowest:
            low[:, k] = lowest[o.name]
    quat = np.tile([1.0, 0.0, 0.0, 0.0], (t_len, n, 1))
    robot = np.zeros((t_len, n), dtype=bool)
    table = low < 0.001
    touch = np.zeros((t_len, n, n), dtype=bool)
    for name, v in (held or {}).items():
        robot[:, names.index(name)] = v
    for name, v in (on_table or {}).items():
        table[:, names.index(name)] = v
    for (a, b), v in (touching or {}).items():
        i, j = names.index(a), names.index(b)
        touch[:, i, j] = touch[:, j, i] = v
    return Trace(
        object_names=names,
        time=np.asarray(np.arange(t_len) * DT, dtype=np.float64),
        pos=p,
        quat=quat,
        tcp=np.zeros((t_len, 4)),
        gripper_width=np.full(t_len, 0.08),
        gripper_closed=np.zeros(t_len, dtype=bool),
        touching_table=table,
        touching_robot=robot,
        touching=touch,
        lowest_z=low,
        signals=signals or {},
    )


def _scene(*objects: ObjectSpec) -> SceneSpec:
    return SceneSpec(objects)


def check_of(task_id: str) -> Callable[[Trace, SceneSpec], Verdict]:
    check = get_task(task_id).check
    assert check is not None
    return check


def _shake_trace(amplitude: float, cycles: float, slip: float) -> Trace:
    """The bottle held 10 cm up and moved +-amplitude along x `cycles` times, slipping
    `slip` m down the grip as it goes."""
    scene = _scene(ObjectSpec("mustard", "mustard_bottle", 0.1, 0.5))
    h = kind_info("mustard_bottle", 1.0).centre_height
    t = np.arange(400) * DT
    x = 0.1 + amplitude * np.sin(2 * math.pi * cycles * t / t[-1])
    z = h + 0.10 - slip * t / t[-1]
    pos = np.column_stack([x, np.full_like(t, 0.5), z])
    return trace_of(scene, {"mustard": pos}, held={"mustard": np.ones(t.size, bool)})


def test_a_small_shake_that_slips_in_the_grip_is_a_shake() -> None:
    check = check_of("shake_mustard_bottle")
    scene = _scene(ObjectSpec("mustard", "mustard_bottle", 0.1, 0.5))
    # +-1.2 cm twice over, at any speed: the bottle slides 2 cm down the fingers
    v = check(_shake_trace(0.012, 2, 0.02), scene)
    assert v.success, v.reason
    # one there-and-back is one shake; a wobble of +-5 mm is none
    assert not check(_shake_trace(0.012, 1, 0.0), scene).success
    assert not check(_shake_trace(0.005, 3, 0.0), scene).success


def _wipe_table_trace(lift_first: bool) -> tuple[Trace, SceneSpec]:
    scene = _scene(
        ObjectSpec("plate", "dinner_plate", -0.15, 0.5),
        ObjectSpec("sponge", "wiping_sponge", 0.15, 0.4),
    )
    h = kind_info("wiping_sponge", 1.0).centre_height
    t = np.arange(600) * DT
    lift, wipe = (t >= 1.0) & (t < 2.0), t >= 2.0
    s = (t[wipe] - 2.0) / (t[-1] - 2.0)
    x = np.full(t.size, 0.15)
    y = np.full(t.size, 0.4)
    x[wipe] = 0.15 + 0.04 * np.sin(2 * math.pi * 3 * s)  # three strokes there and back
    y[wipe] = 0.4 + 0.05 * s
    z = np.full(t.size, h)
    if lift_first:
        z[lift] = h + 0.05
    pos = np.column_stack([x, y, z])
    on = ~lift if lift_first else np.ones(t.size, bool)
    tr = trace_of(scene, {"sponge": pos}, on_table={"sponge": on})
    return tr, scene


@pytest.mark.parametrize("lift_first", [True, False])
def test_a_sponge_slid_along_the_table_wipes_as_one_picked_up_first(lift_first: bool) -> None:
    check = check_of("wipe_table_avoid_plate")
    tr, scene = _wipe_table_trace(lift_first)
    v = check(tr, scene)
    assert v.success, v.reason


def test_a_plate_that_slides_while_it_is_wiped_is_wiped() -> None:
    check = check_of("wipe_plate_with_sponge")
    scene = _scene(
        ObjectSpec("plate", "dinner_plate", -0.15, 0.5),
        ObjectSpec("sponge", "wiping_sponge", 0.15, 0.4),
    )
    t = np.arange(600) * DT
    plate_x = -0.15 + 0.04 * t / t[-1]  # the plate slides 4 cm
    plate = np.column_stack([plate_x, np.full(t.size, 0.5), np.full(t.size, 0.01)])
    sponge = plate + np.column_stack(
        [0.03 * np.sin(2 * math.pi * 3 * t / t[-1]), np.zeros(t.size), np.full(t.size, 0.03)]
    )
    tr = trace_of(
        scene,
        {"plate": plate, "sponge": sponge},
        touching={("sponge", "plate"): np.ones(t.size, bool)},
    )
    v = check(tr, scene)
    assert v.success, v.reason
    assert v.measured["plate_moved_m"] > 0.03


def test_taking_the_apple_out_against_the_bowls_outside_wall_is_out() -> None:
    check = check_of("take_apple_out_of_bowl")
    scene = _scene(ObjectSpec("bowl", "bowl", 0.0, 0.5), ObjectSpec("apple", "apple", 0.0, 0.5))
    bowl_r = kind_info("bowl", 1.0).footprint_radius
    apple = kind_info("apple", 1.0)
    t = np.arange(100) * DT
    end = np.array([bowl_r + apple.footprint_radius, 0.5, apple.centre_height])
    pos = np.tile(end, (t.size, 1))
    pos[:50] = [0.0, 0.5, apple.centre_height + 0.02]
    tr = trace_of(scene, {"apple": pos}, touching={("apple", "bowl"): np.ones(t.size, bool)})
    v = check(tr, scene)
    assert v.success, v.reason


def test_the_charger_just_out_of_its_socket_is_removed() -> None:
    from trajgen.sim.kinds_fixtures import STRIP_TOP

    check = check_of("unplug_charger")
    scene = _scene(
        ObjectSpec("strip", "extension_plug", 0.0, 0.5, fixed=True),
        ObjectSpec("charger", "charger", 0.05, 0.5),
    )
    t = np.arange(100) * DT
    for bottom, ok in ((STRIP_TOP + 0.004, True), (STRIP_TOP - 0.004, False)):
        tr = trace_of(
            scene,
            {"charger": np.tile([0.05, 0.5, 0.1], (t.size, 1))},
            lowest={"charger": np.linspace(STRIP_TOP - 0.015, bottom, t.size)},
            signals={"charger/held": np.zeros(t.size), "charger/pull": np.zeros(t.size)},
        )
        assert check(tr, scene).success is ok, bottom


def test_the_tissue_just_above_the_lid_is_out() -> None:
    from trajgen.sim.kinds_fixtures import DISPENSER_LID_TOP

    check = check_of("take_out_tissue")
    scene = _scene(
        ObjectSpec("dispenser", "tissue_dispenser", 0.0, 0.5, fixed=True),
        ObjectSpec("tissue", "tissue", 0.0, 0.5),
    )
    t = np.arange(100) * DT
    for low, ok in ((DISPENSER_LID_TOP + 0.002, True), (DISPENSER_LID_TOP - 0.002, False)):
        tr = trace_of(
            scene,
            {"tissue": np.tile([0.0, 0.5, 0.2], (t.size, 1))},
            lowest={"tissue": np.linspace(0.01, low, t.size)},
        )
        assert check(tr, scene).success is ok, low


def _stir_trace(degrees: float, mug_slide: float) -> tuple[Trace, SceneSpec]:
    """The spoon lifted from upright, its bottom lowered 3 cm above the mug's floor and
    turned `degrees` round the mug's axis at 1.5 cm while the mug slides `mug_slide` m."""
    from trajgen.sim.kinds_tools import MUG_INNER_RADIUS_M

    scene = _scene(
        ObjectSpec("mug", "stirring_mug", -0.15, 0.5), ObjectSpec("spoon", "spoon", 0.15, 0.45)
    )
    h = kind_info("spoon", 1.0).centre_height
    t = np.arange(500) * DT
    n_stir = 300
    mug = np.tile([-0.15, 0.5, kind_info("stirring_mug", 1.0).centre_height], (t.size, 1))
    mug[-n_stir:, 0] += np.linspace(0.0, mug_slide, n_stir)
    spoon = np.tile([0.15, 0.45, h], (t.size, 1))
    spoon[100:200] = [0.15, 0.45, h + 0.15]  # picked up and carried
    a = np.radians(np.linspace(0.0, degrees, n_stir))
    r = 0.5 * MUG_INNER_RADIUS_M
    spoon[-n_stir:, 0] = mug[-n_stir:, 0] + r * np.cos(a)
    spoon[-n_stir:, 1] = mug[-n_stir:, 1] + r * np.sin(a)
    spoon[-n_stir:, 2] = 0.03 + h
    held = np.zeros(t.size, bool)
    held[100:] = True
    return trace_of(scene, {"mug": mug, "spoon": spoon}, held={"spoon": held}), scene


def test_half_a_turn_round_the_mug_is_a_circular_stir_even_if_the_mug_slides() -> None:
    check = check_of("stir_mug_with_spoon")
    tr, scene = _stir_trace(200.0, 0.04)
    v = check(tr, scene)
    assert v.success, v.reason
    tr, scene = _stir_trace(150.0, 0.0)
    v = check(tr, scene)
    assert not v.success and "went only" in v.reason, v.reason


def test_a_pen_that_tilts_once_picked_up_still_draws_its_star() -> None:
    from trajgen.tasks.geometry import quat_to_matrix
    from trajgen.tasks.motion.draw_star_with_pen import star_corners

    check = check_of("draw_star_with_pen")
    scene = _scene(ObjectSpec("pen", "pen", 0.15, 0.45))
    half = kind_info("pen", 1.0).centre_height
    corners = np.array(star_corners(-0.1, 0.45, 0.10))
    s = np.linspace(0.0, 1.0, 40)[:, None]
    drawn = np.concatenate([corners[k] + s * (corners[k + 1] - corners[k]) for k in range(5)])
    n_up, n = 100, 100 + len(drawn)
    tilt = math.radians(20.0)  # leaning 20 deg about x from the moment it is lifted
    q = np.array([math.cos(tilt / 2), math.sin(tilt / 2), 0.0, 0.0])
    axis = quat_to_matrix(q)[:, 2]
    pos = np.tile([0.15, 0.45, half], (n, 1))
    pos[50:n_up] = [0.15, 0.45, half + 0.1]
    tip = np.column_stack([drawn, np.zeros(len(drawn))])
    pos[n_up:] = tip + half * axis
    tr = trace_of(
        scene,
        {"pen": pos},
        lowest={"pen": np.concatenate([np.zeros(50), np.full(50, 0.1), np.zeros(len(drawn))])},
        held={"pen": np.arange(n) >= 50},
    )
    quat = tr.quat.copy()
    quat[50:, 0] = q
    tr = replace(tr, quat=quat)
    v = check(tr, scene)
    assert v.success, v.reason
    assert v.measured["lift_tilt_rad"] == pytest.approx(tilt)
