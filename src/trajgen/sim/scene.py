"""Building a MuJoCo model from a scene description (MjSpec, in code).

The world: a table whose top is z = 0 (TABLE gives its extent), a robot
mounted at the origin facing +y on a mount block behind the table's near edge,
two cameras (CAMERAS), no shadows, and the objects of a SceneSpec taken from
the object library. Every object and every named part gets its own
segmentation id; geom_seg maps each geom id to it (0 = not an object).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from trajgen.errors import SceneError
from trajgen.sim.assets import myosuite_object_dir
from trajgen.sim.cloth import add_cloth
from trajgen.sim.heap import return_free_memory
from trajgen.sim.objects import GeomShape, JointSpec, ObjectKind, colour_rgba, get_kind
from trajgen.sim.robot_models import RobotModel, get_robot_model, mount_robot
from trajgen.sim.types import ObjectSpec, SceneSpec, SegmentLabel

__all__ = [
    "CAMERAS",
    "PHYSICS_TIMESTEP",
    "TABLE",
    "BuiltScene",
    "CameraSpec",
    "SceneError",
    "SceneObject",
    "TableSpec",
    "build_scene",
]

PHYSICS_TIMESTEP = 0.002
"""s, the physics step."""


@dataclass(frozen=True)
class TableSpec:
    """The table top (z = 0) as a rectangle in the world frame, m.

    y_min is the edge nearest the robot (the "bottom" of the table as seen by
    the top camera), y_max the far edge ("top"); x_min the left, x_max the right.
    """

    x_min: float
    x_max: float
    y_min: float
    y_max: float
    thickness: float = 0.04

    @property
    def centre(self) -> tuple[float, float]:
        """m, the (x, y) centre of the table top."""
        return ((self.x_min + self.x_max) / 2, (self.y_min + self.y_max) / 2)

    def contains(self, x: float, y: float, margin: float = 0.0) -> bool:
        """Whether (x, y) lies on the table top, at least margin (m) inside its edges."""
        return (
            self.x_min + margin <= x <= self.x_max - margin
            and self.y_min + margin <= y <= self.y_max - margin
        )


TABLE = TableSpec(x_min=-0.6, x_max=0.6, y_min=0.1, y_max=0.9)


@dataclass(frozen=True)
class CameraSpec:
    """A fixed camera: where it is, where it looks, and its default image size.

    pos, target: m in the world frame. up: world direction that appears as
    "up" in the image (approximately). fovy: deg, vertical field of view.
    show_robot: whether the robot is drawn (the top camera stands for the
    paper's wrist camera at the start pose, which never sees the arm).
    """

    name: str
    pos: tuple[float, float, float]
    target: tuple[float, float, float]
    up: tuple[float, float, float]
    fovy: float
    width: int
    height: int
    show_robot: bool

    def mujoco_quat(self) -> NDArray[np.float64]:
        """w-x-y-z orientation of the MuJoCo camera frame (looks along its -z, y up)."""
        p = np.asarray(self.pos, dtype=np.float64)
        f = np.asarray(self.target, dtype=np.float64) - p
        f /= np.linalg.norm(f)
        x = np.cross(f, np.asarray(self.up, dtype=np.float64))
        x /= np.linalg.norm(x)
        y = np.cross(-f, x)
        mat = np.column_stack([x, y, -f])
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, mat.reshape(-1))
        return quat


CAMERAS: dict[str, CameraSpec] = {
    "top": CameraSpec(
        "top", (0.0, 0.46, 1.0), (0.0, 0.46, 0.0), (0.0, 1.0, 0.0), 45.0, 640, 480, False
    ),
    "front": CameraSpec(
        "front", (0.55, 1.45, 0.75), (0.0, 0.35, 0.05), (0.0, 0.0, 1.0), 45.0, 640, 480, True
    ),
    # behind and above the robot, looking along +y: x runs right and y away on screen, as
    # in the model's frame (the front camera faces the robot and mirrors left and right)
    "behind": CameraSpec(
        "behind", (0.0, -0.3, 1.3), (0.0, 0.52, 0.0), (0.0, 0.0, 1.0), 52.0, 640, 480, True
    ),
}


@dataclass(frozen=True)
class SceneObject:
    """One object of a built scene.

    body_id: MuJoCo body. qpos_adr / qvel_adr: start of its free joint in
    qpos / qvel, or -1 when fixed. geom_ids: all its geoms; collision_geom_ids:
    those that collide. seg_id: its own segmentation id; part_seg_ids: part name
    -> id. height: m, standing height (as placed, scaled).
    """

    spec: ObjectSpec
    kind: ObjectKind
    body_id: int
    qpos_adr: int
    qvel_adr: int
    geom_ids: tuple[int, ...]
    collision_geom_ids: tuple[int, ...]
    seg_id: int
    part_seg_ids: dict[str, int]
    height: float

    @property
    def name(self) -> str:
        """The object's unique scene name."""
        return self.spec.name


@dataclass(frozen=True)
class BuiltScene:
    """A compiled scene.

    geom_seg: (ngeom,) int32, segmentation id of each geom (0 = table, robot,
    anything not an object). labels: seg id -> SegmentLabel. robot_geom_ids:
    colliding geoms of the robot. table_geom_id: the table top. mounted: the
    robot, None for a scene built without one (`robot` then raises SceneError).
    """

    model: mujoco.MjModel
    scene: SceneSpec
    mounted: RobotModel | None
    objects: tuple[SceneObject, ...]
    labels: dict[int, SegmentLabel]
    geom_seg: NDArray[np.int32]
    robot_geom_ids: tuple[int, ...]
    table_geom_id: int
    table: TableSpec
    cameras: dict[str, CameraSpec]

    @property
    def robot(self) -> RobotModel:
        """The mounted robot; SceneError for a scene built with robot=None."""
        if self.mounted is None:
            raise SceneError("this scene was built without a robot (build_scene(..., robot=None))")
        return self.mounted

    def object(self, name: str) -> SceneObject:
        """The object called name; raises KeyError naming the scene's objects."""
        for obj in self.objects:
            if obj.name == name:
                return obj
        raise KeyError(
            f"no object {name!r} in the scene; objects: {[o.name for o in self.objects]}"
        )


_GEOM_TYPES = {
    "box": mujoco.mjtGeom.mjGEOM_BOX,
    "cylinder": mujoco.mjtGeom.mjGEOM_CYLINDER,
    "sphere": mujoco.mjtGeom.mjGEOM_SPHERE,
    "capsule": mujoco.mjtGeom.mjGEOM_CAPSULE,
    "ellipsoid": mujoco.mjtGeom.mjGEOM_ELLIPSOID,
    "mesh": mujoco.mjtGeom.mjGEOM_MESH,
}

OBJECT_GROUP = 0
HIDDEN_GROUP = 3
# Light objects give way under grip with MuJoCo's default (mass-scaled) softness.
_OBJECT_SOLREF = (0.004, 1.0)
_OBJECT_SOLIMP = (0.99, 0.999, 0.001, 0.5, 2.0)
_OBJECT_FRICTION = (1.0, 0.01, 0.0001)
_MESH_DENSITY = 500.0  # kg/m^3; mesh kinds take their mass from their volume


def _volume(g: GeomShape, scale: float) -> float:
    a, b, c = (s * scale for s in g.size)
    if g.shape == "box":
        return 8.0 * a * b * c
    if g.shape == "cylinder":
        return math.pi * a * a * 2.0 * b
    if g.shape == "sphere":
        return 4.0 / 3.0 * math.pi * a**3
    if g.shape == "capsule":
        return math.pi * a * a * 2.0 * b + 4.0 / 3.0 * math.pi * a**3
    if g.shape == "ellipsoid":
        return 4.0 / 3.0 * math.pi * a * b * c
    return 0.0


def _base_spec(robot: RobotModel | None, table: TableSpec) -> mujoco.MjSpec:
    spec = mujoco.MjSpec()
    spec.modelname = "trajgen_tabletop"
    spec.option.timestep = PHYSICS_TIMESTEP
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.impratio = 10.0
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.visual.quality.shadowsize = 0
    spec.visual.headlight.ambient = [0.35, 0.35, 0.35]
    spec.visual.headlight.diffuse = [0.45, 0.45, 0.45]
    spec.visual.headlight.specular = [0.0, 0.0, 0.0]
    spec.visual.global_.offwidth = 1280
    spec.visual.global_.offheight = 960
    spec.visual.map.znear = 0.01
    spec.stat.extent = 2.0
    spec.stat.center = [0.0, 0.4, 0.0]
    wb = spec.worldbody
    wb.add_light(
        name="sun",
        pos=[0.3, 0.2, 2.0],
        dir=[-0.15, 0.1, -1.0],
        type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL,
        castshadow=False,
        diffuse=[0.5, 0.5, 0.5],
        specular=[0.1, 0.1, 0.1],
    )
    cx, cy = table.centre
    t = table.thickness
    wb.add_geom(
        name="table",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[(table.x_max - table.x_min) / 2, (table.y_max - table.y_min) / 2, t / 2],
        pos=[cx, cy, -t / 2],
        rgba=[0.72, 0.58, 0.42, 1.0],
        friction=[0.8, 0.005, 0.0001],
        group=1,
    )
    # the mount block reaches from the floor's height (0.6 m below the table top) up to
    # the robot's base
    mount_top = 0.0 if robot is None else robot.base_z
    wb.add_geom(
        name="robot_mount",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[0.16, (table.y_min + 0.25) / 2, (mount_top + 0.6) / 2],
        pos=[0.0, (table.y_min - 0.25) / 2, (mount_top - 0.6) / 2],
        rgba=[0.22, 0.22, 0.24, 1.0],
        group=1,
    )
    wb.add_geom(
        name="floor",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[3.0, 3.0, 0.1],
        pos=[0.0, 0.0, -0.75],
        rgba=[0.35, 0.36, 0.38, 1.0],
        group=1,
    )
    for cam in CAMERAS.values():
        wb.add_camera(name=cam.name, pos=list(cam.pos), quat=list(cam.mujoco_quat()), fovy=cam.fovy)
    if robot is not None:
        mount_robot(spec, robot)
    return spec


def _add_joint(
    body: mujoco.MjsBody, name: str, joint: JointSpec, scale: float, degrees: bool
) -> None:
    slide = joint.kind == "slide"
    # JointSpec angles are rad; the spec's compiler may read angles in degrees
    angle = math.degrees(1.0) if degrees else 1.0
    j = body.add_joint(
        name=name,
        type=mujoco.mjtJoint.mjJNT_SLIDE if slide else mujoco.mjtJoint.mjJNT_HINGE,
        axis=list(joint.axis),
    )
    if joint.range is not None:
        lo, hi = joint.range
        j.range = [lo * scale, hi * scale] if slide else [lo * angle, hi * angle]
        j.limited = mujoco.mjtLimited.mjLIMITED_TRUE
    j.stiffness = [joint.stiffness, 0.0, 0.0]
    j.springref = joint.springref * scale if slide else joint.springref * angle
    j.damping = [joint.damping, 0.0, 0.0]
    j.frictionloss = joint.frictionloss
    j.armature = joint.armature


def _lying_half_height(kind: ObjectKind, scale: float) -> float:
    """m from the upright axis to the lowest point when the kind lies on its side."""
    reach = 0.0
    for g in kind.geoms:
        if not g.collide:
            continue
        if g.shape in ("cylinder", "capsule", "sphere"):
            radial = g.size[0] + math.hypot(g.pos[0], g.pos[1])
        elif g.shape in ("box", "ellipsoid"):
            radial = math.hypot(g.size[0] + abs(g.pos[0]), g.size[1] + abs(g.pos[1]))
        else:
            raise SceneError(f"kind {kind.kind!r} has a mesh and cannot be laid on its side")
        reach = max(reach, radial)
    return reach * scale


def _add_object(
    spec: mujoco.MjSpec, obj: ObjectSpec, kind: ObjectKind
) -> tuple[mujoco.MjsBody, list[tuple[mujoco.MjsGeom, str | None, bool]]]:
    s = float(obj.scale)
    height = kind.height * s
    rgba = list(colour_rgba(obj.colour or kind.colour))
    cy, sy = math.cos(obj.yaw / 2), math.sin(obj.yaw / 2)
    if obj.lying:
        # yaw about z after +90 deg about y: the upright axis points along yaw, on the table
        c45 = math.sqrt(0.5)
        quat = [cy * c45, -sy * c45, cy * c45, sy * c45]
        z = _lying_half_height(kind, s)
    else:
        quat, z = [cy, 0.0, 0.0, sy], height / 2
    body = spec.worldbody.add_body(name=obj.name, pos=[obj.x, obj.y, z], quat=quat)
    if not obj.fixed:
        body.add_freejoint(name=f"{obj.name}/free")
    all_geoms = [*kind.geoms, *(g for link in kind.links for g in link.geoms)]
    total = sum(_volume(g, s) for g in all_geoms if g.collide) or 1.0
    mesh_vol = any(g.shape == "mesh" and g.collide for g in all_geoms)
    out: list[tuple[mujoco.MjsGeom, str | None, bool]] = []
    origin = (0.0, 0.0, height / 2)  # the body origin in the authoring frame
    frames: dict[str | None, tuple[mujoco.MjsBody, tuple[float, float, float]]] = {
        None: (body, origin)
    }
    for link in kind.links:
        if link.parent not in frames:
            raise SceneError(
                f"kind {kind.kind!r}: link {link.name!r} names parent {link.parent!r}, which is "
                f"not an earlier link; links: {[k.name for k in kind.links]}"
            )
        parent, parent_at = frames[link.parent]
        at = (link.pos[0] * s, link.pos[1] * s, link.pos[2] * s)
        child = parent.add_body(
            name=f"{obj.name}/{link.name}",
            pos=[at[i] - parent_at[i] for i in range(3)],
        )
        if link.joint is not None:
            _add_joint(child, f"{obj.name}/{link.name}", link.joint, s, spec.compiler.degree)
        # a fixed object's body has no joint, so MuJoCo would not filter parent-child contacts
        spec.add_exclude(bodyname1=parent.name, bodyname2=child.name)
        frames[link.name] = (child, at)
    for i, g in enumerate(all_geoms):
        owner = next((link.name for link in kind.links if any(g is lg for lg in link.geoms)), None)
        target, at = frames[owner]
        pos = [g.pos[0] * s, g.pos[1] * s, g.pos[2] * s]
        if owner is None:
            pos = [pos[k] - at[k] for k in range(3)]
        geom = target.add_geom(
            name=f"{obj.name}/{g.part or 'body'}/{i}",
            type=_GEOM_TYPES[g.shape],
            pos=pos,
            quat=list(g.quat),
            rgba=list(kind.accent) if g.accent else rgba,
            group=OBJECT_GROUP if g.visual else HIDDEN_GROUP,
        )
        if g.shape == "mesh":
            mesh_name = f"{obj.name}/{g.mesh}"
            spec.add_mesh(
                name=mesh_name,
                file=str(myosuite_object_dir(kind.mesh_dir) / f"{g.mesh}.stl"),
                scale=[s, s, s],
            )
            geom.meshname = mesh_name
        else:
            geom.size = [v * s for v in g.size]
        if g.collide:
            geom.condim = 4
            geom.priority = 1
            geom.friction = list(_OBJECT_FRICTION)
            geom.solref = list(_OBJECT_SOLREF)
            geom.solimp = list(_OBJECT_SOLIMP)
            if mesh_vol:
                geom.density = _MESH_DENSITY
            else:
                geom.mass = kind.mass * s**3 * _volume(g, s) / total
        else:
            geom.contype = 0
            geom.conaffinity = 0
            geom.mass = 0.0
        out.append((geom, g.part, g.collide))
    return body, out


_Added = list[tuple[int, list[tuple[int, str | None, bool]]]]
"""Per scene object: its body id, and (geom id, part or None, collides) of each geom."""


def _compiled(
    scene: SceneSpec, kinds: list[ObjectKind], robot_model: RobotModel | None, table: TableSpec
) -> tuple[mujoco.MjModel, _Added]:
    """The compiled model of the scene and the ids of what each object added; the spec
    is gone when this returns."""
    spec = _base_spec(robot_model, table)
    added: list[tuple[mujoco.MjsBody, list[tuple[mujoco.MjsGeom, str | None, bool]]]] = []
    for o, k in zip(scene.objects, kinds, strict=True):
        if k.cloth is not None:
            body, spheres = add_cloth(
                spec,
                o,
                k.cloth,
                list(colour_rgba(o.colour or k.colour)),
                hand=None if robot_model is None else robot_model.prefix + robot_model.hand_body,
            )
            added.append((body, [(g, None, True) for g in spheres]))
        else:
            added.append(_add_object(spec, o, k))
        if k.mechanism is not None and k.mechanism.build is not None:
            k.mechanism.build(spec, added[-1][0], o)
    model = spec.compile()
    return model, [(b.id, [(g.id, part, c) for g, part, c in gs]) for b, gs in added]


def build_scene(
    scene: SceneSpec, robot: str | None = "panda", table: TableSpec = TABLE
) -> BuiltScene:
    """Compile a scene: table, robot at the origin, cameras and scene.objects.
    robot=None leaves the arm out (a unit test's scene: it compiles in milliseconds).

    Raises SceneError for duplicate names or objects off the table, and
    UnknownObjectError / UnknownRobotModelError naming the valid kinds / robots.
    """
    robot_model = get_robot_model(robot) if robot is not None else None
    names = [o.name for o in scene.objects]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise SceneError(f"object names must be unique; repeated: {dup}")
    kinds = [get_kind(o.kind) for o in scene.objects]
    for o in scene.objects:
        if not table.contains(o.x, o.y):
            raise SceneError(
                f"object {o.name!r} at ({o.x:.3f}, {o.y:.3f}) is off the table; the table top "
                f"spans x in [{table.x_min}, {table.x_max}] m, y in [{table.y_min}, "
                f"{table.y_max}] m"
            )
        if not (0.2 <= o.scale <= 5.0):
            raise SceneError(f"object {o.name!r} has scale {o.scale}; scale must be in [0.2, 5]")
        if "/" in o.name or not o.name:
            raise SceneError(f"object name {o.name!r} must be non-empty and contain no '/'")
    model, added = _compiled(scene, kinds, robot_model, table)
    return_free_memory()  # the spec and the compiler's temporaries are freed now

    labels: dict[int, SegmentLabel] = {}
    geom_seg = np.zeros(model.ngeom, dtype=np.int32)
    objects: list[SceneObject] = []
    next_id = 1
    for o, kind, (bid, geoms) in zip(scene.objects, kinds, added, strict=True):
        colour = o.colour or kind.colour
        seg_id = next_id
        labels[seg_id] = SegmentLabel(seg_id, o.name, kind.category, None, kind.synonyms, colour)
        next_id += 1
        part_ids: dict[str, int] = {}
        for part in kind.parts:
            part_ids[part] = next_id
            labels[next_id] = SegmentLabel(next_id, o.name, kind.category, part, (), colour)
            next_id += 1
        for geom, gpart, _ in geoms:
            geom_seg[geom] = part_ids[gpart] if gpart is not None else seg_id
        # a cloth's centre vertex stands for it but is not a free joint to move it by
        jnt = model.body_jntadr[bid] if kind.cloth is None else -1
        objects.append(
            SceneObject(
                spec=o,
                kind=kind,
                body_id=bid,
                qpos_adr=int(model.jnt_qposadr[jnt]) if jnt >= 0 else -1,
                qvel_adr=int(model.jnt_dofadr[jnt]) if jnt >= 0 else -1,
                geom_ids=tuple(g for g, _, _ in geoms),
                collision_geom_ids=tuple(g for g, _, c in geoms if c),
                seg_id=seg_id,
                part_seg_ids=part_ids,
                height=kind.height * o.scale,
            )
        )
    root = -1 if robot_model is None else model.body(robot_model.prefix + robot_model.base_body).id
    robot_geoms = tuple(
        int(g)
        for g in range(model.ngeom)
        if model.body_rootid[model.geom_bodyid[g]] == root
        and (model.geom_contype[g] or model.geom_conaffinity[g])
    )
    return BuiltScene(
        model=model,
        scene=scene,
        mounted=robot_model,
        objects=tuple(objects),
        labels=labels,
        geom_seg=geom_seg,
        robot_geom_ids=robot_geoms,
        table_geom_id=int(model.geom("table").id),
        table=table,
        cameras=dict(CAMERAS),
    )
