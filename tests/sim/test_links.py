"""Moving parts: links with hinge and slide joints, springs, limits and segmentation labels."""

import math

import numpy as np
import pytest

from trajgen.sim import ObjectSpec, SceneSpec, World
from trajgen.sim.objects import OBJECT_KINDS
from trajgen.sim.shapes import GeomShape, JointSpec, LinkSpec, ObjectKind

PLUNGER = ObjectKind(
    "test_plunger",
    "plunger",
    (),
    "grey",
    0.2,
    (GeomShape("box", (0.03, 0.03, 0.04), (0.0, 0.0, 0.06)),),
    height=0.10,
    links=(
        LinkSpec(
            "tip",
            (0.0, 0.0, 0.015),
            (GeomShape("cylinder", (0.01, 0.012, 0.0), part="tip"),),
            JointSpec("slide", (0.0, 0.0, 1.0), (-0.01, 0.01), stiffness=300.0, damping=2.0),
        ),
        LinkSpec(
            "knob",
            (0.0, 0.0, 0.11),
            (GeomShape("cylinder", (0.015, 0.01, 0.0), part="knob"),),
            JointSpec("hinge", (0.0, 0.0, 1.0), (0.0, 4.0), frictionloss=0.05),
        ),
    ),
)


@pytest.fixture
def world(monkeypatch: pytest.MonkeyPatch) -> World:
    monkeypatch.setitem(OBJECT_KINDS, PLUNGER.kind, PLUNGER)
    w = World(SceneSpec((ObjectSpec("p", "test_plunger", 0.1, 0.5, fixed=True),)), robot=None)
    return w


def test_links_become_child_bodies_with_their_joints(world: World) -> None:
    m = world.model
    tip = m.joint("p/tip")
    knob = m.joint("p/knob")
    assert m.body("p/tip").parentid == world.built.object("p").body_id
    assert tip.type == 2 and knob.type == 3  # slide, hinge
    assert np.allclose(tip.range, [-0.01, 0.01]) and np.allclose(knob.range, [0.0, 4.0])
    assert tip.stiffness[0] == pytest.approx(300.0)
    # the tip's geom hangs where it was authored: its centre 1.5 cm above the table
    gid = m.geom("p/tip/1").id
    assert world.data.geom_xpos[gid][2] == pytest.approx(0.015, abs=1e-6)


def test_parts_on_links_get_their_own_segmentation_ids(world: World) -> None:
    labels = {(lab.object_name, lab.part) for lab in world.labels.values()}
    assert {("p", None), ("p", "tip"), ("p", "knob")} <= labels


def test_the_spring_pushes_a_displaced_tip_back(world: World) -> None:
    adr = world.model.jnt_qposadr[world.model.joint("p/tip").id]
    world.data.qpos[adr] = 0.008
    world.step_for(0.5)
    assert abs(float(world.data.qpos[adr])) < 0.008 * 0.2


def test_the_hinge_stays_within_its_range(world: World) -> None:
    dof = world.model.jnt_dofadr[world.model.joint("p/knob").id]
    world.data.qvel[dof] = 40.0
    world.step_for(0.5)
    adr = world.model.jnt_qposadr[world.model.joint("p/knob").id]
    assert 0.0 - 0.05 <= float(world.data.qpos[adr]) <= 4.0 + 0.05
    assert math.isfinite(float(world.data.qpos[adr]))
