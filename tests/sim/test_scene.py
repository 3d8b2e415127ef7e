import math

import mujoco
import numpy as np
import pytest

from trajgen.sim import (
    OBJECT_KINDS,
    TABLE,
    ObjectSpec,
    SceneError,
    SceneSpec,
    UnknownObjectError,
    UnknownRobotModelError,
    World,
    build_scene,
)
from trajgen.sim.shapes import GeomShape, JointSpec

# kinds modelled standing in or on their fixture (a task places them there), and the towel,
# whose mass lies in its cloth vertices rather than in its body
IN_FIXTURE = {"charger", "tissue", "dimmer"}
CLOTH = {"towel"}
PER_SCENE = 8  # a 4 x 2 grid, 30 cm apart: room for the largest fixtures
KINDS = sorted(OBJECT_KINDS)
SCENES = [
    tuple(
        ObjectSpec(f"{k}_1", k, -0.45 + 0.3 * (i % 4), 0.3 + 0.3 * (i // 4))
        for i, k in enumerate(KINDS[start : start + PER_SCENE])
    )
    for start in range(0, len(KINDS), PER_SCENE)
]


@pytest.fixture(scope="module", params=range(len(SCENES)), ids=lambda i: f"kinds{i}")
def all_kinds_world(request: pytest.FixtureRequest) -> World:
    return World(SceneSpec(SCENES[request.param]), robot=None)


def test_every_kind_rests_on_the_table(all_kinds_world: World) -> None:
    w = all_kinds_world
    w.reset()
    start = {n: w.object_pose(n).pos for n in w.object_names}
    w.step_for(0.5)
    flags = w.contact_probe.now(w.data)
    for i, name in enumerate(w.object_names):
        if w.built.object(name).kind.kind in IN_FIXTURE:
            continue
        moved = np.linalg.norm(w.object_pose(name).pos - start[name])
        assert moved < 0.005, f"{name} moved {moved:.4f} m on its own"
        assert abs(flags.lowest_z[0, i]) < 0.002, f"{name} bottom at {flags.lowest_z[0, i]:.4f} m"
        assert flags.table[0, i], name


def test_objects_have_their_sizes_and_masses(all_kinds_world: World) -> None:
    m = all_kinds_world.model
    for obj in all_kinds_world.built.objects:
        if obj.kind.kind in CLOTH:
            continue
        assert m.body_subtreemass[obj.body_id] == pytest.approx(obj.kind.mass, rel=0.1), obj.name


def test_a_can_is_a_soda_can() -> None:
    world = World(SceneSpec((ObjectSpec("can_1", "can", 0.0, 0.5),)), robot=None)
    g = world.built.object("can_1").collision_geom_ids[0]
    assert world.model.geom_size[g][0] * 2 == pytest.approx(0.066, abs=1e-3)
    assert world.model.geom_size[g][1] * 2 == pytest.approx(0.12, abs=1e-3)


def test_bowl_pan_and_mug_have_their_graspable_parts() -> None:
    parts = {(k.category, p) for k in OBJECT_KINDS.values() for p in k.parts}
    assert {("bowl", "rim"), ("pan", "handle"), ("mug", "handle")} <= parts


def test_table_reaches_in_front_of_the_robot() -> None:
    assert TABLE.contains(0.0, 0.2)
    assert TABLE.contains(0.0, 0.3)
    assert not TABLE.contains(0.0, TABLE.y_min - 0.01)
    assert TABLE.y_min <= 0.15


def test_labels_give_each_object_and_part_its_own_id(all_kinds_world: World) -> None:
    built = all_kinds_world.built
    ids = [o.seg_id for o in built.objects] + [
        i for o in built.objects for i in o.part_seg_ids.values()
    ]
    assert len(ids) == len(set(ids)) == len(built.labels)
    assert 0 not in ids
    parts = {(lab.object_name, lab.part) for lab in built.labels.values() if lab.part}
    assert parts == {(o.name, p) for o in built.objects for p in o.kind.parts}
    for obj in built.objects:
        lab = built.labels[obj.seg_id]
        assert lab.object_name == obj.name and lab.part is None
        assert lab.category == obj.kind.category and lab.colour
        assert set(built.geom_seg[list(obj.geom_ids)]) <= {obj.seg_id, *obj.part_seg_ids.values()}
    assert built.geom_seg[built.table_geom_id] == 0


def test_the_robot_is_unlabelled_and_a_scene_can_leave_it_out() -> None:
    spec = SceneSpec((ObjectSpec("can_1", "can", 0.0, 0.5),))
    with_arm, without = build_scene(spec), build_scene(spec, robot=None)
    assert (
        len(with_arm.robot_geom_ids) > 10
        and not with_arm.geom_seg[[*with_arm.robot_geom_ids]].any()
    )
    assert without.robot_geom_ids == () and without.model.nu == 0 and without.mounted is None
    assert without.model.ngeom < with_arm.model.ngeom
    assert without.labels == with_arm.labels
    with pytest.raises(SceneError, match="built without a robot"):
        _ = without.robot
    world = World(spec, robot=None)
    world.step_for(0.5)
    assert world.object_pose("can_1").pos[2] == pytest.approx(0.06, abs=2e-3)
    assert world.render("top", rgb=False, width=64, height=48).segmentation is not None
    with pytest.raises(SceneError, match="without a robot"):
        world.tcp_pose()


def test_unknown_kind_and_robot_name_the_valid_ones() -> None:
    with pytest.raises(UnknownObjectError, match=r"valid kinds: .*'bowl'.*'can'"):
        build_scene(SceneSpec((ObjectSpec("x", "teapot", 0.0, 0.5),)))
    with pytest.raises(UnknownRobotModelError, match="robot models: \\['panda', 'sawyer'\\]"):
        build_scene(SceneSpec(()), robot="ur5e")


def test_bad_scenes_are_refused() -> None:
    with pytest.raises(SceneError, match="repeated: \\['a'\\]"):
        build_scene(SceneSpec((ObjectSpec("a", "can", 0, 0.5), ObjectSpec("a", "can", 0.2, 0.5))))
    with pytest.raises(SceneError, match="off the table"):
        build_scene(SceneSpec((ObjectSpec("a", "can", 0.0, 1.5),)))
    with pytest.raises(KeyError, match="valid colours"):
        build_scene(SceneSpec((ObjectSpec("a", "can", 0.0, 0.5, colour="mauve"),)))


def test_same_spec_builds_the_same_scene() -> None:
    spec = SceneSpec(
        (ObjectSpec("c", "can", 0.1, 0.5, yaw=0.3), ObjectSpec("b", "bowl", -0.2, 0.4))
    )
    a, b = World(spec, robot=None), World(spec, robot=None)
    assert np.array_equal(a.data.qpos, b.data.qpos)
    assert np.array_equal(a.model.geom_size, b.model.geom_size)
    a.step(200)
    b.step(200)
    assert np.array_equal(a.data.qpos, b.data.qpos)
    assert a.object_pose("c").yaw == pytest.approx(0.3, abs=1e-3)


def test_containers_hold_what_should_fit() -> None:
    w = World(
        SceneSpec(
            (
                ObjectSpec("bowl", "bowl", -0.15, 0.5),
                ObjectSpec("apple", "apple", 0.25, 0.6),
                ObjectSpec("cup", "cup", 0.15, 0.5),
                ObjectSpec("ball", "ball", 0.3, 0.3),
            )
        ),
        robot=None,
    )
    w.set_object_pose("apple", [-0.15, 0.5, 0.12])
    w.set_object_pose("ball", [0.15, 0.5, 0.15])
    w.step_for(1.5)
    apple, ball = w.object_pose("apple").pos, w.object_pose("ball").pos
    assert np.hypot(apple[0] + 0.15, apple[1] - 0.5) < 0.03 and apple[2] < 0.06
    assert np.hypot(ball[0] - 0.15, ball[1] - 0.5) < 0.015 and ball[2] < 0.04


def test_yawed_objects_and_fixed_objects() -> None:
    w = World(
        SceneSpec(
            (
                ObjectSpec("bag", "chip_bag", 0.0, 0.5, yaw=math.pi / 2),
                ObjectSpec("plate", "plate", 0.2, 0.5, fixed=True),
            )
        ),
        robot=None,
    )
    bag = w.built.object("bag")
    assert bag.qpos_adr >= 0 and w.built.object("plate").qpos_adr == -1
    xmat = w.data.xmat[bag.body_id].reshape(3, 3)
    assert abs(xmat[1, 0]) == pytest.approx(1.0, abs=1e-6)  # long side along y
    assert w.model.body_jntnum[w.built.object("plate").body_id] == 0
    assert w.model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
    assert w.model.opt.impratio == 10.0


def test_geom_forms_and_joint_kinds_name_the_valid_ones() -> None:
    with pytest.raises(ValueError, match="geom shape 'cone'; valid shapes: box, cylinder"):
        GeomShape("cone", (0.1, 0.1, 0.1))  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="a mesh file is given for shape 'mesh' only"):
        GeomShape("mesh", (1.0, 1.0, 1.0))
    with pytest.raises(ValueError, match="joint kind 'ball'; valid kinds: hinge, slide"):
        JointSpec("ball")  # type: ignore[arg-type]
