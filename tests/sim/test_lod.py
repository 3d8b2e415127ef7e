"""Lighter render copies of a model: meshes left out where a context never draws them,
and decimated robot meshes for the video that look like the full ones."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from trajgen.cli.demo import line
from trajgen.robots import SimPanda
from trajgen.sim import World
from trajgen.sim.cameras import ROBOT_GROUP, RenderContext
from trajgen.sim.lod import MIN_FACES, decimated, mesh_faces, without_meshes
from trajgen.sim.scene import HIDDEN_GROUP
from trajgen.tasks import episode_rng, get_task

_TWO_GROUPS = """
<mujoco>
  <asset>
    <mesh name="cube" vertex="0 0 0 1 0 0 0 1 0 0 0 1 1 1 0 1 0 1 0 1 1 1 1 1"/>
    <mesh name="shared" vertex="0 0 0 1 0 0 0 1 0 0 0 1"/>
  </asset>
  <worldbody>
    <geom name="robot_only" type="mesh" mesh="cube" group="2"/>
    <geom name="robot_shared" type="mesh" mesh="shared" group="2" pos="2 0 0"/>
    <geom name="object_shared" type="mesh" mesh="shared" group="0" pos="4 0 0"/>
  </worldbody>
</mujoco>
"""


def test_without_meshes_empties_only_meshes_no_drawn_geom_uses() -> None:
    model = mujoco.MjModel.from_xml_string(_TWO_GROUPS)
    faces = model.mesh_facenum.copy()
    light = without_meshes(model, (ROBOT_GROUP,))
    cube, shared = model.mesh("cube").id, model.mesh("shared").id
    assert light.mesh_facenum[cube] == 0  # only a robot geom draws it
    assert light.mesh_facenum[shared] == faces[shared] > 0  # an object geom draws it too
    np.testing.assert_array_equal(model.mesh_facenum, faces)  # the model is untouched
    assert mesh_faces(light, (ROBOT_GROUP,)) == faces[shared]


def test_decimated_rejects_a_share_out_of_range() -> None:
    model = mujoco.MjModel.from_xml_string(_TWO_GROUPS)
    for keep in (0.0, -0.1, 1.5):
        with pytest.raises(ValueError, match=r"keep must be in \(0, 1\]"):
            decimated(model, (ROBOT_GROUP,), keep)


@pytest.fixture(scope="module")
def world():  # type: ignore[no-untyped-def]
    task = get_task("pick_rightmost_can")
    w = World(task.build_scene(episode_rng(task.id, 0, 0)))
    robot = SimPanda(w)
    robot.execute(line(robot.ee_pose().to_list(), [0.05, 0.45, 0.12, 0.4], 20))
    yield w
    w.close()


def _render(model: mujoco.MjModel, world: World, camera: str) -> tuple[np.ndarray, np.ndarray]:
    ctx = RenderContext(model)
    try:
        opt = mujoco.MjvOption()
        opt.geomgroup[HIDDEN_GROUP] = 0
        ctx.update(world.data, model.camera(camera).id, opt)
        rgb = ctx.rgb(320, 240)
        ids, _ = ctx.ids_and_depth(320, 240, want_ids=True, want_depth=False)
    finally:
        ctx.close()
    assert ids is not None
    return rgb, ids


def test_decimated_robot_looks_like_the_full_one(world: World) -> None:
    m = world.model
    full_faces = mesh_faces(m, (ROBOT_GROUP,))
    before = m.mesh_facenum.copy()
    light = decimated(m, (ROBOT_GROUP,), 0.15)
    np.testing.assert_array_equal(m.mesh_facenum, before)  # a copy: the world's model stays
    n_meshes = len({int(m.geom_dataid[g]) for g in range(m.ngeom) if m.geom_group[g] == 2})
    assert mesh_faces(light, (ROBOT_GROUP,)) <= 0.15 * full_faces * 1.05 + MIN_FACES * n_meshes
    assert mesh_faces(light, (ROBOT_GROUP,)) < 0.3 * full_faces
    for camera in ("behind", "front"):
        rgb_full, ids_full = _render(m, world, camera)
        rgb_light, ids_light = _render(light, world, camera)
        robot_geoms = np.flatnonzero(m.geom_group == ROBOT_GROUP)

        def arm(ids: np.ndarray) -> np.ndarray:
            is_geom = ids[..., 1] == int(mujoco.mjtObj.mjOBJ_GEOM)
            return is_geom & np.isin(ids[..., 0], robot_geoms)  # noqa: B023

        full, lite = arm(ids_full), arm(ids_light)
        assert full.sum() > 2000  # the arm is in view
        iou = (full & lite).sum() / (full | lite).sum()
        assert iou > 0.98, f"{camera}: the arm's outline moved (IoU {iou:.3f})"
        diff = np.abs(rgb_full.astype(int) - rgb_light.astype(int)).mean()
        assert diff < 1.5, f"{camera}: mean colour difference {diff:.2f} of 255"


def test_decimated_twice_gives_the_same_meshes(world: World) -> None:
    a = decimated(world.model, (ROBOT_GROUP,), 0.15)
    b = decimated(world.model, (ROBOT_GROUP,), 0.15)
    np.testing.assert_array_equal(a.mesh_facenum, b.mesh_facenum)
    np.testing.assert_array_equal(a.mesh_vert, b.mesh_vert)
    np.testing.assert_array_equal(a.mesh_face, b.mesh_face)
    full = decimated(world.model, (ROBOT_GROUP,), 1.0)
    np.testing.assert_array_equal(full.mesh_facenum, world.model.mesh_facenum)
