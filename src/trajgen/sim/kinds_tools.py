"""Kinds for the tool-use and motion-shape tasks (pen, spoon, mustard bottle, plate, ...).

The tools have moving parts where the task needs give: the wiping sponge's pad
and the pen's tip ride on spring-loaded slides, so pressing them a few mm onto
a surface keeps them in contact without jamming the arm. Authoring frame as in
the library: origin at the footprint centre on the table, z up, scale 1.
"""

from __future__ import annotations

from trajgen.sim.shapes import GeomShape, JointSpec, LinkSpec, ObjectKind, ring

__all__ = [
    "MUG_INNER_RADIUS_M",
    "MUG_RIM_M",
    "PEN_TIP_TRAVEL_M",
    "SPONGE_PAD_TRAVEL_M",
    "TOOL_KINDS",
]

SPONGE_PAD_TRAVEL_M = 0.012
"""m the wiping sponge's pad can be pushed up into its block (spring 500 N/m, 1.5 N preload)."""
PEN_TIP_TRAVEL_M = 0.008
"""m the pen's tip can be pushed up into its barrel (spring 300 N/m, 0.6 N preload)."""
MUG_INNER_RADIUS_M = 0.0425
"""m, the stirring mug's inside radius."""
MUG_RIM_M = 0.10
"""m, the top of the stirring mug's wall above the table."""

_PAD_HALF_Z = 0.0075
_SPONGE_TOP = 0.04
_PEN_TIP_HALF_Z = 0.006
_PEN_TOP = 0.14
_PEN_R = 0.007
_MUG_WALL = 0.008

TOOL_KINDS: tuple[ObjectKind, ...] = (
    ObjectKind(
        "wiping_sponge",
        "sponge",
        ("scrubber", "scouring pad", "dish sponge"),
        "yellow",
        0.05,
        (
            # the stiff block the gripper holds, above the pad
            GeomShape("box", (0.05, 0.033, 0.0125), (0.0, 0.0, 0.0275)),
        ),
        height=_SPONGE_TOP,
        accent=(0.1, 0.5, 0.2, 1.0),
        links=(
            LinkSpec(
                "pad",
                (0.0, 0.0, _PAD_HALF_Z),
                (GeomShape("box", (0.05, 0.033, _PAD_HALF_Z), part="pad", accent=True),),
                JointSpec(
                    "slide",
                    (0.0, 0.0, 1.0),
                    (0.0, SPONGE_PAD_TRAVEL_M),
                    stiffness=500.0,
                    springref=-0.003,
                    damping=5.0,
                ),
            ),
        ),
    ),
    ObjectKind(
        "dinner_plate",
        "plate",
        ("dish", "dinner plate"),
        "white",
        0.4,
        (
            GeomShape("cylinder", (0.1, 0.006, 0.0), (0.0, 0.0, 0.006)),
            GeomShape(
                "cylinder", (0.1005, 0.0012, 0.0), (0.0, 0.0, 0.0112), accent=True, collide=False
            ),
            GeomShape("cylinder", (0.08, 0.0013, 0.0), (0.0, 0.0, 0.0114), collide=False),
        ),
        height=0.012,
        accent=(0.55, 0.65, 0.85, 1.0),
    ),
    ObjectKind(
        "mustard_bottle",
        "mustard bottle",
        ("mustard", "bottle", "sauce bottle"),
        "yellow",
        0.43,
        (
            GeomShape("box", (0.029, 0.048, 0.095), (0.0, 0.0, 0.095)),
            GeomShape(
                "cylinder",
                (0.012, 0.008, 0.0),
                (0.0, 0.02, 0.198),
                part="cap",
                accent=True,
                collide=False,
            ),
        ),
        height=0.19,
        accent=(0.85, 0.15, 0.1, 1.0),
    ),
    ObjectKind(
        "stirring_mug",
        "mug",
        ("coffee mug", "tea cup", "cup"),
        "blue",
        0.3,
        (
            GeomShape("cylinder", (0.045, 0.004, 0.0), (0.0, 0.0, 0.004)),
            *ring(MUG_INNER_RADIUS_M + _MUG_WALL / 2, 0.002, MUG_RIM_M, _MUG_WALL, 16),
            GeomShape("box", (0.006, 0.01, 0.032), (0.076, 0.0, 0.05), part="handle"),
            GeomShape("box", (0.012, 0.01, 0.005), (0.063, 0.0, 0.077), part="handle"),
            GeomShape("box", (0.012, 0.01, 0.005), (0.063, 0.0, 0.023), part="handle"),
        ),
        height=MUG_RIM_M,
    ),
    ObjectKind(
        "spoon",
        "spoon",
        ("teaspoon", "stirring spoon"),
        "silver",
        0.04,
        (
            # flat bowl at the bottom (the spoon stands on it), handle up
            GeomShape("box", (0.015, 0.006, 0.02), (0.0, 0.0, 0.02), part="bowl"),
            GeomShape("box", (0.005, 0.004, 0.06), (0.0, 0.0, 0.1)),
        ),
        height=0.16,
    ),
    ObjectKind(
        "pen",
        "pen",
        ("marker", "felt pen", "ballpoint pen"),
        "blue",
        0.015,
        (
            GeomShape(
                "cylinder",
                (_PEN_R, (_PEN_TOP - 2 * _PEN_TIP_HALF_Z) / 2, 0.0),
                (0.0, 0.0, (_PEN_TOP + 2 * _PEN_TIP_HALF_Z) / 2),
            ),
        ),
        height=_PEN_TOP,
        accent=(0.1, 0.1, 0.1, 1.0),
        links=(
            LinkSpec(
                "tip",
                (0.0, 0.0, _PEN_TIP_HALF_Z),
                (GeomShape("cylinder", (_PEN_R * 0.9, _PEN_TIP_HALF_Z, 0.0), part="tip"),),
                JointSpec(
                    "slide",
                    (0.0, 0.0, 1.0),
                    (0.0, PEN_TIP_TRAVEL_M),
                    stiffness=300.0,
                    springref=-0.002,
                    damping=1.0,
                ),
            ),
        ),
    ),
)
