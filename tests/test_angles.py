import math

import pytest

from trajgen.angles import fold, wrap


@pytest.mark.parametrize(
    ("a", "expected"),
    [(0.0, 0.0), (math.pi, -math.pi), (-math.pi, -math.pi), (3 * math.pi / 2, -math.pi / 2),
     (-3 * math.pi / 2, math.pi / 2), (7.0, 7.0 - 2 * math.pi), (-1e-18, -1e-18)],
)  # fmt: skip
def test_wrap_lands_in_half_open_interval(a: float, expected: float) -> None:
    out = wrap(a)
    assert -math.pi <= out < math.pi
    assert out == pytest.approx(expected, abs=1e-12)


@pytest.mark.parametrize(
    ("a", "expected"),
    [(0.0, 0.0), (math.pi / 2, -math.pi / 2), (-math.pi / 2, -math.pi / 2), (math.pi, 0.0),
     (2.0, 2.0 - math.pi), (-2.0, -2.0 + math.pi)],
)  # fmt: skip
def test_fold_lands_in_half_open_interval(a: float, expected: float) -> None:
    out = fold(a)
    assert -math.pi / 2 <= out < math.pi / 2
    assert out == pytest.approx(expected, abs=1e-12)
