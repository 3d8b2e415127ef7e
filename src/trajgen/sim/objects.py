"""The object library: every kind of object a scene may contain.

Each kind is data: a category word, synonyms, a default colour, a mass, and a
list of geoms grouped into named parts (part None is the object itself; a bowl
adds a "rim", a pan and a mug a "handle"). Geoms are authored at scale 1 in a
frame whose origin is the centre of the object's footprint on the table, z up;
the scene builder moves the origin to the centre of the bounding box.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = [
    "COLOURS",
    "OBJECT_KINDS",
    "GeomShape",
    "ObjectKind",
    "UnknownObjectError",
    "colour_rgba",
    "get_kind",
]

COLOURS: dict[str, tuple[float, float, float, float]] = {
    "red": (0.80, 0.08, 0.08, 1.0),
    "dark red": (0.50, 0.05, 0.06, 1.0),
    "green": (0.15, 0.62, 0.18, 1.0),
    "light green": (0.62, 0.80, 0.25, 1.0),
    "blue": (0.12, 0.30, 0.85, 1.0),
    "yellow": (0.95, 0.82, 0.12, 1.0),
    "orange": (0.98, 0.50, 0.05, 1.0),
    "purple": (0.50, 0.20, 0.65, 1.0),
    "pink": (0.95, 0.50, 0.65, 1.0),
    "white": (0.93, 0.93, 0.92, 1.0),
    "black": (0.08, 0.08, 0.08, 1.0),
    "grey": (0.50, 0.50, 0.52, 1.0),
    "silver": (0.75, 0.76, 0.78, 1.0),
    "brown": (0.45, 0.28, 0.12, 1.0),
    "cyan": (0.10, 0.75, 0.80, 1.0),
}


def colour_rgba(word: str) -> tuple[float, float, float, float]:
    """RGBA of a colour word; raises KeyError naming the palette."""
    try:
        return COLOURS[word]
    except KeyError:
        raise KeyError(f"unknown colour {word!r}; valid colours: {sorted(COLOURS)}") from None


@dataclass(frozen=True)
class GeomShape:
    """One geom of an object at scale 1.

    shape: "box" | "cylinder" | "sphere" | "capsule" | "ellipsoid" | "mesh".
    size: MuJoCo size (half-extents for box/ellipsoid; radius and half-length for
    cylinder/capsule; radius for sphere), m. pos: m, in the object's authoring
    frame (footprint centre, z up). quat: w-x-y-z. part: None or a part name.
    accent: drawn in the kind's accent colour instead of the object colour.
    mesh: file stem inside the kind's asset directory (shape "mesh" only).
    collide: False for purely visual geoms. visual: False for collision-only geoms
    (not rendered; used where a visual mesh stands for them).
    """

    shape: str
    size: tuple[float, float, float]
    pos: tuple[float, float, float] = (0.0, 0.0, 0.0)
    quat: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)
    part: str | None = None
    accent: bool = False
    mesh: str = ""
    collide: bool = True
    visual: bool = True


@dataclass(frozen=True)
class ObjectKind:
    """A kind of object.

    kind: registry key. category: what detection calls it ("chip bag").
    synonyms: other names. colour: default colour word; accent: rgba for accent
    geoms (labels, caps, stalks). mass: kg at scale 1. geoms: the shapes.
    height: m, the object's standing height at scale 1. mesh_dir: myosuite
    asset directory name for mesh geoms, or "" (mesh files are used as they lie:
    the banana's long axis along x, flat side down).
    """

    kind: str
    category: str
    synonyms: tuple[str, ...]
    colour: str
    mass: float
    geoms: tuple[GeomShape, ...]
    height: float
    accent: tuple[float, float, float, float] = (0.9, 0.9, 0.9, 1.0)
    mesh_dir: str = ""

    @property
    def parts(self) -> tuple[str, ...]:
        """Named parts, in authoring order (the object itself excluded)."""
        seen: list[str] = []
        for g in self.geoms:
            if g.part is not None and g.part not in seen:
                seen.append(g.part)
        return tuple(seen)


class UnknownObjectError(KeyError):
    """An object kind not in the library; the message names the valid kinds."""

    def __str__(self) -> str:
        return str(self.args[0])


def _ring(
    radius: float,
    z0: float,
    z1: float,
    thickness: float,
    n: int,
    part: str | None = None,
    flare: float = 0.0,
) -> tuple[GeomShape, ...]:
    """A wall of n boxes around a circle (bowls, cups, pans, mugs).

    radius: m to the wall's mid-plane at mid-height; z0, z1: bottom and top (m);
    flare: m by which the wall's top stands further out than its bottom. Walls
    start 2 mm above the table so only the base touches it (each wall box on the
    table would add four contacts and slow the physics several times).
    """
    half_h = (z1 - z0) / 2.0
    tilt = math.atan2(flare, z1 - z0)
    # a tilted box's lower corner dips by this much; lift the wall to keep it above z0
    lift = thickness / 2 * math.sin(tilt)
    seg = 2.0 * math.pi * radius / n
    out: list[GeomShape] = []
    for i in range(n):
        a = 2.0 * math.pi * i / n
        # rotate about z by a, then tilt about the local y axis (outwards)
        qz = (math.cos(a / 2), 0.0, 0.0, math.sin(a / 2))
        qy = (math.cos(tilt / 2), 0.0, math.sin(tilt / 2), 0.0)
        quat = _qmul(qz, qy)
        out.append(
            GeomShape(
                "box",
                (thickness / 2, seg / 2 * 1.08, half_h / math.cos(tilt)),
                (radius * math.cos(a), radius * math.sin(a), z0 + half_h + lift),
                quat,
                part=part,
            )
        )
    return tuple(out)


def _qmul(
    a: tuple[float, float, float, float], b: tuple[float, float, float, float]
) -> tuple[float, float, float, float]:
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return (
        w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
        w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
        w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
        w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
    )


_KINDS: tuple[ObjectKind, ...] = (
    ObjectKind(
        "can",
        "can",
        ("soda can", "coke can", "tin", "drink can"),
        "red",
        0.35,
        (
            GeomShape("cylinder", (0.033, 0.06, 0.0), (0.0, 0.0, 0.06)),
            GeomShape("cylinder", (0.0335, 0.004, 0.0), (0, 0, 0.116), accent=True, collide=False),
        ),
        height=0.12,
        accent=(0.78, 0.79, 0.8, 1.0),
    ),
    ObjectKind(
        "bottle",
        "bottle",
        ("water bottle", "plastic bottle"),
        "blue",
        0.30,
        (
            GeomShape("cylinder", (0.032, 0.075, 0.0), (0.0, 0.0, 0.075)),
            GeomShape("cylinder", (0.022, 0.02, 0.0), (0.0, 0.0, 0.17)),
            GeomShape("cylinder", (0.015, 0.012, 0.0), (0.0, 0.0, 0.202), part="cap", accent=True),
        ),
        height=0.214,
        accent=(0.95, 0.95, 0.95, 1.0),
    ),
    ObjectKind(
        "chip_bag",
        "chip bag",
        ("bag of chips", "crisps", "crisp packet", "snack bag"),
        "yellow",
        0.06,
        (
            GeomShape("box", (0.085, 0.032, 0.018), (0.0, 0.0, 0.018)),
            GeomShape("ellipsoid", (0.08, 0.03, 0.02), (0.0, 0.0, 0.018), collide=False),
            GeomShape("box", (0.004, 0.033, 0.012), (0.083, 0, 0.018), accent=True, collide=False),
            GeomShape("box", (0.004, 0.033, 0.012), (-0.083, 0, 0.018), accent=True, collide=False),
        ),
        height=0.038,
        accent=(0.85, 0.15, 0.1, 1.0),
    ),
    ObjectKind(
        "apple",
        "apple",
        ("red apple", "fruit"),
        "red",
        0.18,
        (
            GeomShape("sphere", (0.037, 0.0, 0.0), (0.0, 0.0, 0.037)),
            GeomShape(
                "capsule", (0.003, 0.006, 0.0), (0.0, 0.0, 0.078), accent=True, collide=False
            ),
        ),
        height=0.074,
        accent=(0.35, 0.22, 0.08, 1.0),
    ),
    ObjectKind(
        "orange",
        "orange",
        ("fruit", "citrus", "tangerine"),
        "orange",
        0.2,
        (GeomShape("sphere", (0.038, 0.0, 0.0), (0.0, 0.0, 0.038)),),
        height=0.076,
    ),
    ObjectKind(
        "pear",
        "pear",
        ("fruit",),
        "light green",
        0.18,
        (
            GeomShape("sphere", (0.034, 0.0, 0.0), (0.0, 0.0, 0.034)),
            GeomShape("sphere", (0.023, 0.0, 0.0), (0.0, 0.0, 0.075)),
            GeomShape(
                "capsule", (0.003, 0.007, 0.0), (0.0, 0.0, 0.104), accent=True, collide=False
            ),
        ),
        height=0.098,
        accent=(0.35, 0.22, 0.08, 1.0),
    ),
    ObjectKind(
        "banana",
        "banana",
        ("fruit", "yellow fruit"),
        "yellow",
        0.12,
        (
            GeomShape("mesh", (1.0, 1.0, 1.0), (0, 0, 0.023), mesh="banana", collide=False),
            *(
                GeomShape("mesh", (1.0, 1.0, 1.0), (0, 0, 0.023), mesh=f"contact{i}", visual=False)
                for i in range(5)
            ),
        ),
        height=0.046,
        mesh_dir="banana",
    ),
    ObjectKind(
        "sponge",
        "sponge",
        ("scrubber", "scouring pad", "dish sponge"),
        "yellow",
        0.03,
        (
            GeomShape("box", (0.05, 0.033, 0.012), (0.0, 0.0, 0.012)),
            GeomShape("box", (0.05, 0.033, 0.004), (0.0, 0.0, 0.028), accent=True),
        ),
        height=0.032,
        accent=(0.1, 0.5, 0.2, 1.0),
    ),
    ObjectKind(
        "bowl",
        "bowl",
        ("dish", "basin"),
        "white",
        0.3,
        (
            GeomShape("cylinder", (0.05, 0.004, 0.0), (0.0, 0.0, 0.004)),
            *_ring(0.064, 0.002, 0.045, 0.006, 20, flare=0.02),
            *_ring(0.0765, 0.045, 0.06, 0.006, 20, part="rim"),
        ),
        height=0.06,
    ),
    ObjectKind(
        "cup",
        "cup",
        ("paper cup", "tumbler", "beaker"),
        "white",
        0.08,
        (
            GeomShape("cylinder", (0.03, 0.003, 0.0), (0.0, 0.0, 0.003)),
            *_ring(0.034, 0.002, 0.095, 0.004, 16, flare=0.006),
        ),
        height=0.095,
    ),
    ObjectKind(
        "ball",
        "ball",
        ("toy ball", "tennis ball", "sphere"),
        "green",
        0.05,
        (GeomShape("sphere", (0.024, 0.0, 0.0), (0.0, 0.0, 0.024)),),
        height=0.048,
    ),
    ObjectKind(
        "pan",
        "pan",
        ("frying pan", "skillet"),
        "black",
        0.6,
        (
            GeomShape("cylinder", (0.1, 0.004, 0.0), (0.0, 0.0, 0.004)),
            *_ring(0.104, 0.002, 0.035, 0.006, 24, flare=0.008),
            GeomShape("box", (0.075, 0.011, 0.008), (0.18, 0.0, 0.03), part="handle", accent=True),
        ),
        height=0.038,
        accent=(0.35, 0.22, 0.12, 1.0),
    ),
    ObjectKind(
        "mug",
        "mug",
        ("coffee mug", "tea cup", "cup"),
        "blue",
        0.25,
        (
            GeomShape("cylinder", (0.036, 0.004, 0.0), (0.0, 0.0, 0.004)),
            *_ring(0.037, 0.002, 0.09, 0.007, 16),
            GeomShape("box", (0.006, 0.01, 0.032), (0.066, 0.0, 0.045), part="handle"),
            GeomShape("box", (0.013, 0.01, 0.005), (0.052, 0.0, 0.072), part="handle"),
            GeomShape("box", (0.013, 0.01, 0.005), (0.052, 0.0, 0.018), part="handle"),
        ),
        height=0.09,
    ),
    ObjectKind(
        "plate",
        "plate",
        ("dish", "dinner plate"),
        "white",
        0.35,
        (
            GeomShape("cylinder", (0.075, 0.005, 0.0), (0.0, 0.0, 0.005)),
            *_ring(0.095, 0.002, 0.016, 0.012, 24, flare=0.02),
        ),
        height=0.016,
    ),
)

OBJECT_KINDS: dict[str, ObjectKind] = {k.kind: k for k in _KINDS}


def get_kind(kind: str) -> ObjectKind:
    """The library entry for a kind; raises UnknownObjectError naming the valid kinds."""
    try:
        return OBJECT_KINDS[kind]
    except KeyError:
        raise UnknownObjectError(
            f"unknown object kind {kind!r}; valid kinds: {sorted(OBJECT_KINDS)}"
        ) from None
