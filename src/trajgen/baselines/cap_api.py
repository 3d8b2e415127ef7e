"""The Code-as-Policies-style baseline's functions, one Tool each.

Their signatures and docstrings are the one source of the prompt's API section; each
runs as the method of the same name of trajgen.baselines.primitives.CapPrimitives.
Positions come from the simulator's ground truth, as in the paper's comparison.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from trajgen.prompts import Param, Tool

if TYPE_CHECKING:
    from trajgen.baselines.primitives import CapPrimitives

__all__ = ["CAP_API"]

CAP_API: tuple[Tool[CapPrimitives], ...] = (
    Tool(
        name="get_obj_names",
        returns="list[str]",
        doc="""
        Names of the objects on the table, e.g. ["apple", "blue can", "can 2"]. Pass these
        exact strings to the other functions.
        """,
        handler=lambda p: p.get_obj_names,
    ),
    Tool(
        name="get_obj_parts",
        params=(Param("name", "str"),),
        returns="list[str]",
        doc="""
        Names of the named object's parts, e.g. ["mug handle"] for "mug" ([] if none);
        the other functions take them like object names.
        """,
        handler=lambda p: p.get_obj_parts,
    ),
    Tool(
        name="get_obj_pos",
        params=(Param("name", "str"),),
        returns="list[float]",
        doc="[x, y, z] in metres: the centre of the named object's (or part's) bounding box.",
        handler=lambda p: p.get_obj_pos,
    ),
    Tool(
        name="get_obj_box",
        params=(Param("name", "str"),),
        returns="dict[str, object]",
        doc="""
        The named object's (or part's) bounding box as a dict: "center" [x, y, z],
        "width" and "length" (horizontal sides, width <= length), "height", "top" (z of its
        highest point), all in metres; "yaw_width" and "yaw_length" in radians, the
        direction along which each side is measured (a yaw that closes the fingers across
        that side).
        """,
        handler=lambda p: p.get_obj_box,
    ),
    Tool(
        name="get_ee_pose",
        returns="list[float]",
        doc="The gripper's pose now, [x, y, z, yaw].",
        handler=lambda p: p.get_ee_pose,
    ),
    Tool(
        name="move_to",
        params=(Param("pose", "list[float]"),),
        doc="""
        Move the gripper in a straight line to pose, [x, y, z] (keeping the yaw) or
        [x, y, z, yaw]. The gripper keeps its state (open or closed).
        """,
        handler=lambda p: p.move_to,
    ),
    Tool(
        name="move_along",
        params=(Param("waypoints", "list[list[float]]"),),
        doc="""
        Move the gripper through the waypoints in order without stopping, in straight
        lines between them; each waypoint is [x, y, z] or [x, y, z, yaw]. Use it for curved
        or back-and-forth paths.
        """,
        handler=lambda p: p.move_along,
    ),
    Tool(
        name="pick",
        params=(Param("target", "str | list[float]"),),
        returns="list[float]",
        doc="""
        Pick something up: open the gripper, come down from above onto the named object
        or part (or onto the point [x, y, z]), close the fingers across its narrow side and
        lift it 20 cm. Returns the pose [x, y, z, yaw] at which the fingers closed.
        """,
        handler=lambda p: p.pick,
    ),
    Tool(
        name="place",
        params=(Param("target", "str | list[float]"),),
        doc="""
        Put down what the gripper holds: carry it so its centre is above the named object
        (to set it onto or into it) or above the point [x, y] (onto the table there) or
        [x, y, z] (its bottom at height z), lower it, open the gripper and rise 10 cm.
        """,
        handler=lambda p: p.place,
    ),
    Tool(
        name="open_gripper",
        doc="Open the fingers fully.",
        handler=lambda p: p.open_gripper,
    ),
    Tool(
        name="close_gripper",
        doc="Close the fingers until they hold whatever is between them.",
        handler=lambda p: p.close_gripper,
    ),
    Tool(
        name="task_completed",
        doc="Call it last, once the whole task has been carried out.",
        handler=lambda p: p.task_completed,
    ),
)
"""The baseline's functions, in the order the prompt lists them."""
