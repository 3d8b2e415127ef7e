"""Synthetic ground-truth traces for testing success checks without physics.

Each object moves from where its scene spec stands it to a given final pose,
optionally rising by `lift` m in the middle of the episode; lowest_z comes
from the tasks' own sampled solids, so it agrees with the checks' geometry.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from trajgen.sim.types import SceneSpec, Trace
from trajgen.tasks.geometry import quat_to_matrix
from trajgen.tasks.kinds import kind_info

T = 120
DT = 0.025


def yaw_quat(yaw: float) -> np.ndarray:
    return np.array([math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)])


def lying_quat(yaw: float) -> np.ndarray:
    """Body z-axis horizontal, pointing along yaw."""
    q_pitch = np.array([math.cos(math.pi / 4), 0.0, math.sin(math.pi / 4), 0.0])  # z -> x
    q_yaw = yaw_quat(yaw)
    w1, x1, y1, z1 = q_yaw
    w2, x2, y2, z2 = q_pitch
    return np.array(
        [
            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
        ]
    )


@dataclass
class Motion:
    """Where one object ends: final (x, y) (None = stays), final quat (None = stays),
    lift: m it rises at mid-episode (held for 40% of it), held_at_end: the robot still
    touches it at the last sample."""

    xy: tuple[float, float] | None = None
    quat: np.ndarray | None = None
    lift: float = 0.0
    rest_z: float | None = None
    held_at_end: bool = False


@dataclass
class Plan:
    motions: dict[str, Motion] = field(default_factory=dict)
    touching: list[tuple[str, str]] = field(default_factory=list)


def _rest_height(kind: str, scale: float, quat: np.ndarray) -> float:
    pts = kind_info(kind, scale).shape.points @ quat_to_matrix(quat).T
    return float(-pts[:, 2].min())


def make_trace(scene: SceneSpec, plan: Plan | None = None) -> Trace:
    plan = plan or Plan()
    names = tuple(o.name for o in scene.objects)
    n = len(names)
    t = np.arange(T) * DT
    s = np.clip((t - t[-1] * 0.2) / (t[-1] * 0.6), 0.0, 1.0)  # 0 -> 1 progress
    bump = ((t > t[-1] * 0.3) & (t < t[-1] * 0.7)).astype(float)
    pos = np.zeros((T, n, 3))
    quat = np.zeros((T, n, 4))
    lowest = np.zeros((T, n))
    robot = np.zeros((T, n), dtype=bool)
    for k, o in enumerate(scene.objects):
        m = plan.motions.get(o.name, Motion())
        q0 = lying_quat(o.yaw) if o.lying else yaw_quat(o.yaw)
        q1 = q0 if m.quat is None else m.quat
        z0 = _rest_height(o.kind, o.scale, q0)
        z1 = _rest_height(o.kind, o.scale, q1) if m.rest_z is None else m.rest_z
        x1, y1 = (o.x, o.y) if m.xy is None else m.xy
        for i in range(T):
            qi = q0 if s[i] < 0.5 else q1
            zi = (z0 if s[i] < 0.5 else z1) + m.lift * bump[i]
            pos[i, k] = [o.x + (x1 - o.x) * s[i], o.y + (y1 - o.y) * s[i], zi]
            quat[i, k] = qi
            pts = kind_info(o.kind, o.scale).shape.world_points(pos[i, k], qi)
            lowest[i, k] = pts[:, 2].min()
        moving = (m.xy is not None) or (m.quat is not None) or m.lift > 0
        robot[:, k] = moving & (s > 0) & (s < 1)
        robot[-1, k] = m.held_at_end
    touching = np.zeros((T, n, n), dtype=bool)
    for a, b in plan.touching:
        i, j = names.index(a), names.index(b)
        touching[T // 2, i, j] = touching[T // 2, j, i] = True
    return Trace(
        object_names=names,
        time=t,
        pos=pos,
        quat=quat,
        tcp=np.zeros((T, 4)),
        gripper_width=np.full(T, 0.08),
        gripper_closed=np.zeros(T, dtype=bool),
        touching_table=lowest < 0.001,
        touching_robot=robot,
        touching=touching,
        lowest_z=lowest,
    )
