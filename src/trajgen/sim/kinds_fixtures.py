"""Kinds for the articulated and deformable tasks (bottle cap, toaster, charger, lamp, ...).

Fixtures (bottle with cap, toaster, extension plug, tissue dispenser, lamp,
dimmer, towel rack) are meant to be placed fixed; their moving parts are links.
A part that rests inside a fixture (the charger in its socket, the tissue in the
dispenser's slot) is a free kind authored where it sits: its geoms start at the
fixture's inner floor, not at the table, so placed at the fixture's (x, y, yaw)
it stands in place. The towel's geoms describe the flat cloth for layout only;
the scene builds it as cloth (trajgen.sim.cloth).

Sizes the tasks rely on are named constants here (m).
"""

from __future__ import annotations

import math

from trajgen.sim.cloth import ClothSpec
from trajgen.sim.fixture_mechanisms import CAP_LOCK, SOCKET_GRIP
from trajgen.sim.shapes import GeomShape, JointSpec, LinkSpec, ObjectKind

__all__ = [
    "BOTTLE_NECK_TOP",
    "CHARGER_BOTTOM",
    "CHARGER_OFFSET_X",
    "DIMMER_BASE_TOP",
    "DIMMER_OFFSET_X",
    "DISPENSER_LID_TOP",
    "FIXTURE_KINDS",
    "RACK_BAR_HALF_LENGTH",
    "RACK_BAR_RADIUS",
    "RACK_BAR_Z",
    "STRIP_TOP",
    "TOASTER_SLOT",
    "TOASTER_TOP",
]

BOTTLE_NECK_TOP = 0.18
"""m, where the cap sits on the bottle (the cap's bottom, closed)."""
TOASTER_TOP = 0.18
"""m, the toaster's top face."""
TOASTER_SLOT = (0.065, 0.015, 0.04)
"""(half length along x, half width along y, floor height), m, of the toaster's slot."""
STRIP_TOP = 0.04
"""m, the extension plug's top face."""
CHARGER_BOTTOM = 0.025
"""m, the floor of the socket well the charger stands in (1.5 cm below the strip top)."""
CHARGER_OFFSET_X = 0.08
"""m, the socket well's centre along the strip's x axis from the strip's centre."""
DISPENSER_LID_TOP = 0.10
"""m, the tissue dispenser's lid top."""
DIMMER_BASE_TOP = 0.02
"""m, the lamp base's top face, where the dimmer stands."""
DIMMER_OFFSET_X = 0.09
"""m, the dimmer's centre along the lamp base's x axis from the base's centre (the pole
stands at -0.11: 20 cm apart, so the hand turning the knob clears the pole)."""
RACK_BAR_Z = 0.35
"""m, the height of the towel rack's bar axis."""
RACK_BAR_RADIUS = 0.015
"""m, the bar's radius (a thinner bar lets a coarse cloth fall through)."""
RACK_BAR_HALF_LENGTH = 0.17
"""m, half the bar's length along the rack's x axis."""

_CAPPED_BOTTLE = ObjectKind(
    "capped_bottle",
    "bottle",
    ("water bottle", "plastic bottle"),
    "blue",
    0.5,
    (
        GeomShape("cylinder", (0.032, 0.075, 0.0), (0.0, 0.0, 0.075)),
        GeomShape("cylinder", (0.014, 0.015, 0.0), (0.0, 0.0, 0.165)),
    ),
    height=0.204,
    accent=(0.95, 0.95, 0.95, 1.0),
    links=(
        LinkSpec(
            "cap",
            (0.0, 0.0, BOTTLE_NECK_TOP),
            (
                GeomShape(
                    "cylinder", (0.018, 0.012, 0.0), (0.0, 0.0, 0.012), part="cap", accent=True
                ),
            ),
            JointSpec(
                "hinge",
                (0.0, 0.0, 1.0),
                (0.0, 40.0),
                frictionloss=0.15,
                damping=0.002,
                armature=1e-4,
            ),
        ),
    ),
    mechanism=CAP_LOCK,
)

_SX, _SY, _FLOOR = TOASTER_SLOT
_WALL_H = (TOASTER_TOP - _FLOOR) / 2
_TOASTER = ObjectKind(
    "toaster",
    "toaster",
    ("pop-up toaster", "toaster oven"),
    "silver",
    2.0,
    (
        GeomShape("box", (0.09, 0.045, _FLOOR / 2), (0.0, 0.0, _FLOOR / 2)),
        GeomShape("box", (0.0125, 0.045, _WALL_H), (0.0775, 0.0, _FLOOR + _WALL_H)),
        GeomShape("box", (0.0125, 0.045, _WALL_H), (-0.0775, 0.0, _FLOOR + _WALL_H)),
        GeomShape("box", (_SX, 0.015, _WALL_H), (0.0, _SY + 0.015, _FLOOR + _WALL_H)),
        GeomShape("box", (_SX, 0.015, _WALL_H), (0.0, -_SY - 0.015, _FLOOR + _WALL_H)),
        GeomShape(
            "box",
            (_SX, _SY, 0.0008),
            (0.0, 0.0, TOASTER_TOP - 0.0008),
            part="slot",
            accent=True,
            collide=False,
        ),
    ),
    height=TOASTER_TOP,
    accent=(0.08, 0.08, 0.08, 1.0),
)

_BREAD = ObjectKind(
    "bread",
    "bread",
    ("slice of bread", "toast", "bread slice"),
    "brown",
    0.03,
    (GeomShape("box", (0.05, 0.006, 0.05), (0.0, 0.0, 0.05)),),
    height=0.10,
)

_WELL = 0.021  # m, half the socket well's side (the charger's is 0.02)
_EXTENSION_PLUG = ObjectKind(
    "extension_plug",
    "extension plug",
    ("power strip", "extension lead", "socket strip", "socket", "plug socket"),
    "white",
    0.6,
    (
        GeomShape("box", (0.15, 0.035, CHARGER_BOTTOM / 2), (0.0, 0.0, CHARGER_BOTTOM / 2)),
        # the top layer around the well at x = CHARGER_OFFSET_X
        GeomShape(
            "box",
            ((CHARGER_OFFSET_X - _WELL + 0.15) / 2, 0.035, (STRIP_TOP - CHARGER_BOTTOM) / 2),
            ((CHARGER_OFFSET_X - _WELL - 0.15) / 2, 0.0, (STRIP_TOP + CHARGER_BOTTOM) / 2),
        ),
        GeomShape(
            "box",
            ((0.15 - CHARGER_OFFSET_X - _WELL) / 2, 0.035, (STRIP_TOP - CHARGER_BOTTOM) / 2),
            ((0.15 + CHARGER_OFFSET_X + _WELL) / 2, 0.0, (STRIP_TOP + CHARGER_BOTTOM) / 2),
        ),
        *(
            GeomShape(
                "box",
                (_WELL, (0.035 - _WELL) / 2, (STRIP_TOP - CHARGER_BOTTOM) / 2),
                (CHARGER_OFFSET_X, side * (0.035 + _WELL) / 2, (STRIP_TOP + CHARGER_BOTTOM) / 2),
            )
            for side in (-1.0, 1.0)
        ),
        # outlet faces (visual): where a plug goes
        *(
            GeomShape(
                "box",
                (0.018, 0.018, 0.0008),
                (x, 0.0, STRIP_TOP - 0.0006),
                part="socket",
                accent=True,
                collide=False,
            )
            for x in (-0.08, 0.0)
        ),
        GeomShape(
            "box",
            (_WELL, _WELL, 0.0008),
            (CHARGER_OFFSET_X, 0.0, CHARGER_BOTTOM + 0.0008),
            part="socket",
            accent=True,
            collide=False,
        ),
    ),
    height=STRIP_TOP,
    accent=(0.25, 0.25, 0.27, 1.0),
)

_CHARGER = ObjectKind(
    "charger",
    "charger",
    ("charging block", "phone charger", "plug", "adapter", "charging plug"),
    "black",
    0.1,
    (GeomShape("box", (0.02, 0.02, 0.035), (0.0, 0.0, CHARGER_BOTTOM + 0.035)),),
    height=CHARGER_BOTTOM + 0.07,
    mechanism=SOCKET_GRIP,
)

_LID = DISPENSER_LID_TOP
_DISPENSER = ObjectKind(
    "tissue_dispenser",
    "dispenser",
    ("dispenser box", "napkin dispenser", "box"),
    "white",
    1.0,
    (
        GeomShape("box", (0.12, 0.06, 0.005), (0.0, 0.0, 0.005)),
        GeomShape("box", (0.005, 0.06, 0.04), (0.115, 0.0, 0.05)),
        GeomShape("box", (0.005, 0.06, 0.04), (-0.115, 0.0, 0.05)),
        GeomShape("box", (0.11, 0.005, 0.04), (0.0, 0.055, 0.05)),
        GeomShape("box", (0.11, 0.005, 0.04), (0.0, -0.055, 0.05)),
        # the lid around a 12 x 2 cm slot
        GeomShape("box", (0.12, 0.025, 0.005), (0.0, 0.035, _LID - 0.005)),
        GeomShape("box", (0.12, 0.025, 0.005), (0.0, -0.035, _LID - 0.005)),
        GeomShape("box", (0.03, 0.01, 0.005), (0.09, 0.0, _LID - 0.005)),
        GeomShape("box", (0.03, 0.01, 0.005), (-0.09, 0.0, _LID - 0.005)),
    ),
    height=_LID,
)

_TISSUE = ObjectKind(
    "tissue",
    "tissue",
    ("paper tissue", "napkin", "tissue paper"),
    "white",
    0.005,
    (GeomShape("box", (0.05, 0.003, 0.065), (0.0, 0.0, 0.01 + 0.065)),),
    height=0.14,
)

_LAMP = ObjectKind(
    "lamp",
    "lamp",
    ("desk lamp", "table lamp", "light"),
    "black",
    2.0,
    (
        GeomShape("box", (0.15, 0.07, DIMMER_BASE_TOP / 2), (0.0, 0.0, DIMMER_BASE_TOP / 2)),
        GeomShape("cylinder", (0.012, 0.14, 0.0), (-0.11, 0.0, DIMMER_BASE_TOP + 0.14)),
        GeomShape("cylinder", (0.06, 0.035, 0.0), (-0.13, 0.0, 0.32), part="shade", accent=True),
    ),
    height=0.355,
    accent=(0.95, 0.9, 0.7, 1.0),
)

_KNOB_BOTTOM = DIMMER_BASE_TOP + 0.01
_DIMMER = ObjectKind(
    "dimmer",
    "dimmer switch",
    ("dimmer", "knob", "light switch", "switch"),
    "grey",
    0.1,
    (GeomShape("box", (0.025, 0.025, 0.005), (0.0, 0.0, DIMMER_BASE_TOP + 0.005)),),
    height=_KNOB_BOTTOM + 0.03,
    accent=(0.9, 0.9, 0.9, 1.0),
    links=(
        LinkSpec(
            "knob",
            (0.0, 0.0, _KNOB_BOTTOM),
            (
                GeomShape("cylinder", (0.02, 0.015, 0.0), (0.0, 0.0, 0.015)),
                GeomShape(
                    "box",
                    (0.015, 0.002, 0.0008),
                    (0.004, 0.0, 0.0302),
                    accent=True,
                    collide=False,
                ),
            ),
            # 270 deg of travel, starting half way
            JointSpec(
                "hinge",
                (0.0, 0.0, 1.0),
                (-math.radians(135), math.radians(135)),
                frictionloss=0.05,
                damping=0.002,
                armature=1e-4,
            ),
        ),
    ),
)

_POST_H = RACK_BAR_Z / 2
_RACK = ObjectKind(
    "towel_rack",
    "rack",
    ("rail", "bar", "drying rack", "hanger"),
    "silver",
    3.0,
    (
        *(
            GeomShape("box", (0.02, 0.06, 0.006), (side * RACK_BAR_HALF_LENGTH, 0.0, 0.006))
            for side in (-1.0, 1.0)
        ),
        *(
            GeomShape("cylinder", (0.01, _POST_H, 0.0), (side * RACK_BAR_HALF_LENGTH, 0.0, _POST_H))
            for side in (-1.0, 1.0)
        ),
        GeomShape(
            "cylinder",
            (RACK_BAR_RADIUS, RACK_BAR_HALF_LENGTH, 0.0),
            (0.0, 0.0, RACK_BAR_Z),
            (math.sqrt(0.5), 0.0, math.sqrt(0.5), 0.0),
        ),
    ),
    height=RACK_BAR_Z + RACK_BAR_RADIUS,
)

_TOWEL = ObjectKind(
    "towel",
    "towel",
    ("cloth", "hand towel", "rag"),
    "pink",
    0.06,
    (GeomShape("box", (0.099, 0.144, 0.009), (0.0, 0.0, 0.009)),),
    height=0.018,
    # 18 x 27 cm, a vertex every 4.5 cm: 5 x 7 vertices (an odd count puts one at the
    # middle of each edge, where it is picked up), 18 mm spheres whose 2.7 cm gaps do not
    # let a 3 cm bar through
    cloth=ClothSpec(nx=5, ny=7, spacing=0.045, radius=0.009, mass=0.06),
)

FIXTURE_KINDS: tuple[ObjectKind, ...] = (
    _CAPPED_BOTTLE,
    _TOASTER,
    _BREAD,
    _EXTENSION_PLUG,
    _CHARGER,
    _DISPENSER,
    _TISSUE,
    _LAMP,
    _DIMMER,
    _RACK,
    _TOWEL,
)
