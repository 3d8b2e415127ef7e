"""Cloth: a MuJoCo flex grid whose vertices carry small collision spheres.

The flex (flexcomp grid, edges held at length by an equality constraint) gives
the cloth its shape and weight; each vertex body carries a sphere geom of the
vertex radius that collides with the table, fixtures and robot but not with the
cloth itself. Spheres are ordinary geoms, so segmentation, lowest points and
touching flags treat the cloth like any object. A coarse grid is affordable: a
6 x 9 grid runs several times faster than 12 x 16; a bar thicker than the gap
between spheres cannot slip through it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import mujoco
import numpy as np
from numpy.typing import NDArray

from trajgen.sim.types import ObjectSpec

if TYPE_CHECKING:
    from trajgen.sim.scene import SceneObject
    from trajgen.sim.world import World

__all__ = ["CLOTHS", "ClothSignals", "ClothSpec", "add_cloth"]


@dataclass(frozen=True)
class ClothSpec:
    """A rectangular cloth lying flat.

    nx, ny: vertices along the object's x and y. spacing: m between neighbours.
    radius: m, each vertex's collision sphere. mass: kg in all. damping: N s/m
    of each edge. vertex_damping: N s/m of each vertex's motion (air drag, lets a
    hanging cloth stop swinging). friction: sliding friction of the spheres.
    """

    nx: int
    ny: int
    spacing: float
    radius: float
    mass: float
    damping: float = 0.002
    vertex_damping: float = 0.01
    friction: float = 1.0

    @property
    def size(self) -> tuple[float, float]:
        """m, the cloth's extent along x and y (between the outer vertex centres)."""
        return ((self.nx - 1) * self.spacing, (self.ny - 1) * self.spacing)


CLOTHS: dict[str, ClothSpec] = {
    # 18 x 27 cm, a vertex every 4.5 cm: 5 x 7 vertices (an odd count puts one at the
    # middle of each edge, where it is picked up), 18 mm spheres whose 2.7 cm gaps do not
    # let a 3 cm bar through
    "towel": ClothSpec(nx=5, ny=7, spacing=0.045, radius=0.009, mass=0.06),
}
"""Kind -> its cloth."""


def vertex_body(obj: str, k: int) -> str:
    """The MuJoCo body name of vertex k of cloth object `obj`."""
    return f"{obj}/flex_{k}"


def add_cloth(
    spec: mujoco.MjSpec, obj: ObjectSpec, cloth: ClothSpec, rgba: list[float]
) -> tuple[mujoco.MjsBody, list[mujoco.MjsGeom]]:
    """Add the cloth of `obj` flat on the table at (x, y, yaw); returns its centre vertex's
    body and the vertex spheres."""
    s = obj.scale
    r, sp = cloth.radius * s, cloth.spacing * s
    rgba_text = " ".join(f"{v:.3f}" for v in rgba)
    xml = f"""<mujoco><worldbody><body name="c">
      <flexcomp name="flex" type="grid" count="{cloth.nx} {cloth.ny} 1" spacing="{sp} {sp} {sp}"
                radius="{r * 0.5}" dim="2" mass="{cloth.mass * s**3}" rgba="{rgba_text}">
        <edge equality="true" damping="{cloth.damping}"/>
        <contact contype="0" conaffinity="0" selfcollide="none"/>
      </flexcomp></body></worldbody></mujoco>"""
    child = mujoco.MjSpec.from_string(xml)
    n = cloth.nx * cloth.ny
    frame = spec.worldbody.add_frame(
        pos=[obj.x, obj.y, r], quat=[math.cos(obj.yaw / 2), 0.0, 0.0, math.sin(obj.yaw / 2)]
    )
    frame.attach_body(child.body("c"), f"{obj.name}/", "")
    geoms: list[mujoco.MjsGeom] = []
    for k in range(n):
        b = spec.body(vertex_body(obj.name, k))
        for j in b.joints:
            j.damping = [cloth.vertex_damping, 0.0, 0.0]
        g = b.add_geom(
            name=f"{obj.name}/body/{k}",
            type=mujoco.mjtGeom.mjGEOM_SPHERE,
            size=[r, 0.0, 0.0],
            rgba=rgba,
            mass=0.0,
            contype=2,
            conaffinity=1,
            condim=4,
            priority=1,
            friction=[cloth.friction, 0.01, 0.0001],
            solref=[0.004, 1.0],
            solimp=[0.99, 0.999, 0.001, 0.5, 2.0],
        )
        geoms.append(g)
    centre = (cloth.ny // 2) * cloth.nx + cloth.nx // 2
    return spec.body(vertex_body(obj.name, centre)), geoms


class ClothSignals:
    """Records a cloth's vertex positions as "<object>/vertices" (V, 3) m."""

    def __init__(self, world: World, obj: SceneObject) -> None:
        m = world.model
        self.name = obj.name
        n = CLOTHS[obj.kind.kind].nx * CLOTHS[obj.kind.kind].ny
        self._bodies = np.array([m.body(vertex_body(obj.name, k)).id for k in range(n)])

    def step(self, world: World) -> None:
        return None

    def reset(self, world: World) -> None:
        return None

    def signals(self, world: World) -> dict[str, NDArray[np.float64]]:
        return {f"{self.name}/vertices": world.data.xpos[self._bodies].copy()}
