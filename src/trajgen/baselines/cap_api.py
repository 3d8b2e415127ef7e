"""The Code-as-Policies-style baseline's functions, as documented stubs.

Their signatures and docstrings are the one source of the prompt's API section; the
host binds real handlers (trajgen.baselines.primitives.CapPrimitives) under the same
names. Positions come from the simulator's ground truth, as in the paper's
comparison. The stubs only describe; calling one raises.
"""

from __future__ import annotations

from collections.abc import Callable

__all__ = [
    "CAP_API",
    "close_gripper",
    "get_ee_pose",
    "get_obj_box",
    "get_obj_names",
    "get_obj_parts",
    "get_obj_pos",
    "move_along",
    "move_to",
    "open_gripper",
    "pick",
    "place",
    "task_completed",
]


def _unbound(name: str) -> RuntimeError:
    return RuntimeError(f"{name}() is bound by the robot runtime; this stub only documents it")


def get_obj_names() -> list[str]:
    """Names of the objects on the table, e.g. ["apple", "blue can", "can 2"]. Pass these
    exact strings to the other functions."""
    raise _unbound("get_obj_names")


def get_obj_parts(name: str) -> list[str]:
    """Names of the named object's parts, e.g. ["mug handle"] for "mug" ([] if none);
    the other functions take them like object names."""
    raise _unbound("get_obj_parts")


def get_obj_pos(name: str) -> list[float]:
    """[x, y, z] in metres: the centre of the named object's (or part's) bounding box."""
    raise _unbound("get_obj_pos")


def get_obj_box(name: str) -> dict[str, object]:
    """The named object's (or part's) bounding box as a dict: "center" [x, y, z],
    "width" and "length" (horizontal sides, width <= length), "height", "top" (z of its
    highest point), all in metres; "yaw_width" and "yaw_length" in radians, the
    direction along which each side is measured (a yaw that closes the fingers across
    that side)."""
    raise _unbound("get_obj_box")


def get_ee_pose() -> list[float]:
    """The gripper's pose now, [x, y, z, yaw]."""
    raise _unbound("get_ee_pose")


def move_to(pose: list[float]) -> None:
    """Move the gripper in a straight line to pose, [x, y, z] (keeping the yaw) or
    [x, y, z, yaw]. The gripper keeps its state (open or closed)."""
    raise _unbound("move_to")


def move_along(waypoints: list[list[float]]) -> None:
    """Move the gripper through the waypoints in order without stopping, in straight
    lines between them; each waypoint is [x, y, z] or [x, y, z, yaw]. Use it for curved
    or back-and-forth paths."""
    raise _unbound("move_along")


def pick(target: str | list[float]) -> list[float]:
    """Pick something up: open the gripper, come down from above onto the named object
    or part (or onto the point [x, y, z]), close the fingers across its narrow side and
    lift it 20 cm. Returns the pose [x, y, z, yaw] at which the fingers closed."""
    raise _unbound("pick")


def place(target: str | list[float]) -> None:
    """Put down what the gripper holds: carry it so its centre is above the named object
    (to set it onto or into it) or above the point [x, y] (onto the table there) or
    [x, y, z] (its bottom at height z), lower it, open the gripper and rise 10 cm."""
    raise _unbound("place")


def open_gripper() -> None:
    """Open the fingers fully."""
    raise _unbound("open_gripper")


def close_gripper() -> None:
    """Close the fingers until they hold whatever is between them."""
    raise _unbound("close_gripper")


def task_completed() -> None:
    """Call it last, once the whole task has been carried out."""
    raise _unbound("task_completed")


CAP_API: tuple[Callable[..., object], ...] = (
    get_obj_names,
    get_obj_parts,
    get_obj_pos,
    get_obj_box,
    get_ee_pose,
    move_to,
    move_along,
    pick,
    place,
    open_gripper,
    close_gripper,
    task_completed,
)
"""The baseline's functions, in the order the prompt lists them."""
