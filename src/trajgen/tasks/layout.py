"""Drawing object positions and yaw for a scene: reachable and not overlapping.

Each object is drawn uniformly in its own rectangular region of the table
(regions express the spatial relations an instruction needs, e.g. "the left
chip bag" lies left of x = -0.05 and the other right of +0.05), with a yaw
drawn uniformly, and redrawn until its footprint keeps `clearance` from every
object already placed and its centre is within the arm's top-down reach.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from trajgen.angles import wrap
from trajgen.sim.types import ObjectSpec, SceneSpec
from trajgen.tasks.kinds import footprint_radius

__all__ = ["CLEARANCE_M", "REACH_MAX_M", "REACH_MIN_M", "Item", "Region", "place", "reachable"]

REACH_MIN_M = 0.30
"""m, nearest horizontal distance from the robot base at which top-down grasps are placed."""
REACH_MAX_M = 0.68
"""m, farthest horizontal distance from the robot base at which top-down grasps are placed."""
CLEARANCE_M = 0.06
"""m, default free space between footprints: room for an open finger on each side."""


@dataclass(frozen=True)
class Region:
    """A rectangle of the table: x in [x_min, x_max], y in [y_min, y_max] (m, world frame)."""

    x_min: float
    x_max: float
    y_min: float
    y_max: float

    def __post_init__(self) -> None:
        if self.x_min > self.x_max or self.y_min > self.y_max:
            raise ValueError(f"empty region {self}")


@dataclass(frozen=True)
class Item:
    """One object to place: its scene name, library kind and region.

    yaw: None = uniform in [-pi, pi), else a fixed rad (or the centre of a range
    of +- yaw_spread rad). colour, scale, fixed and lying as in ObjectSpec.
    """

    name: str
    kind: str
    region: Region
    yaw: float | None = None
    yaw_spread: float = 0.0
    colour: str = ""
    scale: float = 1.0
    fixed: bool = False
    lying: bool = False


def reachable(x: float, y: float) -> bool:
    """Whether a point of the table is within the arm's top-down reach."""
    r = math.hypot(x, y)
    return REACH_MIN_M <= r <= REACH_MAX_M and y > 0.0


def place(
    rng: np.random.Generator,
    items: Sequence[Item],
    clearance: float = CLEARANCE_M,
    tries: int = 500,
) -> SceneSpec:
    """Draw every item in order; raises RuntimeError naming the item that did not fit."""
    placed: list[tuple[float, float, float]] = []
    specs: list[ObjectSpec] = []
    for item in items:
        radius = footprint_radius(item.kind, item.scale, lying=item.lying)
        for _ in range(tries):
            x = float(rng.uniform(item.region.x_min, item.region.x_max))
            y = float(rng.uniform(item.region.y_min, item.region.y_max))
            if not reachable(x, y):
                continue
            if all(math.hypot(x - px, y - py) >= radius + pr + clearance for px, py, pr in placed):
                break
        else:
            raise RuntimeError(
                f"could not place {item.name!r} ({item.kind}) in {item.region} after {tries} "
                f"draws; placed so far: {[s.name for s in specs]}"
            )
        if item.yaw is None:
            yaw = float(rng.uniform(-math.pi, math.pi))
        else:
            yaw = item.yaw + float(rng.uniform(-item.yaw_spread, item.yaw_spread))
        placed.append((x, y, radius))
        specs.append(
            ObjectSpec(
                name=item.name,
                kind=item.kind,
                x=round(x, 4),
                y=round(y, 4),
                yaw=round(wrap(yaw), 4),
                colour=item.colour,
                scale=item.scale,
                fixed=item.fixed,
                lying=item.lying,
            )
        )
    return SceneSpec(objects=tuple(specs))
