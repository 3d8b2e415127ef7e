"""The scalar contact probe the batched one replaced, kept as the reference the tests
compare against: one mj_geomDistance per bounding-sphere candidate, one geom at a time."""

from __future__ import annotations

import mujoco
import numpy as np
from numpy.typing import NDArray

from trajgen.sim.scene import BuiltScene

__all__ = ["ScalarProbe"]

from trajgen.sim.contacts import TOUCH_DISTANCE


class ScalarProbe:
    """Lowest points and touching flags of a built scene's objects, from a state."""

    def __init__(self, built: BuiltScene) -> None:
        m = built.model
        self._m = m
        self._n = len(built.objects)
        self._obj_geoms = [np.asarray(o.collision_geom_ids, dtype=np.int64) for o in built.objects]
        self._robot = np.asarray(built.robot_geom_ids, dtype=np.int64)
        self._table = built.table_geom_id
        self._mesh_verts: dict[int, NDArray[np.float64]] = {}
        for geoms in self._obj_geoms:
            for g in geoms:
                if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH:
                    mid = m.geom_dataid[g]
                    a, n = m.mesh_vertadr[mid], m.mesh_vertnum[mid]
                    self._mesh_verts[int(g)] = np.array(m.mesh_vert[a : a + n], dtype=np.float64)

    def _geom_lowest(self, d: mujoco.MjData, g: int) -> float:
        m = self._m
        t = m.geom_type[g]
        z = float(d.geom_xpos[g, 2])
        r = d.geom_xmat[g].reshape(3, 3)[2]  # world z of each local axis
        s = m.geom_size[g]
        if t == mujoco.mjtGeom.mjGEOM_SPHERE:
            return z - float(s[0])
        if t == mujoco.mjtGeom.mjGEOM_BOX:
            return z - float(np.abs(r) @ s)
        if t == mujoco.mjtGeom.mjGEOM_CYLINDER:
            c = abs(float(r[2]))
            return z - (c * float(s[1]) + float(s[0]) * float(np.sqrt(max(0.0, 1 - c * c))))
        if t == mujoco.mjtGeom.mjGEOM_CAPSULE:
            return z - (abs(float(r[2])) * float(s[1]) + float(s[0]))
        if t == mujoco.mjtGeom.mjGEOM_ELLIPSOID:
            return z - float(np.sqrt(((r * s) ** 2).sum()))
        if t == mujoco.mjtGeom.mjGEOM_MESH:
            return z + float((self._mesh_verts[g] @ r).min())
        return z - float(m.geom_rbound[g])

    def lowest_z(self, d: mujoco.MjData) -> NDArray[np.float64]:
        """(N,) m, the lowest point of each object's colliding geometry."""
        return np.array(
            [min(self._geom_lowest(d, int(g)) for g in geoms) for geoms in self._obj_geoms]
        )

    def _near(self, d: mujoco.MjData, a: NDArray[np.int64], b: NDArray[np.int64]) -> bool:
        m = self._m
        if a.size == 0 or b.size == 0:
            return False
        pa, pb = d.geom_xpos[a], d.geom_xpos[b]
        gap = (
            np.linalg.norm(pa[:, None, :] - pb[None, :, :], axis=2)
            - m.geom_rbound[a][:, None]
            - m.geom_rbound[b][None, :]
        )
        for i, j in np.argwhere(gap < TOUCH_DISTANCE):
            dist = mujoco.mj_geomDistance(m, d, int(a[i]), int(b[j]), TOUCH_DISTANCE, None)
            if dist < TOUCH_DISTANCE:
                return True
        return False

    def touching(
        self, d: mujoco.MjData, lowest: NDArray[np.float64]
    ) -> tuple[NDArray[np.bool_], NDArray[np.bool_], NDArray[np.bool_]]:
        """(table (N,), robot (N,), objects (N, N) symmetric) touching flags."""
        n = self._n
        table = np.zeros(n, dtype=bool)
        robot = np.zeros(n, dtype=bool)
        pair = np.zeros((n, n), dtype=bool)
        tab = np.array([self._table], dtype=np.int64)
        for i, geoms in enumerate(self._obj_geoms):
            if lowest[i] < TOUCH_DISTANCE and lowest[i] > -0.05:
                table[i] = self._near(d, geoms, tab)
            robot[i] = self._near(d, geoms, self._robot)
            for j in range(i + 1, n):
                if self._near(d, geoms, self._obj_geoms[j]):
                    pair[i, j] = pair[j, i] = True
        return table, robot, pair
