"""Ground-truth boxes of scene objects and their parts, from the simulator's current state.

The Code-as-Policies comparison of the paper ran with ground-truth object poses, so
the baseline's perception is the simulator: each object's (or part's) geoms, as
built from the object library, give an oriented box in the world frame. Nothing
here reads a task's success check.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from trajgen.perception import Box3D
from trajgen.perception.truth import geom_points, object_geoms, true_box
from trajgen.sim import SceneObject, World

__all__ = [
    "GraspSite",
    "SceneName",
    "box_dict",
    "grasp_site",
    "object_box",
    "scene_names",
]


def box_dict(box: Box3D) -> dict[str, object]:
    """A box as plain data, rounded to 0.1 mm / 1 mrad, as the model's code receives it
    from get_obj_box: center [x, y, z], width, length, height, top (m); yaw_width,
    yaw_length (rad in [-pi/2, pi/2))."""
    return {
        "center": [round(v, 4) for v in box.center],
        "width": round(box.width, 4),
        "length": round(box.length, 4),
        "height": round(box.height, 4),
        "yaw_width": round(box.yaw_width, 3),
        "yaw_length": round(box.yaw_length, 3),
        "top": round(box.top_z, 4),
    }


@dataclass(frozen=True)
class SceneName:
    """How the baseline names one object or part to the model.

    name: e.g. "apple", "blue can", "can 2", "mug handle". object_name: the scene's
    object. part: None for the whole object, else the part name. query: the words
    that select the same object for the camera (used to track it for success
    detection).
    """

    name: str
    object_name: str
    part: str | None
    query: str


def scene_names(world: World) -> list[SceneName]:
    """Every object, then every part, of the world's scene, with a unique name each.

    An object is called by its category when it is the only one of its kind, by colour
    and category when that tells it apart ("blue can"), else by category and number in
    scene order ("can 2"). Parts are "<object name> <part>" ("mug handle").
    """
    objects = world.built.objects
    described: list[tuple[SceneObject, str, str]] = []
    for obj in objects:
        label = world.labels[obj.seg_id]
        described.append((obj, str(label.category), str(label.colour)))
    categories = [c for _, c, _ in described]
    coloured = [f"{col} {c}".strip() for _, c, col in described]
    out: list[SceneName] = []
    counters: dict[str, int] = {}
    for obj, category, colour in described:
        if categories.count(category) == 1:
            name, query = category, category
        elif colour and coloured.count(f"{colour} {category}") == 1:
            name = query = f"{colour} {category}"
        else:
            counters[category] = counters.get(category, 0) + 1
            name, query = f"{category} {counters[category]}", category
        out.append(SceneName(name, obj.name, None, query))
    for whole, obj in zip(list(out), objects, strict=True):
        for part in obj.part_seg_ids:
            out.append(SceneName(f"{whole.name} {part}", obj.name, part, whole.query))
    return out


def object_box(world: World, object_name: str, part: str | None = None) -> Box3D:
    """The oriented box of an object (or its part) now, from the simulator's geometry
    (trajgen.perception.truth.true_box, the ground-truth perception's box). KeyError
    names the valid objects/parts."""
    return true_box(world, object_name, part)


@dataclass(frozen=True)
class GraspSite:
    """Where a top-down grasp of an object (or part) closes.

    x, y: m, centre of the geom nearest the middle of the object's box (a banana's
    middle segment, one piece of a bowl's rim; of geoms stacked there, the highest).
    top: m, that geom's highest z.
    yaw: rad, the direction the fingers close along: across the whole object's narrow
    side, or across its long side when only that fits. span: m, the geom's extent along
    yaw (what the fingers must open around).
    """

    x: float
    y: float
    top: float
    yaw: float
    span: float


def grasp_site(
    world: World, object_name: str, part: str | None = None, max_span: float = math.inf
) -> GraspSite:
    """The grasp of object_name (or its part): the geom nearest the middle of its box,
    closed across the object's narrow side, or across the long side when the narrow
    direction spans more than max_span (m). Neither fitting returns the narrow one."""
    whole = object_box(world, object_name, part)
    obj = world.built.object(object_name)
    cx, cy, _ = whole.center
    pieces = [geom_points(world, g) for g in object_geoms(world, obj, part)]
    # nearest the middle; of pieces stacked there (a pen's barrel over its tip), the top one
    piece = min(
        pieces,
        key=lambda p: (
            round(math.hypot(*(p[:, :2].mean(axis=0) - (cx, cy))) / 0.005),
            -float(p[:, 2].max()),
        ),
    )
    px, py = (piece[:, :2].min(axis=0) + piece[:, :2].max(axis=0)) / 2
    spans = []
    for yaw in (whole.yaw_width, whole.yaw_length):
        along = piece[:, :2] @ np.array([math.cos(yaw), math.sin(yaw)])
        spans.append((float(along.max() - along.min()), yaw))
    span, yaw = spans[0] if spans[0][0] <= max_span or spans[1][0] > max_span else spans[1]
    return GraspSite(float(px), float(py), float(piece[:, 2].max()), yaw, span)
