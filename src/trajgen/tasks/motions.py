"""Motion recipes the reference plans share, written as steps of a Script.

Everything here works from printed detections (position, sides, height and
their yaws), the way a model would reason about a top-down grasp: approach
from above, descend to a grasp height a little below the object's top, close,
lift straight up; push with the closed gripper low behind the object.
"""

from __future__ import annotations

import math

from trajgen.angles import fold, wrap
from trajgen.perception import Detection
from trajgen.robots import ROBOTS
from trajgen.tasks.reference import Script, angle_between

__all__ = [
    "APPROACH_M",
    "LIFT_BY_M",
    "beside_yaw",
    "carry_to",
    "easy_yaw",
    "grasp_height",
    "leftmost",
    "pick_up",
    "push",
    "rightmost",
]

APPROACH_M = 0.10
"""m, how far above an object's top the gripper comes before descending."""
_PUSH_GAP_M = 0.05  # m between the object's side and the fingers' centre when lowering
_CONTACT_AFTER_M = 0.04  # the start gap less the closed fingers' 1 cm half-thickness
_WRIST_ABOVE_TIPS_M = 0.17  # m from the fingertips up to the bottom of the arm's wrist
MAX_OPENING_M = min(e.max_opening for e in ROBOTS.values() if e.runs == "simulation")
"""m, widest object the reference grasps across: the narrowest opening of the simulated
robots' grippers (trajgen.robots.catalog); the zero-shot prompt does not state the
opening, so the reference cannot read it from there."""
LIFT_BY_M = 0.15
"""m, how far the reference raises a grasped object: the paper asks for 10 cm, and a
grasp may slip a centimetre or two while lifting."""
# the Panda's wrist turns further anticlockwise than clockwise; the Sawyer's turns
# 270 deg either way, so the bias costs it nothing
_WRIST_BIAS_RAD = 0.5


def easy_yaw(yaw: float, x: float, y: float) -> float:
    """rad: yaw or yaw + pi (the same top-down grasp), whichever the wrist reaches most
    comfortably at (x, y): the arm turns towards the point (atan2(y, x) - pi/2 from
    facing +y) and the wrist has more room anticlockwise, so prefer yaws near that."""
    centre = math.atan2(y, x) - math.pi / 2 + _WRIST_BIAS_RAD
    out = centre + fold(yaw - centre)
    if out > math.pi:
        out -= math.pi
    elif out < -math.pi:
        out += math.pi
    return out  # within the workspace's yaw limits [-pi, pi]


def leftmost(dets: tuple[Detection, ...]) -> Detection:
    return min(dets, key=lambda d: d.x)


def rightmost(dets: tuple[Detection, ...]) -> Detection:
    return max(dets, key=lambda d: d.x)


def grasp_height(det: Detection) -> float:
    """m, the controlled point's height for a grasp: 3 cm below the top, or halfway
    up for objects lower than 6 cm (the pads then hold the widest part)."""
    return max(0.012, det.top - min(0.03, det.top / 2))


def beside_yaw(x: float, y: float, other_x: float, other_y: float) -> float:
    """rad: a yaw for setting something down at (x, y) next to an object at (other_x,
    other_y): the fingers side by side facing it (the hand's thin side towards it) and
    the wrist, which sits towards yaw - pi/2, on the far side."""
    return wrap(math.atan2(other_y - y, other_x - x) - math.pi / 2)


def pick_up(
    s: Script,
    det: Detection,
    lift_to: float | None = None,
    what: str = "the object",
    *,
    hold: bool = True,
    yaw: float | None = None,
) -> Script:
    """Open, come above `det`, descend, close across its width (or at `yaw`), lift to
    `lift_to` m (default: LIFT_BY_M above the grasp height) and, with hold, keep it up 0.5 s.

    Without yaw, an object wider than MAX_OPENING_M raises ValueError (it is not
    silently grasped along its length)."""
    if yaw is None:
        if det.width > MAX_OPENING_M:
            raise ValueError(
                f"{what} is {det.width:.3f} m wide, more than the {MAX_OPENING_M} m the "
                f"gripper grasps across; pick_up will not grasp it along its "
                f"{det.length:.3f} m length by itself: pass yaw= for a grasp you chose "
                "(e.g. across a narrower part)"
            )
        yaw = easy_yaw(det.yaw_width, det.x, det.y)
    z = grasp_height(det)
    lift_to = z + LIFT_BY_M if lift_to is None else lift_to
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
    if hold:
        s.hold(f"hold {what} up for a moment")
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
    gripper at `height`: start 5 cm behind it (the hand is about 3 cm thick), travel
    until the object has moved `distance` (the fingers touch it after about 4 cm), then
    back off and rise.

    The fingers lie across the heading. The arm's wrist sits about 9 cm to one side
    of the hand (towards -y at yaw 0) and some 17 cm above the fingertips, so for an
    object taller than that the hand is turned, once low enough, to put the wrist
    behind the push instead of over the object."""
    ux, uy = math.cos(heading), math.sin(heading)
    back = det.length / 2 + _PUSH_GAP_M
    sx, sy = det.x - ux * back, det.y - uy * back
    yaw = easy_yaw(heading + math.pi / 2, sx, sy)
    s.grip(True, "a closed gripper pushes as one block")
    s.move(f"move above the start of the push, behind {what}", sx, sy, det.top + APPROACH_M, yaw)
    if height + _WRIST_ABOVE_TIPS_M < det.top + 0.01:
        trailing = wrap(heading - math.pi / 2)
        if angle_between(trailing, yaw) > math.pi / 2:
            yaw = yaw + wrap(trailing - yaw)
            s.move(
                "turn the hand so the wrist trails behind the push",
                sx,
                sy,
                det.top - _WRIST_ABOVE_TIPS_M + 0.06,
                yaw,
                spacing=0.004,
            )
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
    bx, by = ex - ux * _PUSH_GAP_M, ey - uy * _PUSH_GAP_M
    s.move(f"back away from {what} at the same height", bx, by, height, yaw, spacing=0.003)
    return s.move("rise clear", bx, by, det.top + APPROACH_M, yaw)
