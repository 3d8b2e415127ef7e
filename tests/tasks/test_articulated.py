"""The articulated, insertion and cloth tasks: mechanisms in the real world, checks on
recorded traces, scenes seeded and registered; references on extra seeds in the slow tier."""

from __future__ import annotations

import importlib
import math

import mujoco
import numpy as np
import pytest

from trajgen.agent.config import EpisodeConfig
from trajgen.robots import SimPanda, top_down_quat
from trajgen.sim import ObjectSpec, SceneSpec, World
from trajgen.sim.cloth import vertex_body
from trajgen.sim.fixture_mechanisms import CAP_UNLOCK_RAD, CHARGER_RELEASE_N
from trajgen.sim.kinds_fixtures import CHARGER_OFFSET_X
from trajgen.tasks.registry import TASKS
from trajgen.tasks.seeding import episode_rng
from trajgen.wiring import run_episode

MODULES = (
    "open_bottle_cap",
    "insert_bread_into_toaster",
    "unplug_charger",
    "take_out_tissue",
    "lower_lamp_brightness",
    "hang_towel_on_rack",
)
TASK_IDS = {m: importlib.import_module(f"trajgen.tasks.articulated.{m}").TASK.id for m in MODULES}


def _module(name: str):  # type: ignore[no-untyped-def]
    return importlib.import_module(f"trajgen.tasks.articulated.{name}")


@pytest.mark.parametrize("name", MODULES)
def test_registered_seeded_and_buildable(name: str) -> None:
    task = _module(name).TASK
    assert TASKS[task.id] is task
    a = task.build_scene(episode_rng(task.id, 0, 0))
    b = task.build_scene(episode_rng(task.id, 0, 0))
    c = task.build_scene(episode_rng(task.id, 1, 0))
    assert a == b and a != c
    World(a).close()


@pytest.mark.parametrize("name", MODULES)
def test_a_still_scene_fails_the_check(name: str) -> None:
    task = _module(name).TASK
    w = World(task.build_scene(episode_rng(task.id, 0, 0)))
    w.start_recording()
    w.step_for(1.2)
    verdict = task.check(w.stop_recording().trace, w.built.scene)
    assert not verdict.success, verdict.reason


def _cap_world() -> World:
    return World(SceneSpec((ObjectSpec("bottle", "capped_bottle", 0.0, 0.5, fixed=True),)))


def test_cap_lifts_only_after_the_thread_is_undone() -> None:
    w = _cap_world()
    m, d = w.model, w.data
    hinge = m.jnt_qposadr[m.joint("bottle/cap").id]
    d.xfrc_applied[m.body("bottle/cap").id, 2] = 5.0
    w.step_for(0.3)
    assert w.signals()["bottle/cap_lift"] < 0.002 and w.signals()["bottle/locked"] == 1.0
    d.qpos[hinge] = CAP_UNLOCK_RAD - 0.2
    w.step_for(0.2)
    assert w.signals()["bottle/locked"] == 1.0
    d.qpos[hinge] = CAP_UNLOCK_RAD + 0.2
    w.step_for(0.3)
    assert w.signals()["bottle/locked"] == 0.0 and w.signals()["bottle/cap_lift"] > 0.05
    w.reset()
    assert w.signals()["bottle/locked"] == 1.0


def test_cap_check_needs_the_unlock() -> None:
    task = _module("open_bottle_cap").TASK
    w = _cap_world()
    hinge = w.model.jnt_qposadr[w.model.joint("bottle/cap").id]
    w.start_recording()
    w.data.qpos[hinge] = math.radians(300)
    w.step_for(0.1)
    assert not task.check(w.recording().trace, w.built.scene).success
    # one full turn undoes a common screw cap's thread: 380 deg is open, not only 450
    w.data.qpos[hinge] = math.radians(380)
    w.step_for(0.1)
    assert task.check(w.recording().trace, w.built.scene).success
    assert math.isclose(CAP_UNLOCK_RAD, 2 * math.pi)


def test_charger_is_held_until_pulled_harder_than_the_threshold() -> None:
    w = World(
        SceneSpec(
            (
                ObjectSpec("strip", "extension_plug", 0.0, 0.5, fixed=True),
                ObjectSpec("charger", "charger", CHARGER_OFFSET_X, 0.5),
            )
        )
    )
    cid = w.built.object("charger").body_id
    z0 = w.object_pose("charger").pos[2]
    w.data.xfrc_applied[cid, 2] = CHARGER_RELEASE_N * 0.7
    w.step_for(0.3)
    assert w.signals()["charger/held"] == 1.0
    assert abs(w.object_pose("charger").pos[2] - z0) < 0.002
    w.data.xfrc_applied[cid, 2] = CHARGER_RELEASE_N * 1.3
    w.step_for(0.3)
    assert w.signals()["charger/held"] == 0.0 and w.object_pose("charger").pos[2] > z0 + 0.05


def test_dimmer_check_reads_the_direction() -> None:
    task = _module("lower_lamp_brightness").TASK
    scene = task.build_scene(episode_rng(task.id, 0, 0))
    # any deliberate anticlockwise turn dims (8 deg does, 3 deg is a nudge)
    for turn, ok in (
        (math.radians(40), True),
        (-math.radians(40), False),
        (math.radians(8), True),
        (math.radians(3), False),
    ):
        w = World(scene)
        adr = w.model.jnt_qposadr[w.model.joint("dimmer/knob").id]
        w.start_recording()
        w.data.qpos[adr] = turn
        w.step_for(0.05)
        assert task.check(w.recording().trace, scene).success is ok, turn


def test_the_lamp_never_stands_in_the_way_of_the_arm_turning_its_knob() -> None:
    """Over seeds, an arm gripping the knob (at the twist's start and end yaw) clears the
    lamp: its shade must not overhang the forearm."""
    lamp_mod = _module("lower_lamp_brightness")
    task = lamp_mod.TASK
    turn = math.radians(90.0)
    for seed in range(20):
        w = World(task.build_scene(episode_rng(task.id, 0, seed)))
        m, d = w.model, w.data
        p = SimPanda(w)
        knob = w.object_pose("dimmer").pos
        lamp = [g for g in range(m.ngeom) if m.geom_bodyid[g] == w.built.object("lamp").body_id]
        lamp = [g for g in lamp if m.geom_contype[g] or m.geom_conaffinity[g]]
        yaw0 = lamp_mod.start_yaw(float(knob[0]), float(knob[1]), turn)
        for yaw in (yaw0, yaw0 + turn):
            q0 = d.qpos[w.arm_qpos_adr].copy()
            r = p.ik.solve(np.array([knob[0], knob[1], 0.051]), top_down_quat(yaw), q0)
            assert r.converged, (seed, yaw)
            d.qpos[w.arm_qpos_adr] = r.q
            mujoco.mj_forward(m, d)
            gap = min(
                mujoco.mj_geomDistance(m, d, a, b, 0.1, None)
                for a in lamp
                for b in w.built.robot_geom_ids
            )
            assert gap > 0.003, (seed, yaw, gap)
        w.close()


def test_towel_lies_flat_and_a_dropped_towel_fails() -> None:
    task = _module("hang_towel_on_rack").TASK
    scene = task.build_scene(episode_rng(task.id, 0, 0))
    w = World(scene)
    w.start_recording()
    w.step_for(0.5)
    trace = w.stop_recording().trace
    verts = trace.signal("towel/vertices")
    assert verts.shape[1:] == (35, 3)
    assert np.ptp(verts[-1, :, 2]) < 0.003  # flat on the table
    verdict = task.check(trace, scene)
    assert not verdict.success and "table" in verdict.reason


def _towel_edge(closed_above: bool) -> tuple[World, SimPanda, int]:
    """A towel alone; the hand comes down over the middle of its far edge and closes
    there (or closes 8 cm above it and then comes down to 2 cm above the table)."""
    w = World(SceneSpec((ObjectSpec("towel", "towel", 0.0, 0.4),)))
    p = SimPanda(w)
    edge = w.model.body(vertex_body("towel", 2 * 7 + 6)).id
    x, y, _ = w.data.xpos[edge]
    yaw = math.pi / 4  # diagonal to the grid: the open fingers land between the beads

    def to(z: float, n: int = 30) -> None:
        a = p.ee_pose().to_list()
        b = [x, y, z, yaw]
        p.execute([[a[i] + (b[i] - a[i]) * (k + 1) / n for i in range(4)] for k in range(n)])

    to(0.10)
    if closed_above:
        p.close_gripper()
        to(0.03)
    else:
        to(0.017)
        p.close_gripper()
    to(0.35)
    return w, p, edge


def test_closing_on_the_towel_holds_it_and_opening_lets_go() -> None:
    w, p, edge = _towel_edge(closed_above=False)
    assert w.signals()["towel/held"] == 1.0
    assert w.data.xpos[edge][2] > 0.33  # carried with the hand
    # all of it hangs clear of the table (a vertex's sphere is 9 mm)
    assert w.signals()["towel/vertices"][:, 2].min() > 0.03
    p.open_gripper()
    w.step_for(1.0)
    # dropped in a heap on the table
    assert w.signals()["towel/held"] == 0.0
    assert w.signals()["towel/vertices"][:, 2].max() < 0.1
    w.reset()
    assert w.signals()["towel/held"] == 0.0


def test_fingers_closed_in_the_air_do_not_pick_up_the_towel() -> None:
    w, _, edge = _towel_edge(closed_above=True)
    assert w.signals()["towel/held"] == 0.0 and w.data.xpos[edge][2] < 0.03


# The reference (seed 0), the null control and the near miss of every task run in
# tests/tasks/test_end_to_end.py; here, the seeds a reference once failed on.
@pytest.mark.slow
@pytest.mark.parametrize(
    ("name", "seed"),
    # the towel's reference once dropped it on seeds 1 and 2; the lamp's clipped the shade on 5
    [("hang_towel_on_rack", 1), ("hang_towel_on_rack", 2), ("lower_lamp_brightness", 5)],
)
def test_reference_succeeds_on_the_seeds_it_once_failed(name: str, seed: int) -> None:
    config = EpisodeConfig(video=False, max_attempts=1)
    rec = run_episode(_module(name).TASK, llm=None, trial=0, seed=seed, config=config)
    gt = rec.attempts[-1].ground_truth
    assert gt is not None and rec.success_ground_truth, gt
