"""The batched ground-truth trace equals the scalar one it replaced, sample by sample.

A scripted pick-and-place runs on real task scenes (cylinders, a 41-geom bowl, meshes,
cloth, a bottle with a cap on a joint); a step callback computes the scalar probe's
flags at every control tick of the same run, and the recorded trace must hold the same
flags, the same lowest points and give the task's check the same verdict.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from scalar_probe import ScalarProbe

from trajgen.cli.demo import line
from trajgen.robots import SimPanda
from trajgen.sim import World
from trajgen.sim.world import CONTROL_TICK_STEPS
from trajgen.tasks import episode_rng, get_task

TASKS = (
    "pick_rightmost_can",
    "place_apple_in_bowl",
    "move_banana_near_pear",
    "stir_mug_with_spoon",
    "hang_towel_on_rack",
    "open_bottle_cap",
)


def _pick_and_place(world: World, robot: SimPanda) -> None:
    names = world.object_names
    a = world.object_pose(names[0]).pos
    b = world.object_pose(names[-1]).pos
    start = robot.ee_pose().to_list()
    over = [float(a[0]), float(a[1]), 0.2, 0.0]
    down = [float(a[0]), float(a[1]), max(0.02, float(a[2])), 0.0]
    robot.execute(line(start, over, 20))
    robot.execute(line(over, down, 15))
    robot.close_gripper()
    up = [float(a[0]), float(a[1]), 0.2, 0.0]
    robot.execute(line(down, up, 15))
    there = [float(b[0]), float(b[1]), 0.2, 0.0]
    robot.execute(line(up, there, 20))
    robot.execute(line(there, [there[0], there[1], 0.05, 0.0], 15))
    robot.open_gripper()


@pytest.mark.parametrize("task_id", TASKS)
def test_batched_trace_equals_the_scalar_probe(task_id: str) -> None:
    task = get_task(task_id)
    scene = task.build_scene(episode_rng(task_id, 0, 0))
    world = World(scene)
    robot = SimPanda(world)
    scalar = ScalarProbe(world.built)
    expected: list[tuple[np.ndarray, ...]] = []
    steps = [0]

    def probe(w: World) -> None:  # runs before each step: the state after the previous one
        if steps[0] % CONTROL_TICK_STEPS == 0 and steps[0] > 0:
            low = scalar.lowest_z(w.data)
            expected.append((low, *scalar.touching(w.data, low)))
        steps[0] += 1

    world.start_recording()
    world.add_step_callback(probe)
    _pick_and_place(world, robot)
    world.step(1)  # let the callback see the last tick
    trace = world.stop_recording().trace
    ticks = len(expected)
    assert ticks > 500
    got = trace.lowest_z[1 : ticks + 1], trace.touching_table[1 : ticks + 1]
    low, table, rob, pair = (np.stack(x) for x in zip(*expected, strict=True))
    np.testing.assert_allclose(got[0], low, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(got[1], table)
    np.testing.assert_array_equal(trace.touching_robot[1 : ticks + 1], rob)
    np.testing.assert_array_equal(trace.touching[1 : ticks + 1], pair)
    assert rob.any() and table.any(), "the motion should touch the robot and the table"
    scalar_trace = replace(
        trace,
        lowest_z=np.concatenate([trace.lowest_z[:1], low, trace.lowest_z[ticks + 1 :]]),
        touching_table=np.concatenate(
            [trace.touching_table[:1], table, trace.touching_table[ticks + 1 :]]
        ),
        touching_robot=np.concatenate(
            [trace.touching_robot[:1], rob, trace.touching_robot[ticks + 1 :]]
        ),
        touching=np.concatenate([trace.touching[:1], pair, trace.touching[ticks + 1 :]]),
    )
    assert task.check(trace, scene) == task.check(scalar_trace, scene)
    world.close()


def test_state_sample_matches_the_trace_row() -> None:
    scene = get_task("place_apple_in_bowl").build_scene(episode_rng("place_apple_in_bowl", 0, 0))
    world = World(scene)
    world.start_recording()
    world.step(50)
    row = world.state_sample()
    trace = world.recording().trace
    for key, value in (
        ("pos", trace.pos[-1]), ("tcp", trace.tcp[-1]), ("lowest_z", trace.lowest_z[-1]),
        ("touching_table", trace.touching_table[-1]), ("touching", trace.touching[-1]),
        ("gripper_width", trace.gripper_width[-1]), ("gripper_closed", trace.gripper_closed[-1]),
    ):  # fmt: skip
        np.testing.assert_allclose(
            np.asarray(row[key], dtype=float), np.asarray(value, dtype=float), atol=1e-12
        )
