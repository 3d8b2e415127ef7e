"""Boxes from the simulator's rendered depth and ids against its true poses."""

import math
from collections.abc import Iterator

import mujoco
import numpy as np
import pytest

from trajgen.perception import Box3D, SimSegmenter, detect, points_to_box
from trajgen.sim.scene import HIDDEN_GROUP
from trajgen.sim.types import ObjectSpec, SceneSpec
from trajgen.sim.world import World

from .scenes import yaw_error

XY_TOL, TOP_TOL, SIZE_TOL, YAW_TOL_DEG = 0.003, 0.002, 0.005, 3.0


def _quat(yaw: float) -> tuple[float, float, float, float]:
    return (math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2))


def _surface_points(world: World, name: str) -> np.ndarray:
    """World points on the rendered geoms of one object (exact corners for
    boxes, dense rims for round shapes)."""
    m, d = world.model, world.data
    pts = []
    ring = np.linspace(0, 2 * math.pi, 720, endpoint=False)
    for g in world.built.object(name).geom_ids:
        if m.geom_group[g] == HIDDEN_GROUP or m.geom_rgba[g][3] == 0:
            continue
        size, kind = m.geom_size[g], mujoco.mjtGeom(int(m.geom_type[g]))
        if kind == mujoco.mjtGeom.mjGEOM_BOX:
            local = (
                np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
                * size
            )
        elif kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
            local = np.concatenate(
                [
                    np.stack([size[0] * np.cos(ring), size[0] * np.sin(ring), np.full(720, z)], 1)
                    for z in (-size[1], size[1])
                ]
            )
        elif kind in (mujoco.mjtGeom.mjGEOM_ELLIPSOID, mujoco.mjtGeom.mjGEOM_SPHERE):
            radii = size if kind == mujoco.mjtGeom.mjGEOM_ELLIPSOID else np.full(3, size[0])
            k = np.arange(4000) + 0.5
            polar, azim = np.arccos(1 - 2 * k / 4000), math.pi * (1 + 5**0.5) * k
            unit = np.stack(
                [np.sin(polar) * np.cos(azim), np.sin(polar) * np.sin(azim), np.cos(polar)], 1
            )
            local = unit * radii
        else:
            pytest.fail(f"geom type {kind} of {name} has no exact outline in this test")
        pts.append(local @ d.geom_xmat[g].reshape(3, 3).T + d.geom_xpos[g])
    return np.concatenate(pts)


def _truth(world: World, name: str) -> Box3D:
    box = points_to_box(_surface_points(world, name))
    assert box is not None
    return box


def _check(measured: Box3D | None, true: Box3D, *, yaw: bool = True) -> None:
    assert measured is not None
    assert (
        math.hypot(measured.center[0] - true.center[0], measured.center[1] - true.center[1])
        <= XY_TOL
    )
    assert abs(measured.top_z - true.top_z) <= TOP_TOL
    assert abs(measured.width - true.width) <= SIZE_TOL
    assert abs(measured.length - true.length) <= SIZE_TOL
    assert abs(measured.height - true.height) <= TOP_TOL
    if yaw:
        assert math.degrees(yaw_error(measured.yaw_width, true.yaw_width, math.pi)) <= YAW_TOL_DEG
        assert math.degrees(yaw_error(measured.yaw_length, true.yaw_length, math.pi)) <= YAW_TOL_DEG


@pytest.fixture(scope="module")
def world() -> Iterator[World]:
    objects = (
        ObjectSpec("sponge_1", "sponge", 0.15, 0.50),
        ObjectSpec("bag_1", "chip_bag", -0.15, 0.62),
        ObjectSpec("can_1", "can", -0.20, 0.35),
        ObjectSpec("can_2", "can", 0.25, 0.30),
        ObjectSpec("sponge_2", "sponge", 0.30, 0.70),
    )
    w = World(SceneSpec(objects=objects), robot=None)
    yield w
    w.close()


def _box_of(world: World, query: str, name: str) -> Box3D | None:
    frame = world.render("top", rgb=False)
    res = detect(frame, query)
    [box] = [b for d, b in zip(res.detections, res.boxes, strict=True) if d.object_name == name]
    return box


@pytest.mark.parametrize("name", ["sponge_1", "bag_1"])
def test_rectangular_objects_over_yaw_0_to_90(world: World, name: str) -> None:
    start = world.object_pose(name).pos.copy()
    try:
        for deg in np.arange(0.0, 90.1, 5.0):
            world.set_object_pose(name, start, _quat(math.radians(float(deg))))
            _check(
                _box_of(world, "sponge" if name.startswith("sponge") else "chip bag", name),
                _truth(world, name),
            )
    finally:
        world.set_object_pose(name, start)


def test_several_objects_at_once(world: World) -> None:
    frame = world.render("top", rgb=False)
    for query in ("sponges", "cans", "chip bag"):
        res = detect(frame, query)
        assert len(res.detections) == (1 if query == "chip bag" else 2)
        for det, box in zip(res.detections, res.boxes, strict=True):
            true = _truth(world, det.object_name)
            _check(box, true, yaw=not true.round)


def test_touching_objects_are_measured_separately(world: World) -> None:
    a, b = world.object_pose("sponge_1").pos.copy(), world.object_pose("sponge_2").pos.copy()
    try:
        world.set_object_pose("sponge_1", (0.10, 0.50, a[2]), _quat(0.0))
        world.set_object_pose("sponge_2", (0.10 + 0.100, 0.50, b[2]), _quat(0.0))  # side by side
        for name in ("sponge_1", "sponge_2"):
            _check(_box_of(world, "sponge", name), _truth(world, name))
    finally:
        world.set_object_pose("sponge_1", a)
        world.set_object_pose("sponge_2", b)


def test_partly_occluded_object(world: World) -> None:
    """A sponge partly hidden under the chip bag (lying across one end of it):
    the visible part still gives its side lengths' direction, and the result
    is reported, never silently dropped."""
    bag, sponge = world.object_pose("bag_1").pos.copy(), world.object_pose("sponge_1").pos.copy()
    try:
        world.set_object_pose("sponge_1", (0.0, 0.55, sponge[2]), _quat(0.0))
        world.set_object_pose("bag_1", (0.0 + 0.05, 0.55, 0.032 + bag[2]), _quat(math.pi / 2))
        frame = world.render("top", rgb=False)
        [det] = [d for d in SimSegmenter().segment(frame, "sponge") if d.object_name == "sponge_1"]
        full = int(np.count_nonzero(frame.segmentation == det.seg_ids[0]))
        res = detect(frame, "sponge")
        box = res.boxes[[d.object_name for d in res.detections].index("sponge_1")]
        true = _truth(world, "sponge_1")
        assert box is not None and full > 0
        # The hidden end shortens the length; the width, top and yaw are still right.
        assert abs(box.width - true.width) <= SIZE_TOL
        assert abs(box.top_z - true.top_z) <= TOP_TOL
        assert math.degrees(yaw_error(box.yaw_length, true.yaw_length, math.pi)) <= YAW_TOL_DEG
        assert box.length < true.length - 0.02
    finally:
        world.set_object_pose("bag_1", bag)
        world.set_object_pose("sponge_1", sponge)
