"""Surface gaps: the pruned search returns the all-pairs minimum, bit for bit."""

from __future__ import annotations

import math

import numpy as np
import pytest

from trajgen.tasks.geometry import Primitive, Shape, quat_to_matrix, surface_gap
from trajgen.tasks.kinds import kind_info


def _all_pairs_gap(a: Shape, pa: np.ndarray, qa: np.ndarray, b: Shape, pb: np.ndarray, qb: np.ndarray) -> float:  # noqa: E501  # fmt: skip
    """The gap by definition: the smallest distance over every pair of surface points
    (in blocks of rows, to bound the memory)."""
    wa, wb = a.world_points(pa, qa), b.world_points(pb, qb)
    best = min(
        float(((wa[k : k + 128, None, :] - wb[None, :, :]) ** 2).sum(axis=2).min())
        for k in range(0, len(wa), 128)
    )
    return math.sqrt(best)


def _yaw(rad: float) -> np.ndarray:
    return np.array([math.cos(rad / 2), 0.0, 0.0, math.sin(rad / 2)])


@pytest.mark.parametrize(
    ("inner", "outer", "offset"),
    [
        ("apple", "bowl", (0.0, 0.0, -0.01)),  # resting inside: the boxes overlap
        ("apple", "bowl", (0.03, -0.01, 0.03)),
        ("can", "cup", (0.09, 0.0, 0.0)),  # side by side, about touching
        ("pen", "can", (0.0, 0.2, 0.05)),  # apart
        ("sponge", "plate", (0.0, 0.0, 0.02)),  # lying on it
    ],
)
def test_gap_between_object_surfaces_is_the_all_pairs_minimum(
    inner: str, outer: str, offset: tuple[float, float, float]
) -> None:
    a, b = kind_info(inner).shape, kind_info(outer).shape
    pa, pb = np.array([0.1, 0.4, 0.05]) + offset, np.array([0.1, 0.4, 0.05])
    for yaw in (0.0, 0.7, 2.9):
        want = _all_pairs_gap(a, pa, _yaw(yaw), b, pb, _yaw(-yaw))
        assert surface_gap(a, pa, _yaw(yaw), b, pb, _yaw(-yaw)) == want


def test_gap_is_exact_for_random_solids_in_random_poses() -> None:
    rng = np.random.default_rng(11)
    forms = ("box", "cylinder", "sphere", "capsule")
    for _ in range(30):
        shapes = []
        for _ in range(2):
            form = forms[int(rng.integers(len(forms)))]
            size = tuple(float(s) for s in rng.uniform(0.005, 0.02, 3))
            shapes.append(Shape.union([Primitive(form, size)]))  # type: ignore[arg-type]
        pa, pb = rng.uniform(-0.06, 0.06, 3), rng.uniform(-0.06, 0.06, 3)
        qa, qb = rng.normal(size=4), rng.normal(size=4)
        want = _all_pairs_gap(shapes[0], pa, qa, shapes[1], pb, qb)
        assert surface_gap(shapes[0], pa, qa, shapes[1], pb, qb) == want


def test_gap_of_touching_and_coincident_points_is_zero() -> None:
    s = Shape(np.array([[0.0, 0.0, 0.0], [0.01, 0.0, 0.0]]))
    t = Shape(np.array([[0.01, 0.0, 0.0], [0.5, 0.5, 0.5]]))
    q = np.array([1.0, 0.0, 0.0, 0.0])
    assert surface_gap(s, np.zeros(3), q, t, np.zeros(3), q) == 0.0
    assert quat_to_matrix(q).tolist() == np.eye(3).tolist()
