"""Ground-truth geometric queries: lowest points and 1 mm proximity checks, in batches.

"In contact" means closer than 1 mm by mj_geomDistance (the contact list misses
contacts at small gaps). The probe works on recorded geom poses, many samples at
once: lowest points are closed-form per geom type, vectorised over samples and
geoms; candidate pairs are pruned with bounding spheres; an object clearly resting
on the table top (its lowest point well inside the 1 mm band, over the table) is
decided from that geometry; only the remaining candidates call mj_geomDistance, on
a scratch MjData holding the sample's geom poses, and only until a flag is known.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from trajgen.sim.scene import BuiltScene

__all__ = ["TOUCH_DISTANCE", "ContactFlags", "ContactProbe"]

TOUCH_DISTANCE = 0.001
"""m, two surfaces closer than this touch."""

_CLEAR = 1e-4
"""m, how far inside the 1 mm band a geom's lowest point must lie (over the table) for
the table flag to be decided without mj_geomDistance; closer calls go to MuJoCo."""

_SPHERE = int(mujoco.mjtGeom.mjGEOM_SPHERE)
_CAPSULE = int(mujoco.mjtGeom.mjGEOM_CAPSULE)
_ELLIPSOID = int(mujoco.mjtGeom.mjGEOM_ELLIPSOID)
_CYLINDER = int(mujoco.mjtGeom.mjGEOM_CYLINDER)
_BOX = int(mujoco.mjtGeom.mjGEOM_BOX)
_MESH = int(mujoco.mjtGeom.mjGEOM_MESH)


@dataclass(frozen=True)
class ContactFlags:
    """Geometry of T samples of N objects.

    lowest_z: (T, N) m, lowest point of each object's colliding geometry.
    table, robot: (T, N) bool, within 1 mm of the table top / any robot geom.
    pair: (T, N, N) bool, symmetric, objects within 1 mm of each other.
    """

    lowest_z: NDArray[np.float64]
    table: NDArray[np.bool_]
    robot: NDArray[np.bool_]
    pair: NDArray[np.bool_]


class ContactProbe:
    """Lowest points and touching flags of a built scene's objects, from geom poses.

    geom_ids: the geoms whose poses a sample needs (objects', robot's, the table);
    record d.geom_xpos[geom_ids] and d.geom_xmat[geom_ids] per sample and give them to
    evaluate(), or ask about the current state with now().
    """

    def __init__(self, built: BuiltScene) -> None:
        m = built.model
        self._m = m
        self._scratch = mujoco.MjData(m)
        self._n = n = len(built.objects)
        obj_geoms = [np.asarray(o.collision_geom_ids, dtype=np.int64) for o in built.objects]
        for o, g in zip(built.objects, obj_geoms, strict=True):
            if g.size == 0:
                raise ValueError(f"object {o.name!r} has no colliding geometry")
        own = np.concatenate(obj_geoms) if n else np.zeros(0, dtype=np.int64)
        robot = np.asarray(built.robot_geom_ids, dtype=np.int64)
        self.geom_ids: NDArray[np.int64] = np.concatenate(
            [own, robot, [built.table_geom_id]]
        ).astype(np.int64)
        k = own.size
        self._n_own = k
        self._owner = np.repeat(np.arange(n), [g.size for g in obj_geoms]).astype(np.int64)
        self._starts = np.cumsum([0] + [g.size for g in obj_geoms[:-1]]).astype(np.int64)
        self._table_local = self.geom_ids.size - 1
        rb = m.geom_rbound[self.geom_ids].astype(np.float64)
        self._rbound = rb
        # lowest point of each object geom: indices (into the object geoms) per type
        types = m.geom_type[own].astype(np.int64)
        self._size = m.geom_size[own].astype(np.float64)
        self._by_type = {t: np.flatnonzero(types == t) for t in np.unique(types)}
        mesh_local = self._by_type.get(_MESH, np.zeros(0, dtype=np.int64))
        self._mesh_verts_of: dict[int, NDArray[np.float64]] = {}
        for i in mesh_local:
            mid = m.geom_dataid[own[i]]
            a, c = m.mesh_vertadr[mid], m.mesh_vertnum[mid]
            self._mesh_verts_of[int(i)] = np.array(m.mesh_vert[a : a + c], dtype=np.float64)
        # the table top: a box; its top face height and half extents in x, y (world-aligned)
        tg = built.table_geom_id
        self._table_top = float(
            (m.geom_pos[tg][2] if m.geom_bodyid[tg] == 0 else np.nan) + m.geom_size[tg][2]
        )
        self._table_xy = np.array(m.geom_pos[tg][:2], dtype=np.float64)
        self._table_half = np.array(m.geom_size[tg][:2], dtype=np.float64)
        # the object geoms of each object (local indices)
        self._geoms_of = [np.flatnonzero(self._owner == i) for i in range(n)]

    # --- one state -------------------------------------------------------------------
    def now(self, d: mujoco.MjData) -> ContactFlags:
        """Flags of the current state (T = 1)."""
        g = self.geom_ids
        return self.evaluate(d.geom_xpos[g][None], d.geom_xmat[g][None])

    # --- batches (arrays are kept as per-component planes: numpy is slow at reducing
    # over a trailing axis of length 3)
    def _geom_lowest(self, z: NDArray[np.float64], r: NDArray[np.float64]) -> NDArray[np.float64]:
        """(T, K) m lowest point of each object geom; z (T, K) centre heights, r (T, K, 3)
        world z of each geom's local axes."""
        out: NDArray[np.float64] = z - self._rbound[None, : self._n_own]
        s = self._size
        for t, idx in self._by_type.items():
            r0, r1, r2 = r[:, idx, 0], r[:, idx, 1], r[:, idx, 2]
            s0, s1, s2 = s[idx, 0], s[idx, 1], s[idx, 2]
            if t == _SPHERE:
                drop = np.broadcast_to(s0, r0.shape)
            elif t == _BOX:
                drop = np.abs(r0) * s0 + np.abs(r1) * s1 + np.abs(r2) * s2
            elif t == _CYLINDER:
                c = np.abs(r2)
                drop = c * s1 + s0 * np.sqrt(np.maximum(0.0, 1 - c * c))
            elif t == _CAPSULE:
                drop = np.abs(r2) * s1 + s0
            elif t == _ELLIPSOID:
                drop = np.sqrt((r0 * s0) ** 2 + (r1 * s1) ** 2 + (r2 * s2) ** 2)
            elif t == _MESH:
                # per vertex: world z offset = vert . r of its geom; lowest = min per geom
                drop = np.stack(
                    [-(r[:, g] @ self._mesh_verts_of[int(g)].T).min(axis=1) for g in idx], axis=1
                )
            else:
                continue
            out[:, idx] = z[:, idx] - drop
        return out

    def evaluate(self, xpos: NDArray[np.float64], xmat: NDArray[np.float64]) -> ContactFlags:
        """Flags of T samples from geom poses: xpos (T, G, 3) m and xmat (T, G, 9) of geom_ids."""
        t_n, n, k = xpos.shape[0], self._n, self._n_own
        r = xmat[:, :k, 6:9]  # world z row of each object geom's rotation
        geom_low = self._geom_lowest(xpos[:, :k, 2], r)
        lowest = np.minimum.reduceat(geom_low, self._starts, axis=1) if n else np.zeros((t_n, 0))
        table = np.zeros((t_n, n), dtype=bool)
        robot = np.zeros((t_n, n), dtype=bool)
        pair = np.zeros((t_n, n, n), dtype=bool)
        loaded = -1

        def distance(t: np.intp | int, a: np.intp | int, b: np.intp | int) -> float:
            nonlocal loaded
            if loaded != t:
                self._scratch.geom_xpos[self.geom_ids] = xpos[t]
                self._scratch.geom_xmat[self.geom_ids] = xmat[t]
                loaded = int(t)
            g1, g2 = int(self.geom_ids[a]), int(self.geom_ids[b])
            return float(
                mujoco.mj_geomDistance(self._m, self._scratch, g1, g2, TOUCH_DISTANCE, None)
            )

        # table: objects whose lowest point is within the band (as the scalar check gated);
        # a geom entirely above the band cannot touch the table top (the table lies below it)
        gate = (lowest < TOUCH_DISTANCE) & (lowest > -0.05)
        if gate.any():
            top, own_rb = self._table_top, self._rbound[:k]
            cand = gate[:, self._owner] & (geom_low <= top + TOUCH_DISTANCE + _CLEAR)
            over = (np.abs(xpos[:, :k, 0] - self._table_xy[0]) + own_rb <= self._table_half[0]) & (
                np.abs(xpos[:, :k, 1] - self._table_xy[1]) + own_rb <= self._table_half[1]
            )
            sure = (
                cand & over & (geom_low < top + TOUCH_DISTANCE - _CLEAR) & (geom_low > top - 0.02)
            )
            table |= np.logical_or.reduceat(sure, self._starts, axis=1)
            rest = cand & ~table[:, self._owner]
            if rest.any():
                for t, g in zip(*np.nonzero(rest), strict=True):
                    i = self._owner[g]
                    if not table[t, i] and distance(t, g, self._table_local) < TOUCH_DISTANCE:
                        table[t, i] = True
        # robot and object pairs: boxes around each object's geom spheres, then the
        # spheres of the geoms whose boxes overlap, then MuJoCo until the flag is known
        lo, hi = self._object_boxes(xpos[:, :k])
        if self._table_local > k:
            rob = xpos[:, k : self._table_local]
            rrb = self._rbound[k : self._table_local]
            near = np.ones((t_n, n, rob.shape[1]), dtype=bool)
            for c in range(3):
                near &= lo[c][:, :, None] <= rob[:, None, :, c] + rrb + TOUCH_DISTANCE
                near &= hi[c][:, :, None] >= rob[:, None, :, c] - rrb - TOUCH_DISTANCE
            if near.any():
                for t, g, rg in self._sphere_candidates(xpos, near, k):
                    i = self._owner[g]
                    if not robot[t, i] and distance(t, g, rg) < TOUCH_DISTANCE:
                        robot[t, i] = True
        if n > 1:
            near = np.triu(np.ones((n, n), dtype=bool), 1)[None].repeat(t_n, 0)
            for c in range(3):
                near &= lo[c][:, :, None] <= hi[c][:, None, :] + TOUCH_DISTANCE
                near &= hi[c][:, :, None] >= lo[c][:, None, :] - TOUCH_DISTANCE
            if near.any():
                for t, g, h in self._sphere_candidates(xpos, near, None):
                    i, j = self._owner[g], self._owner[h]
                    if not pair[t, i, j] and distance(t, g, h) < TOUCH_DISTANCE:
                        pair[t, i, j] = pair[t, j, i] = True
        return ContactFlags(lowest_z=lowest, table=table, robot=robot, pair=pair)

    def _object_boxes(
        self, own: NDArray[np.float64]
    ) -> tuple[list[NDArray[np.float64]], list[NDArray[np.float64]]]:
        """Per axis (T, N) lower and upper bounds of each object's geom bounding spheres."""
        rb = self._rbound[: self._n_own]
        lo = [np.minimum.reduceat(own[:, :, c] - rb, self._starts, axis=1) for c in range(3)]
        hi = [np.maximum.reduceat(own[:, :, c] + rb, self._starts, axis=1) for c in range(3)]
        return lo, hi

    def _sphere_candidates(
        self, xpos: NDArray[np.float64], near: NDArray[np.bool_], robot_from: int | None
    ) -> list[tuple[int, int, int]]:
        """(sample, geom, geom) local indices whose bounding spheres come within 1 mm, for
        every (sample, object, robot geom) or (sample, object, object) triple in near; in
        the order of (sample, object, other) and then of the two geoms.

        Vectorised over the samples of each (object, other) pair: a pair's geom spheres
        against each other in all its samples at once."""
        ts, iis, js = np.nonzero(near)
        if ts.size == 0:
            return []
        found: list[NDArray[np.int64]] = []  # rows (t, i, j, a, b, geom, geom)
        pairs = np.unique(np.stack([iis, js], axis=1), axis=0)
        for i, j in pairs:
            t = ts[(iis == i) & (js == j)]
            gi = self._geoms_of[i]
            gj = np.array([robot_from + j]) if robot_from is not None else self._geoms_of[j]
            diff = xpos[t][:, gi, None, :] - xpos[t][:, None, gj, :]  # (T, A, B, 3)
            reach = self._rbound[gi][:, None] + self._rbound[gj][None, :] + TOUCH_DISTANCE
            tt, a, b = np.nonzero(np.linalg.norm(diff, axis=3) < reach[None])
            if tt.size:
                ones = np.ones_like(tt)
                found.append(np.stack([t[tt], ones * i, ones * j, a, b, gi[a], gj[b]], axis=1))
        if not found:
            return []
        rows = np.concatenate(found)
        rows = rows[np.lexsort(rows[:, 4::-1].T)]
        return [(int(t), int(g), int(h)) for t, g, h in rows[:, [0, 5, 6]]]
