"""The baseline's motion primitives, run in the host on a ToolEnvironment.

Every motion is a dense straight-line trajectory handed to env.robot.execute, so the
same safety layer (workspace, step size, reachability) checks it as any model-written
trajectory. Object positions and sizes are measured now, as the episode's perception
mode measures (ToolEnvironment.measure: the top camera, or the simulator's geometry as
in the paper's comparison); the success check is never read.

Success detection reuses the loop's object tracks: on the first call of an attempt
every scene object is registered with env.detect_object (its printout is not shown
to the model), so the tracked boxes the judge reads cover the objects the code moved.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from trajgen.angles import fold, wrap
from trajgen.baselines.boxes import (
    GraspSite,
    SceneName,
    box_dict,
    grasp_site,
    scene_names,
)
from trajgen.environments import ToolEnvironment
from trajgen.perception import Box3D

__all__ = [
    "APPROACH_M",
    "LIFT_M",
    "RISE_M",
    "CapPrimitives",
]

APPROACH_M = 0.10
"""m above an object's top where pick and place start their descent."""
LIFT_M = 0.20
"""m pick raises a grasped object above its grasp height."""
RISE_M = 0.10
"""m place rises after letting go."""
TRAVEL_SPACING_M = 0.006
"""m between poses of free moves (12 cm/s at 50 ms per pose)."""
CONTACT_SPACING_M = 0.004
"""m between poses of descents, lifts and move_along paths (8 cm/s)."""
YAW_STEP_RAD = 0.05
"""rad of wrist turn per pose at most (1 rad/s)."""
_WRIST_BIAS_RAD = 0.5  # the Panda's wrist has more room anticlockwise
_DEFAULT_HOLD_OFFSET_M = 0.03  # grasp height above an unknown held object's bottom
_RELEASE_CLEARANCE_M = 0.01


def comfortable_yaw(yaw: float, x: float, y: float) -> float:
    """rad in [-pi, pi): yaw or yaw + pi (the same top-down grasp), whichever lies
    nearer the wrist's middle when the arm reaches towards (x, y)."""
    centre = math.atan2(y, x) - math.pi / 2 + _WRIST_BIAS_RAD
    return wrap(centre + fold(yaw - centre))


def _segment(start: Sequence[float], end: Sequence[float], spacing: float) -> NDArray[np.float64]:
    """Poses from start (excluded) to end (included), one every `spacing` m and at most
    YAW_STEP_RAD of turn apart; yaw turns the short way round."""
    p0, p1 = np.asarray(start[:3], float), np.asarray(end[:3], float)
    dyaw = wrap(float(end[3]) - float(start[3]))
    n = max(
        2, math.ceil(float(np.linalg.norm(p1 - p0)) / spacing), math.ceil(abs(dyaw) / YAW_STEP_RAD)
    )
    t = np.arange(1, n + 1, dtype=np.float64)[:, None] / n
    xyz = p0 + t * (p1 - p0)
    yaw = np.array([wrap(float(start[3]) + float(s) * dyaw) for s in t[:, 0]])
    out: NDArray[np.float64] = np.column_stack([xyz, yaw])
    return out


class CapPrimitives:
    """The baseline's API (trajgen.baselines.cap_api.CAP_API): one method per tool.

    Arguments arrive as the model's plain data; a bad one raises ValueError saying what
    would be valid (the sandbox shows it to the model).
    """

    def __init__(self, env: ToolEnvironment) -> None:
        self.env = env
        self.world = env.world
        self.robot = env.robot
        every = scene_names(env.world)
        self._objects = [n.name for n in every if n.part is None]
        self._parts = [n for n in every if n.part is not None]
        self._names: dict[str, SceneName] = {n.name: n for n in every}
        self._aliases: dict[str, str] = {}
        for n in every:
            if n.part is None:
                self._aliases.setdefault(n.object_name.lower(), n.name)
                self._aliases.setdefault(n.object_name.replace("_", " ").lower(), n.name)
        self._queries = list(dict.fromkeys(n.query for n in every))
        self._hold_offset: float | None = None
        self._hold_xy = (0.0, 0.0)
        self._hold_yaw = 0.0
        self._last_time = -1.0

    # --- bookkeeping ---------------------------------------------------------------
    def _begin_call(self) -> None:
        """Notice a new attempt (the world was reset) and register objects for tracking."""
        now = self.world.time
        if now < self._last_time:
            self._hold_offset = None
        self._last_time = now
        if not self.env.detected():
            for query in self._queries:
                self.env.detect_object(query)

    def _end_call(self) -> None:
        self._last_time = self.world.time

    def _lookup(self, name: object, what: str) -> SceneName:
        valid = ", ".join(repr(n) for n in self._names)
        if not isinstance(name, str):
            raise ValueError(
                f"{what} takes an object name as a string; got {name!r}. Valid names: {valid}"
            )
        key = " ".join(name.strip().lower().split())
        found = self._names.get(key) or self._names.get(self._aliases.get(key, ""))
        if found is None:
            raise ValueError(f"{what}: there is no object called {name!r}. Valid names: {valid}")
        return found

    @staticmethod
    def _point(value: object, what: str, sizes: tuple[int, ...]) -> list[float]:
        forms = " or ".join(f"{k} numbers" for k in sizes)
        if not isinstance(value, list) or len(value) not in sizes:
            raise ValueError(f"{what} takes a list of {forms}; got {value!r}")
        out: list[float] = []
        for v in value:
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
                raise ValueError(f"{what} takes a list of {forms} (finite); got {value!r}")
            out.append(float(v))
        return out

    def _box(self, n: SceneName) -> Box3D:
        """The named object's box, measured as the episode's perception mode measures."""
        box = self.env.measure(n.object_name, n.part)
        if box is None:
            raise ValueError(f"{n.name!r} cannot be measured: the camera sees too little of it")
        return box

    def _site(self, n: SceneName, whole: Box3D, max_open: float) -> GraspSite:
        """Where pick closes: the simulator's geometry with ground-truth perception, else
        the middle of the measured box, across its narrow side (or its long one when only
        that fits the opening)."""
        if self.env.config.perception == "ground-truth":
            return grasp_site(self.world, n.object_name, n.part, max_open)
        x, y, _ = whole.center
        narrow = whole.width <= max_open or whole.length > max_open
        yaw, span = (whole.yaw_width, whole.width) if narrow else (whole.yaw_length, whole.length)
        return GraspSite(x, y, whole.top_z, yaw, span)

    def _pose_now(self) -> list[float]:
        return self.robot.ee_pose().to_list()

    def _go(self, poses: list[NDArray[np.float64]]) -> None:
        if poses:
            self.robot.execute(np.concatenate(poses))

    def _line_to(self, target: Sequence[float], spacing: float) -> None:
        self._go([_segment(self._pose_now(), target, spacing)])

    # --- queries -------------------------------------------------------------------
    def get_obj_names(self) -> list[str]:
        self._begin_call()
        return list(self._objects)

    def get_obj_parts(self, name: object) -> list[str]:
        self._begin_call()
        n = self._lookup(name, "get_obj_parts")
        return [p.name for p in self._parts if p.object_name == n.object_name]

    def get_obj_pos(self, name: object) -> list[float]:
        self._begin_call()
        n = self._lookup(name, "get_obj_pos")
        return [round(v, 4) for v in self._box(n).center]

    def get_obj_box(self, name: object) -> dict[str, object]:
        self._begin_call()
        n = self._lookup(name, "get_obj_box")
        return box_dict(self._box(n))

    def get_ee_pose(self) -> list[float]:
        self._begin_call()
        return [round(v, 4) for v in self._pose_now()]

    # --- motions -------------------------------------------------------------------
    def move_to(self, pose: object) -> None:
        self._begin_call()
        p = self._point(pose, "move_to", (3, 4))
        now = self._pose_now()
        target = p if len(p) == 4 else [*p, now[3]]
        self._line_to(target, TRAVEL_SPACING_M)
        self._end_call()

    def move_along(self, waypoints: object) -> None:
        self._begin_call()
        if not isinstance(waypoints, list) or not waypoints:
            raise ValueError(
                f"move_along takes a non-empty list of waypoints, each [x, y, z] or "
                f"[x, y, z, yaw]; got {waypoints!r}"
            )
        pose = self._pose_now()
        parts: list[NDArray[np.float64]] = []
        for i, w in enumerate(waypoints):
            p = self._point(w, f"move_along waypoint {i}", (3, 4))
            target = p if len(p) == 4 else [*p, pose[3]]
            parts.append(_segment(pose, target, CONTACT_SPACING_M))
            pose = target
        self._go(parts)
        self._end_call()

    def _rise_to(self, z: float) -> None:
        now = self._pose_now()
        if now[2] < z - 1e-3:
            self._line_to([now[0], now[1], z, now[3]], CONTACT_SPACING_M)

    def pick(self, target: object) -> list[float]:
        self._begin_call()
        max_open = self.robot.gripper.max_opening
        if isinstance(target, str):
            n = self._lookup(target, "pick")
            whole = self._box(n)
            site = self._site(n, whole, max_open)
            if site.span > max_open:
                raise ValueError(
                    f"pick({n.name!r}): it is {site.span:.3f} m across where it would be "
                    f"grasped, wider than the gripper opens ({max_open:.3f} m); pick a part "
                    "of it (see get_obj_parts) or grasp it with move_to and close_gripper"
                )
            x, y, side = site.x, site.y, site.yaw
            z = max(0.012, site.top - min(0.03, site.top / 2))
            approach = whole.top_z + APPROACH_M
            bottom = whole.bottom_z
            centre = whole.center
        else:
            x, y, z = self._point(target, "pick", (3,))
            side, approach, bottom = 0.0, z + APPROACH_M, max(0.0, z - _DEFAULT_HOLD_OFFSET_M)
            centre = (x, y, z)
        yaw = comfortable_yaw(side, x, y)
        self.robot.open_gripper()
        self._rise_to(approach)
        now = self._pose_now()
        self._go(
            [
                _segment(now, [x, y, max(approach, now[2]), yaw], TRAVEL_SPACING_M),
                _segment([x, y, max(approach, now[2]), yaw], [x, y, z, yaw], CONTACT_SPACING_M),
            ]
        )
        grasp = self._pose_now()
        self.robot.close_gripper()
        self._line_to([x, y, z + LIFT_M, yaw], CONTACT_SPACING_M)
        self._hold_offset = z - bottom
        self._hold_xy = (centre[0] - grasp[0], centre[1] - grasp[1])
        self._hold_yaw = grasp[3]
        self._end_call()
        return [round(v, 4) for v in grasp]

    def place(self, target: object) -> None:
        self._begin_call()
        offset = _DEFAULT_HOLD_OFFSET_M if self._hold_offset is None else self._hold_offset
        if isinstance(target, str):
            n = self._lookup(target, "place")
            box = self._box(n)
            x, y, _ = box.center
            release = box.top_z + offset + _RELEASE_CLEARANCE_M
        else:
            p = self._point(target, "place", (2, 3))
            x, y = p[0], p[1]
            bottom = p[2] if len(p) == 3 else 0.0
            release = bottom + offset + _RELEASE_CLEARANCE_M
        release = max(release, self.robot.limits.z_min)
        now = self._pose_now()
        carry = max(now[2], release + APPROACH_M)
        yaw = now[3]
        if self._hold_offset is not None:
            # put the held object's centre, not the fingers, over the target
            turn = yaw - self._hold_yaw
            ox, oy = self._hold_xy
            x -= ox * math.cos(turn) - oy * math.sin(turn)
            y -= ox * math.sin(turn) + oy * math.cos(turn)
        self._rise_to(carry)
        self._go(
            [
                _segment([now[0], now[1], carry, yaw], [x, y, carry, yaw], TRAVEL_SPACING_M),
                _segment([x, y, carry, yaw], [x, y, release, yaw], CONTACT_SPACING_M),
            ]
        )
        self.robot.open_gripper()
        self._hold_offset = None
        self._line_to([x, y, release + RISE_M, yaw], CONTACT_SPACING_M)
        self._end_call()

    def open_gripper(self) -> None:
        self._begin_call()
        self.env.open_gripper()
        self._end_call()

    def close_gripper(self) -> None:
        self._begin_call()
        self.env.close_gripper()
        self._end_call()

    def task_completed(self) -> None:
        self._begin_call()
        self.env.task_completed()
