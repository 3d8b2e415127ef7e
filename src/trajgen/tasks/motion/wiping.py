"""What the two wiping tasks share: the wiping-motion measure and the reference's pick-up.

A wiping motion (the paper: "zigzag, circular, etc.") is a sponge path at least
20 cm long that turns back at least three times along some axis (1 cm
hysteresis) or sweeps at least 360 deg about its own centre, made while the
sponge stays in contact (>= 95% of the samples between the first and the last
contact of one stroke of contact: the measure of "throughout" that survives a
sample at a 1 mm gap). A stroke of contact ends where the sponge is off the
surface for BREAK_S or longer (lifted away): the sponge resting where it lay
before it was picked up is one such stretch, a wipe another, and a sponge slid
along the surface from where it lay, never lifted, wipes in one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from trajgen.perception import Detection
from trajgen.tasks.motion.fits import path_length, reversals, swept_angle
from trajgen.tasks.motions import APPROACH_M, easy_yaw
from trajgen.tasks.reference import Script

__all__ = [
    "CONTACT_FRACTION",
    "PATH_MIN_M",
    "PRESS_M",
    "Wipe",
    "best_wipe",
    "measure_wipe",
    "pick_sponge",
]

CONTACT_FRACTION = 0.95
"""Share of the samples between the first and last contact that must be in contact."""
PATH_MIN_M = 0.20
"""m, the shortest sponge path that counts as wiping."""
REVERSALS_MIN = 3
SWEEP_MIN_RAD = 2 * math.pi
BREAK_S = 0.5
"""s, off the surface this long, the sponge was lifted away: one stretch of contact ends."""
HYSTERESIS_M = 0.01
"""m, a turn back by less than this is a wobble, not a stroke."""
PRESS_M = 0.006
"""m, how far the reference presses the sponge's spring pad in."""
GRASP_BELOW_TOP_M = 0.005
"""m below the sponge's top at which the reference holds it: the pads then hold only the
block, not the sprung pad below it."""


@dataclass(frozen=True)
class Wipe:
    """A measured wiping window. contact_fraction: in [0, 1]. path_m: m.
    reversals: the most along x or y. swept_rad: about the path's centroid."""

    samples: int
    contact_fraction: float
    path_m: float
    reversals: int
    swept_rad: float

    @property
    def is_wiping(self) -> bool:
        """Long enough and back-and-forth or round enough."""
        return self.path_m >= PATH_MIN_M and (
            self.reversals >= REVERSALS_MIN or self.swept_rad >= SWEEP_MIN_RAD
        )

    def as_dict(self) -> dict[str, float]:
        return {
            "contact_samples": float(self.samples),
            "contact_fraction": self.contact_fraction,
            "path_m": self.path_m,
            "reversals": float(self.reversals),
            "swept_rad": self.swept_rad,
        }


def measure_wipe(xy: NDArray[np.float64], contact: NDArray[np.bool_]) -> Wipe | None:
    """The wipe between the first and last contact sample; None if never in contact.
    xy: (T, 2) m of the sponge (relative to what is wiped); contact: (T,) bool."""
    hits = np.flatnonzero(contact)
    if hits.size == 0:
        return None
    a, b = int(hits[0]), int(hits[-1]) + 1
    window = xy[a:b]
    frac = float(contact[a:b].mean())
    rev = max(reversals(window[:, k], HYSTERESIS_M) for k in range(2))
    centre = window.mean(axis=0)
    sweep = swept_angle(window, (float(centre[0]), float(centre[1])))
    return Wipe(int(hits.size), frac, path_length(window), rev, sweep)


def best_wipe(
    time: NDArray[np.float64], xy: NDArray[np.float64], contact: NDArray[np.bool_]
) -> Wipe | None:
    """The best wipe over the stretches of contact (split where the sponge is off the
    surface for BREAK_S or longer): the first that wipes with CONTACT_FRACTION in
    contact, else the longest; None if never in contact. time: (T,) s; xy, contact as
    for measure_wipe."""
    hits = np.flatnonzero(contact)
    if hits.size == 0:
        return None
    gaps = np.flatnonzero(np.diff(time[hits]) >= BREAK_S)
    starts = np.concatenate([[hits[0]], hits[gaps + 1]])
    ends = np.concatenate([hits[gaps], [hits[-1]]]) + 1
    wipes = [w for a, b in zip(starts, ends, strict=True) if (w := _window(xy, contact, a, b))]
    good = [w for w in wipes if w.is_wiping and w.contact_fraction >= CONTACT_FRACTION]
    return good[0] if good else max(wipes, key=lambda w: w.path_m)


def _window(xy: NDArray[np.float64], contact: NDArray[np.bool_], a: int, b: int) -> Wipe | None:
    sub = np.zeros_like(contact)
    sub[a:b] = contact[a:b]
    return measure_wipe(xy, sub)


def pick_sponge(s: Script, sponge: Detection, lift_to: float) -> float:
    """Grasp the sponge's block across its width and lift it; returns the yaw used."""
    yaw = easy_yaw(sponge.yaw_width, sponge.x, sponge.y)
    z = sponge.top - GRASP_BELOW_TOP_M
    s.move(
        "move above the sponge, fingers across its width",
        sponge.x,
        sponge.y,
        sponge.top + APPROACH_M,
        yaw,
    )
    s.grip(False, "open before descending")
    s.move("lower the fingers around the sponge's block", sponge.x, sponge.y, z, yaw, spacing=0.004)
    s.grip(True, "grasp the sponge")
    s.move("lift the sponge", sponge.x, sponge.y, lift_to, yaw, spacing=0.004)
    return yaw
