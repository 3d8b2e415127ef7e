"""The object library: every kind of object a scene may contain.

Each kind is data: a category word, synonyms, a default colour, a mass, and a
list of geoms grouped into named parts (part None is the object itself; a bowl
adds a "rim", a pan and a mug a "handle"). Geoms are authored at scale 1 in a
frame whose origin is the centre of the object's footprint on the table, z up;
the scene builder moves the origin to the centre of the bounding box.
"""

from __future__ import annotations

from trajgen.sim.kinds_fixtures import FIXTURE_KINDS
from trajgen.sim.kinds_tools import TOOL_KINDS
from trajgen.sim.shapes import (
    COLOURS,
    Container,
    GeomShape,
    JointSpec,
    LinkSpec,
    ObjectKind,
    UnknownObjectError,
    colour_rgba,
    ring,
)

__all__ = [
    "COLOURS",
    "OBJECT_KINDS",
    "Container",
    "GeomShape",
    "JointSpec",
    "LinkSpec",
    "ObjectKind",
    "UnknownObjectError",
    "colour_rgba",
    "get_kind",
]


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
            *ring(0.064, 0.002, 0.045, 0.006, 20, flare=0.02),
            *ring(0.0765, 0.045, 0.06, 0.006, 20, part="rim"),
        ),
        height=0.06,
        # rim ring at radius 0.0765 m, 6 mm thick, top at 0.06 m
        container=Container(inner_radius=0.0735, rim_height=0.06),
    ),
    ObjectKind(
        "cup",
        "cup",
        ("paper cup", "tumbler", "beaker"),
        "white",
        0.08,
        (
            GeomShape("cylinder", (0.03, 0.003, 0.0), (0.0, 0.0, 0.003)),
            *ring(0.034, 0.002, 0.095, 0.004, 16, flare=0.006),
        ),
        height=0.095,
        # wall ring at radius 0.034 m flaring 6 mm outwards, 4 mm thick, top at 0.095 m
        container=Container(inner_radius=0.035, rim_height=0.095),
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
            *ring(0.104, 0.002, 0.035, 0.006, 24, flare=0.008),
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
            *ring(0.037, 0.002, 0.09, 0.007, 16),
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
            *ring(0.095, 0.002, 0.016, 0.012, 24, flare=0.02),
        ),
        height=0.016,
    ),
)

OBJECT_KINDS: dict[str, ObjectKind] = {k.kind: k for k in (*_KINDS, *TOOL_KINDS, *FIXTURE_KINDS)}


def get_kind(kind: str) -> ObjectKind:
    """The library entry for a kind; raises UnknownObjectError naming the valid kinds."""
    try:
        return OBJECT_KINDS[kind]
    except KeyError:
        raise UnknownObjectError(
            f"unknown object kind {kind!r}; valid kinds: {sorted(OBJECT_KINDS)}"
        ) from None
