"""Motion recipes the reference plans share, written as steps of a Script.

Everything here works from printed detections (position, sides, height and
their yaws), the way a model would reason about a top-down grasp: approach
from above, descend to a grasp height a little below the object's top, close,
lift straight up; push with the closed gripper low behind the object.
"""

from __future__ import annotations

import math

from trajgen.tasks.reference import Detection, Script

__all__ = [
    "APPROACH_M",
    "carry_to",
    "grasp_height",
    "leftmost",
    "pick_up",
    "push",
    "rightmost",
]

APPROACH_M = 0.10
"""m, how far above an object's top the gripper comes before descending."""
_CONTACT_AFTER_M = 0.025  # 3.5 cm start gap less the closed fingers' 1 cm half-thickness
MAX_OPENING_M = 0.08
"""m, widest object the reference grasps across (the Panda opens 0.083 m)."""


def leftmost(dets: tuple[Detection, ...]) -> Detection:
    return min(dets, key=lambda d: d.x)


def rightmost(dets: tuple[Detection, ...]) -> Detection:
    return max(dets, key=lambda d: d.x)


def grasp_height(det: Detection) -> float:
    """m, the controlled point's height for a grasp: 3 cm below the top, or halfway
    up for objects lower than 6 cm (the pads then hold the widest part)."""
    return max(0.012, det.top - min(0.03, det.top / 2))


def pick_up(s: Script, det: Detection, lift_to: float = 0.2, what: str = "the object") -> Script:
    """Open, come above `det`, descend, close across its width, lift to `lift_to` m."""
    yaw = det.yaw_width if det.width <= MAX_OPENING_M else det.yaw_length
    z = grasp_height(det)
    s.move(
        f"move above {what}, fingers across its narrow side",
        det.x,
        det.y,
        det.top + APPROACH_M,
        yaw,
    )
    s.grip(False, "open before descending")
    s.move(f"lower the gripper around {what}", det.x, det.y, z, yaw, spacing=0.004)
    s.grip(True, f"grasp {what}")
    s.move(f"lift {what} straight up", det.x, det.y, lift_to, yaw, spacing=0.004)
    return s


def carry_to(
    s: Script,
    x: float,
    y: float,
    release_z: float,
    what: str = "the object",
    yaw: float | None = None,
) -> Script:
    """From a lifted grasp: move over (x, y) at the current height, lower to
    `release_z`, open, and rise clear."""
    _, _, z, cur_yaw = s.pose
    yaw = cur_yaw if yaw is None else yaw
    s.move(f"carry {what} over the target", x, y, z, yaw)
    s.move(f"lower {what}", x, y, release_z, yaw, spacing=0.004)
    s.grip(False, f"release {what}")
    s.move("rise clear of it", x, y, max(z, release_z + 0.1), yaw)
    return s


def push(
    s: Script,
    det: Detection,
    heading: float,
    distance: float,
    height: float,
    what: str = "the object",
) -> Script:
    """Push `det` about `distance` m along `heading` (rad from +x) with the closed
    gripper at `height`: start 3.5 cm behind it, travel until the object has moved
    `distance` (the fingers touch it after about 2.5 cm), then back off and rise."""
    ux, uy = math.cos(heading), math.sin(heading)
    back = det.length / 2 + 0.035
    yaw = math.remainder(heading + math.pi / 2, math.pi)
    if yaw >= math.pi / 2:
        yaw -= math.pi
    sx, sy = det.x - ux * back, det.y - uy * back
    s.grip(True, "a closed gripper pushes as one block")
    s.move(f"move above the start of the push, behind {what}", sx, sy, det.top + APPROACH_M, yaw)
    s.move("lower to pushing height", sx, sy, height, yaw, spacing=0.004)
    s.move(
        f"push {what} {distance:.2f} m along the heading",
        sx + ux * (distance + _CONTACT_AFTER_M),
        sy + uy * (distance + _CONTACT_AFTER_M),
        height,
        yaw,
        spacing=0.003,
    )
    ex, ey, _, _ = s.pose
    s.move("back off and rise clear", ex - ux * 0.03, ey - uy * 0.03, det.top + APPROACH_M, yaw)
    return s
