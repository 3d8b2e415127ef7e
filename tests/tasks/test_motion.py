"""The motion-shape and tool tasks: path fits, tool kinds, and end-to-end controls."""

from __future__ import annotations

import math

import numpy as np
import pytest

from trajgen.sim import ObjectSpec, SceneSpec, World
from trajgen.tasks import get_task
from trajgen.tasks.geometry import axis_tilt
from trajgen.tasks.motion import fits
from trajgen.tasks.motion.draw_star_with_pen import star_corners

MODULES = {
    "wipe_plate": "wipe_plate_with_sponge",
    "shake_mustard_bottle": "shake_mustard_bottle",
    "stir_mug_with_spoon": "stir_mug_with_spoon",
    "draw_star_with_pen": "draw_star_with_pen",
    "wipe_table_avoid_plate": "wipe_table_avoid_plate",
    "draw_circle_closed": "draw_circle_closed_gripper",
}


def _dense(corners: np.ndarray, per: int = 30) -> np.ndarray:
    t = np.linspace(0.0, 1.0, per)[:, None]
    return np.concatenate(
        [corners[i] + t * (corners[i + 1] - corners[i]) for i in range(len(corners) - 1)]
    )


def _circle(cx: float, cy: float, r: float, n: int = 200) -> np.ndarray:
    a = np.linspace(0.0, 2 * math.pi, n)
    return np.column_stack([cx + r * np.cos(a), cy + r * np.sin(a)])


def test_star_fit_accepts_pentagram_and_outline_but_not_circle_or_pentagon() -> None:
    rng = np.random.default_rng(1)
    pentagram = _dense(np.array(star_corners(0.1, 0.5, 0.1))) + rng.normal(0, 0.001, (150, 2))
    outline = fits.star_outline((-0.1, 0.45), 0.05, 0.4, per_edge=15)
    for drawn in (pentagram, outline):
        fit = fits.fit_star(drawn)
        assert fit.chamfer < 0.004 and fit.worst_template_gap < 0.006, fit
    assert fits.width_of(pentagram) == pytest.approx(0.1, abs=0.004)
    k = np.arange(6)
    pentagon = np.column_stack(
        [0.05 * np.cos(k * 2 * math.pi / 5), 0.05 * np.sin(k * 2 * math.pi / 5)]
    )
    for other in (_circle(0.0, 0.4, 0.05), _dense(pentagon, 20)):
        fit = fits.fit_star(other)
        # each may pass the Chamfer test alone; no star corner is covered by it
        assert fit.worst_template_gap > 0.015, fit


def test_circle_fit_sweep_and_reversals() -> None:
    pts = _circle(0.0, 0.3, 0.05)[:150]
    fit = fits.fit_circle(pts)
    assert fit.centre == pytest.approx((0.0, 0.3), abs=1e-9)
    assert fit.radius == pytest.approx(0.05) and fit.rms < 1e-9
    assert math.degrees(fits.swept_angle(pts, fit.centre)) == pytest.approx(270, abs=2)
    t = np.linspace(0.0, 3.0, 600)
    assert fits.reversals(0.05 * np.sin(2 * math.pi * t), 0.03) == 6  # 3 cycles
    assert fits.reversals(0.05 * np.sin(2 * math.pi * t[:200]), 0.03) == 2  # 1 cycle
    assert fits.reversals(0.01 * np.sin(2 * math.pi * t), 0.03) == 0  # a wobble
    assert fits.path_length(np.array([[0, 0], [0.3, 0.4]])) == pytest.approx(0.5)


def test_tools_stand_upright_and_their_springs_hold_the_tips_out() -> None:
    scene = SceneSpec(
        (
            ObjectSpec("pen", "pen", -0.2, 0.4, 0.3),
            ObjectSpec("spoon", "spoon", 0.0, 0.4, 1.0),
            ObjectSpec("sponge", "wiping_sponge", 0.2, 0.4),
            ObjectSpec("mug", "stirring_mug", 0.0, 0.6),
        )
    )
    w = World(scene)
    w.step_for(1.5)
    for name in ("pen", "spoon", "mug"):
        assert axis_tilt(w.object_pose(name).quat) < math.radians(2), name
    m, d = w.model, w.data
    for joint in ("pen/tip", "sponge/pad"):
        q = float(d.qpos[m.jnt_qposadr[m.joint(joint).id]])
        assert abs(q) < 0.002, (joint, q)  # resting on the table, not pushed in
    labels = {(lab.object_name, lab.part) for lab in w.labels.values()}
    assert {("pen", "tip"), ("sponge", "pad"), ("mug", "handle")} <= labels
    assert {lab.category for lab in w.labels.values()} >= {"pen", "spoon", "sponge", "mug"}


def test_registered_with_tags_in_the_papers_order() -> None:
    ids = list(MODULES.values())
    for task_id in ids:
        task = get_task(task_id)
        assert {"motion-shape"} & set(task.tags) or {"tool-use"} & set(task.tags)
    from trajgen.tasks import TASKS

    order = [i for i in TASKS if i in ids]
    assert order == ids


# The reference, the null control and the near miss (for its reason) of every task run in
# tests/tasks/test_end_to_end.py.


def _line(a: list[float], b: list[float], n: int) -> list[list[float]]:
    return [[s + (e - s) * (i + 1) / n for s, e in zip(a, b, strict=True)] for i in range(n)]


@pytest.mark.parametrize("arm", ["panda", "sawyer"])
@pytest.mark.parametrize("yaws", ["start", pytest.param("more", marks=pytest.mark.slow)])
def test_each_arm_draws_the_whole_circle_about_its_centre_at_any_one_yaw(
    arm: str, yaws: str
) -> None:
    """The instruction fixes the centre at [0.0, 0.3]: 25 to 35 cm from the base, nearer
    than the Panda's every-yaw band. Drawn with the gripper closed at one yaw held
    throughout (all the task needs), the whole circle is reached at the start yaw (and,
    in the slow tier, at three more), from just above the table to the reference's
    hover height."""
    from trajgen.robots import SimArm
    from trajgen.tasks.motion.draw_circle_closed import CENTRE, DIAMETER_M, HOVER_M

    robot = SimArm(World(SceneSpec(()), robot=arm))
    home = robot.ee_pose().to_list()
    chosen = [home[3]] if yaws == "start" else [math.pi / 2, -math.pi / 4, 0.999 * math.pi]
    for yaw in chosen:
        for z in (0.005, HOVER_M):
            circle = [
                [CENTRE[0] + DIAMETER_M / 2 * math.cos(a), CENTRE[1] + DIAMETER_M / 2 * math.sin(a),
                 z, yaw]
                for a in np.linspace(0.0, 2 * math.pi, 121)
            ]  # fmt: skip
            above = [*circle[0][:2], 0.1, yaw]
            robot.plan(_line(home, above, 50) + _line(above, circle[0], 20) + circle)


def test_chamfer_is_the_all_pairs_definition_bit_for_bit() -> None:
    rng = np.random.default_rng(2)
    for k in (2, 3):
        a, b = rng.normal(0.0, 0.05, (300, k)), rng.normal(0.0, 0.05, (60, k))
        d = np.sqrt(((a[:, None, :] - b[None, :, :]) ** 2).sum(axis=2))
        want = (
            float((d.min(axis=1).mean() + d.min(axis=0).mean()) / 2),
            float(d.min(axis=0).max()),
        )
        assert fits.chamfer(a, b) == want
