"""The object library is the one registry of a kind's geometry, mechanism, cloth and
container; the simulator builds from it and the tasks read it."""

import numpy as np
import pytest

from trajgen.sim import ObjectSpec, SceneSpec, World
from trajgen.sim.meshes import mesh_points
from trajgen.sim.objects import OBJECT_KINDS, get_kind
from trajgen.tasks.kinds import kind_info


def test_mechanisms_and_cloth_come_from_the_kind_entry() -> None:
    carriers = {k for k, spec in OBJECT_KINDS.items() if spec.mechanism or spec.cloth}
    assert carriers == {"capped_bottle", "charger", "towel"}
    world = World(
        SceneSpec(
            (
                ObjectSpec("bottle", "capped_bottle", -0.2, 0.5),
                ObjectSpec("towel", "towel", 0.15, 0.45),
                ObjectSpec("can", "can", 0.3, 0.7),
            )
        ),
        robot=None,
    )
    assert len(world.mechanisms) == 2
    signals = world.signals()
    assert {"bottle/locked", "bottle/cap_lift", "towel/vertices", "towel/held"} <= set(signals)
    cloth = get_kind("towel").cloth
    assert cloth is not None and signals["towel/vertices"].shape == (cloth.nx * cloth.ny, 3)


def test_containers_are_library_data_scaled_by_the_tasks() -> None:
    assert {k for k, spec in OBJECT_KINDS.items() if spec.container} == {"bowl", "cup"}
    bowl = get_kind("bowl").container
    info = kind_info("bowl", 1.5).container
    assert bowl is not None and info is not None
    assert info.inner_radius == pytest.approx(1.5 * bowl.inner_radius)
    assert info.rim_height == pytest.approx(1.5 * bowl.rim_height)
    assert kind_info("can").container is None


def test_mesh_points_are_where_the_scene_simulates_the_mesh() -> None:
    kind = get_kind("banana")
    world = World(SceneSpec((ObjectSpec("b", "banana", 0.1, 0.5),)), robot=None)
    m, d = world.model, world.data
    obj = world.built.object("b")
    meshes = [g for g in kind.geoms if g.shape == "mesh"]
    mesh_geoms = [int(g) for g in obj.geom_ids if m.geom_type[g] == 7]  # mjGEOM_MESH
    assert len(mesh_geoms) == len(meshes) > 0
    for gid, geom in zip(mesh_geoms, meshes, strict=True):
        mid = int(m.geom_dataid[gid])
        start, n = int(m.mesh_vertadr[mid]), int(m.mesh_vertnum[mid])
        placed = m.mesh_vert[start : start + n] @ d.geom_xmat[gid].reshape(3, 3).T
        placed = placed + d.geom_xpos[gid]
        expected = mesh_points(kind, geom) + np.array([0.1, 0.5, 0.0])
        assert np.allclose(placed, expected, atol=1e-6)
