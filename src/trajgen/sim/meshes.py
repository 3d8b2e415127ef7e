"""The surface points of an object kind's mesh geoms, as the simulator loads them.

A mesh file is read once, by MuJoCo: the points are the vertices of the compiled
model's mesh placed where the scene places that geom, so what the tasks measure
(surface gaps, footprints) is the geometry that is simulated.
"""

from __future__ import annotations

import math
from functools import cache

import mujoco
import numpy as np
from numpy.typing import NDArray

from trajgen.sim.assets import myosuite_object_dir
from trajgen.sim.shapes import GeomShape, ObjectKind

__all__ = ["extent_along_z", "mesh_points"]


def extent_along_z(
    model: mujoco.MjModel, data: mujoco.MjData, base: str, bodies: frozenset[str]
) -> float:
    """m, the furthest the colliding geoms of the named bodies reach along body base's z
    axis from its origin, in the pose of data (mesh vertices, or box corners of
    primitive geoms). Measures a gripper's facts (finger length, pad depth) from its
    model."""
    b = model.body(base).id
    rot, origin = data.xmat[b].reshape(3, 3), data.xpos[b]
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
    far = -math.inf
    for g in range(model.ngeom):
        if model.body(model.geom_bodyid[g]).name not in bodies:
            continue
        if not (model.geom_contype[g] or model.geom_conaffinity[g]):
            continue
        if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH:
            mesh = model.geom_dataid[g]
            a, n = model.mesh_vertadr[mesh], model.mesh_vertnum[mesh]
            verts = model.mesh_vert[a : a + n]
        else:
            verts = corners * model.geom_size[g]
        pts = verts @ data.geom_xmat[g].reshape(3, 3).T + data.geom_xpos[g]
        far = max(far, float(((pts - origin) @ rot)[:, 2].max()))
    return far


def mesh_points(kind: ObjectKind, geom: GeomShape) -> NDArray[np.float64]:
    """(V, 3) m, the vertices of one of kind's mesh geoms at scale 1 in the kind's
    authoring frame (footprint centre, z up). ValueError for a geom that is no mesh."""
    if geom.shape != "mesh":
        raise ValueError(f"geom {geom!r} of kind {kind.kind!r} is not a mesh")
    pts = _placed(kind.mesh_dir, geom.mesh, geom.size, geom.pos, geom.quat)
    return pts.copy()


@cache
def _placed(
    mesh_dir: str,
    mesh: str,
    size: tuple[float, float, float],
    pos: tuple[float, float, float],
    quat: tuple[float, float, float, float],
) -> NDArray[np.float64]:
    spec = mujoco.MjSpec()
    spec.add_mesh(
        name="m", file=str(myosuite_object_dir(mesh_dir) / f"{mesh}.stl"), scale=list(size)
    )
    body = spec.worldbody.add_body(name="b")
    body.add_geom(type=mujoco.mjtGeom.mjGEOM_MESH, meshname="m", pos=list(pos), quat=list(quat))
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    start, count = int(model.mesh_vertadr[0]), int(model.mesh_vertnum[0])
    verts = np.asarray(model.mesh_vert[start : start + count], dtype=np.float64)
    out: NDArray[np.float64] = verts @ data.geom_xmat[0].reshape(3, 3).T + data.geom_xpos[0]
    return out
