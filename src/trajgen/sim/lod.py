"""Lighter copies of a model for rendering only: meshes a context never draws left out,
or drawn with fewer triangles.

A MuJoCo render context uploads every mesh of its model; on a software renderer
(Mesa llvmpipe) the Panda's 135k visual triangles cost ~10 ms per frame whatever the
image size, and ~90 ms to upload. GL contexts are made from two kinds of copy (and
draw the model itself: a copy is needed only while a context is made):

- without_meshes: the meshes whose every geom is in groups a context never draws get
  no triangles (the images it renders are those of the full model, pixel for pixel);
- decimated: the meshes of geoms in some groups simplified by quadric edge collapse
  (fast-simplification) to a fraction of their triangles, with smooth normals: for
  pictures people look at (the episode video), never for what perception measures.

The copies are only for rendering: their collision data and physics are the model's,
but the rewritten meshes no longer match them.
"""

from __future__ import annotations

import copy
import hashlib
import threading
from collections.abc import Iterable

import mujoco
import numpy as np
from numpy.typing import NDArray

__all__ = ["MIN_FACES", "decimated", "mesh_faces", "without_meshes"]

MIN_FACES = 200
"""Meshes with at most this many triangles are left as they are by decimated()."""

_MESH = int(mujoco.mjtGeom.mjGEOM_MESH)
_SIMPLIFIED: dict[tuple[bytes, int], tuple[NDArray[np.float32], NDArray[np.int32]]] = {}
_CACHE_LIMIT = 256
_LOCK = threading.Lock()


def _meshes_of(model: mujoco.MjModel, groups: frozenset[int], *, only: bool) -> list[int]:
    """Mesh ids used by geoms in groups (only: and by no geom outside them)."""
    inside: set[int] = set()
    outside: set[int] = set()
    for g in range(model.ngeom):
        if int(model.geom_type[g]) != _MESH:
            continue
        mesh = int(model.geom_dataid[g])
        (inside if int(model.geom_group[g]) in groups else outside).add(mesh)
    return sorted(inside - outside if only else inside)


def mesh_faces(model: mujoco.MjModel, groups: Iterable[int]) -> int:
    """Triangles of the meshes drawn by geoms in groups."""
    ids = _meshes_of(model, frozenset(groups), only=False)
    return int(sum(int(model.mesh_facenum[i]) for i in ids))


def without_meshes(model: mujoco.MjModel, groups: Iterable[int]) -> mujoco.MjModel:
    """A copy of model whose meshes used only by geoms in groups have no triangles; a
    context that never draws those groups renders from it what it renders from model."""
    out = copy.copy(model)
    for i in _meshes_of(out, frozenset(groups), only=True):
        out.mesh_facenum[i] = 0
    return out


def decimated(model: mujoco.MjModel, groups: Iterable[int], keep: float) -> mujoco.MjModel:
    """A copy of model whose meshes drawn by geoms in groups keep about `keep` (0 < keep
    <= 1) of their triangles (at least MIN_FACES). Simplified meshes are cached per
    process by content, so the second episode of a scene pays nothing."""
    if not 0.0 < keep <= 1.0:
        raise ValueError(f"keep must be in (0, 1], got {keep}")
    out = copy.copy(model)
    if keep == 1.0:
        return out
    for i in _meshes_of(out, frozenset(groups), only=False):
        _simplify_in_place(out, i, keep)
    return out


def _simplify_in_place(m: mujoco.MjModel, mesh: int, keep: float) -> None:
    va, vn = int(m.mesh_vertadr[mesh]), int(m.mesh_vertnum[mesh])
    fa, fn = int(m.mesh_faceadr[mesh]), int(m.mesh_facenum[mesh])
    na, nn = int(m.mesh_normaladr[mesh]), int(m.mesh_normalnum[mesh])
    target = max(MIN_FACES, round(fn * keep))
    if fn <= target or int(m.mesh_texcoordnum[mesh]) > 0:
        return  # small already, or textured (its texture coordinates would not follow)
    verts = np.asarray(m.mesh_vert[va : va + vn])
    faces = np.asarray(m.mesh_face[fa : fa + fn])
    key = (hashlib.blake2b(verts.tobytes() + faces.tobytes(), digest_size=16).digest(), target)
    with _LOCK:
        if key not in _SIMPLIFIED:
            if len(_SIMPLIFIED) >= _CACHE_LIMIT:
                _SIMPLIFIED.clear()
            _SIMPLIFIED[key] = _simplify(verts, faces, target)
        new_v, new_f = _SIMPLIFIED[key]
    if len(new_v) > min(vn, nn) or len(new_f) >= fn:
        return
    m.mesh_vert[va : va + len(new_v)] = new_v
    m.mesh_vertnum[mesh] = len(new_v)
    m.mesh_normal[na : na + len(new_v)] = _vertex_normals(new_v, new_f)
    m.mesh_normalnum[mesh] = len(new_v)
    m.mesh_face[fa : fa + len(new_f)] = new_f
    m.mesh_facenormal[fa : fa + len(new_f)] = new_f
    m.mesh_facenum[mesh] = len(new_f)


def _simplify(
    verts: NDArray[np.float32], faces: NDArray[np.int32], target: int
) -> tuple[NDArray[np.float32], NDArray[np.int32]]:
    """Weld the vertices a mesh file splits at its hard edges (positions equal to 1 um),
    drop the triangles that collapse, then simplify to about target triangles."""
    import fast_simplification

    welded, index = np.unique(np.round(verts.astype(np.float64), 6), axis=0, return_inverse=True)
    tri = index.reshape(-1)[faces]
    tri = tri[(tri[:, 0] != tri[:, 1]) & (tri[:, 1] != tri[:, 2]) & (tri[:, 0] != tri[:, 2])]
    points, triangles = fast_simplification.simplify(
        welded, tri.astype(np.int32), target_count=target
    )
    return points.astype(np.float32), triangles.astype(np.int32)


def _vertex_normals(verts: NDArray[np.float32], faces: NDArray[np.int32]) -> NDArray[np.float32]:
    """Area-weighted unit normals at the vertices."""
    v = verts.astype(np.float64)
    face_n = np.cross(v[faces[:, 1]] - v[faces[:, 0]], v[faces[:, 2]] - v[faces[:, 0]])
    normals = np.zeros_like(v)
    for k in range(3):
        np.add.at(normals, faces[:, k], face_n)
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    unit: NDArray[np.float32] = (normals / np.maximum(length, 1e-12)).astype(np.float32)
    return unit
