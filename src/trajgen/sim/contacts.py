"""Ground-truth geometric queries: lowest points and 1 mm proximity checks, in batches.

"In contact" means closer than 1 mm by mj_geomDistance (the contact list misses
contacts at small gaps). The probe works on recorded geom poses, many samples at
once: lowest points are closed-form per geom type, vectorised over samples and
geoms; candidate pairs are pruned with bounding spheres and with each geom's
bounding box (geom_aabb) turned into the world, which fits a long bar or a flat
plate far more closely than a sphere (a 0.1 mm margin keeps rounding from
mattering); an object clearly resting on the table top (its lowest point well
inside the 1 mm band, over the table) is decided from that geometry; only the
remaining candidates call mj_geomDistance, on a scratch MjData holding the
sample's geom poses, and only until a flag is known.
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

_BOX_REACH = TOUCH_DISTANCE + _CLEAR
"""m, geoms whose bounding boxes are further apart than this along an axis do not touch
(the margin keeps rounding in MuJoCo's distances and in the boxes' from mattering)."""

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


def _set(flags: NDArray[np.bool_], at: set[tuple[int, int]] | set[tuple[int, int, int]]) -> None:
    """flags[index] = True at every index tuple in at."""
    if at:
        flags[tuple(np.array(sorted(at), dtype=np.intp).T)] = True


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
        self._geom_id_list: list[int] = self.geom_ids.tolist()
        k = own.size
        self._n_own = k
        self._owner = np.repeat(np.arange(n), [g.size for g in obj_geoms]).astype(np.int64)
        self._starts = np.cumsum([0] + [g.size for g in obj_geoms[:-1]]).astype(np.int64)
        self._counts = np.array([g.size for g in obj_geoms], dtype=np.int64)
        self._table_local = self.geom_ids.size - 1
        rb = m.geom_rbound[self.geom_ids].astype(np.float64)
        self._rbound = rb
        aabb = m.geom_aabb[self.geom_ids].astype(np.float64)
        self._aabb_centre, self._aabb_half = aabb[:, :3], aabb[:, 3:]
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
        boxes: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None
        m, scratch, ids, gid = self._m, self._scratch, self.geom_ids, self._geom_id_list
        geom_distance = mujoco.mj_geomDistance

        def distance(t: int, a: int, b: int) -> float:
            nonlocal loaded
            if loaded != t:
                scratch.geom_xpos[ids] = xpos[t]
                scratch.geom_xmat[ids] = xmat[t]
                loaded = t
            return float(geom_distance(m, scratch, gid[a], gid[b], TOUCH_DISTANCE, None))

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
                ts, gs = np.nonzero(rest)
                tab = self._table_local
                hit: set[tuple[int, int]] = set()
                for t, g, i in zip(ts.tolist(), gs.tolist(), self._owner[gs].tolist(), strict=True):
                    if (t, i) not in hit and distance(t, g, tab) < TOUCH_DISTANCE:
                        hit.add((t, i))
                _set(table, hit)
        # robot and object pairs: boxes around each object's geom spheres, then the boxes
        # and spheres of the geoms whose objects' boxes overlap, then MuJoCo until the
        # flag is known
        lo, hi = self._object_boxes(xpos[:, :k])
        if self._table_local > k:
            rob = xpos[:, k : self._table_local]
            rrb = self._rbound[k : self._table_local]
            near = np.ones((t_n, n, rob.shape[1]), dtype=bool)
            for c in range(3):
                near &= lo[c][:, :, None] <= rob[:, None, :, c] + rrb + TOUCH_DISTANCE
                near &= hi[c][:, :, None] >= rob[:, None, :, c] - rrb - TOUCH_DISTANCE
            if near.any():
                hit = set()
                boxes = self._geom_boxes(xpos, xmat)
                robots = np.arange(k, self._table_local)
                one = np.ones_like(robots)
                for t, i, _, g, rg in self._candidates(xpos, boxes, near, robots, one):
                    if (t, i) not in hit and distance(t, g, rg) < TOUCH_DISTANCE:
                        hit.add((t, i))
                _set(robot, hit)
        if n > 1:
            near = np.triu(np.ones((n, n), dtype=bool), 1)[None].repeat(t_n, 0)
            for c in range(3):
                near &= lo[c][:, :, None] <= hi[c][:, None, :] + TOUCH_DISTANCE
                near &= hi[c][:, :, None] >= lo[c][:, None, :] - TOUCH_DISTANCE
            if near.any():
                hits: set[tuple[int, int, int]] = set()
                boxes = self._geom_boxes(xpos, xmat) if boxes is None else boxes
                objects = self._starts, self._counts
                for t, i, j, g, h in self._candidates(xpos, boxes, near, *objects):
                    if (t, i, j) not in hits and distance(t, g, h) < TOUCH_DISTANCE:
                        hits.add((t, i, j))
                _set(pair, hits)
                pair |= pair.transpose(0, 2, 1)
        return ContactFlags(lowest_z=lowest, table=table, robot=robot, pair=pair)

    def _object_boxes(
        self, own: NDArray[np.float64]
    ) -> tuple[list[NDArray[np.float64]], list[NDArray[np.float64]]]:
        """Per axis (T, N) lower and upper bounds of each object's geom bounding spheres."""
        rb = self._rbound[: self._n_own]
        lo = [np.minimum.reduceat(own[:, :, c] - rb, self._starts, axis=1) for c in range(3)]
        hi = [np.maximum.reduceat(own[:, :, c] + rb, self._starts, axis=1) for c in range(3)]
        return lo, hi

    def _geom_boxes(
        self, xpos: NDArray[np.float64], xmat: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(3, T * G) m lower and upper bounds, per world axis, of each geom's world-aligned
        bounding box (its geom_aabb, rotated), indexed by sample * G + geom."""
        c, e = self._aabb_centre, self._aabb_half
        ab = np.abs(xmat)
        lo = np.empty((3, xpos.shape[0] * xpos.shape[1]))
        hi = np.empty_like(lo)
        for i in range(3):
            r = 3 * i
            centre = (
                xpos[:, :, i]
                + xmat[:, :, r] * c[:, 0]
                + xmat[:, :, r + 1] * c[:, 1]
                + xmat[:, :, r + 2] * c[:, 2]
            )
            half = ab[:, :, r] * e[:, 0] + ab[:, :, r + 1] * e[:, 1] + ab[:, :, r + 2] * e[:, 2]
            lo[i] = (centre - half).ravel()
            hi[i] = (centre + half).ravel()
        return lo, hi

    def _candidates(
        self,
        xpos: NDArray[np.float64],
        boxes: tuple[NDArray[np.float64], NDArray[np.float64]],
        near: NDArray[np.bool_],
        other_start: NDArray[np.int64],
        other_count: NDArray[np.int64],
    ) -> zip[tuple[int, int, int, int, int]]:
        """(sample, object, other, geom, geom) local indices of the pairs of an object's geom
        and a geom of the other (a robot geom, or another object) whose boxes (boxes:
        _geom_boxes) and bounding spheres come within 1 mm, for every (sample, object,
        other) triple of near; in the order of (sample, object, other) and then of the two
        geoms. The other's geoms: other_count of them from other_start (local indices)."""
        ts, iis, js = np.nonzero(near)
        na, nb = self._counts[iis], other_count[js]
        sizes = na * nb
        row = np.repeat(np.arange(ts.size), sizes)
        q = np.arange(row.size) - np.repeat(np.cumsum(sizes) - sizes, sizes)
        nb = nb[row]
        ts, iis, js = ts[row], iis[row], js[row]
        g = self._starts[iis] + q // nb
        h = other_start[js] + q % nb
        # boxes first, an axis at a time on the rows left (cheaper than the spheres)
        lo, hi = boxes
        sel = np.arange(row.size)
        fg, fh = ts * xpos.shape[1] + g, ts * xpos.shape[1] + h
        for c in (2, 0, 1):
            ok = (lo[c][fg] <= hi[c][fh] + _BOX_REACH) & (lo[c][fh] <= hi[c][fg] + _BOX_REACH)
            sel, fg, fh = sel[ok], fg[ok], fh[ok]
        ts, iis, js, g, h = ts[sel], iis[sel], js[sel], g[sel], h[sel]
        diff = xpos[ts, g] - xpos[ts, h]
        keep = np.linalg.norm(diff, axis=1) < self._rbound[g] + self._rbound[h] + TOUCH_DISTANCE
        return zip(*(c[keep].tolist() for c in (ts, iis, js, g, h)), strict=True)
