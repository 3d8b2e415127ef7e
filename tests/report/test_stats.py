"""Wilson intervals against published values; rates' text."""

from __future__ import annotations

import math

import pytest

from trajgen.report import rate, wilson_interval


@pytest.mark.parametrize(
    ("k", "n", "low", "high"),
    [
        # Newcombe (1998), Statistics in Medicine 17:857, Table I, method 3 (Wilson score).
        (81, 263, 0.2553, 0.3662),
        (15, 148, 0.0624, 0.1605),
        (0, 20, 0.0, 0.1611),
        (1, 29, 0.0061, 0.1718),
        # Brown, Cai and DasGupta-style small-n case: 3 of 5 (symmetry with 2 of 5 below).
        (3, 5, 0.2307, 0.8824),
        (5, 5, 0.5655, 1.0),
    ],
)
def test_wilson_matches_published_values(k: int, n: int, low: float, high: float) -> None:
    got = wilson_interval(k, n)
    assert got == pytest.approx((low, high), abs=5e-5)


def test_wilson_is_symmetric_and_contains_the_estimate() -> None:
    for n in (1, 5, 30):
        for k in range(n + 1):
            lo, hi = wilson_interval(k, n)
            lo2, hi2 = wilson_interval(n - k, n)
            assert lo == pytest.approx(1 - hi2) and hi == pytest.approx(1 - lo2)
            assert 0 <= lo <= k / n <= hi <= 1


def test_wilson_narrows_with_more_trials_and_rejects_bad_counts() -> None:
    assert math.isclose(wilson_interval(0, 0)[0], 0.0) and wilson_interval(0, 0)[1] == 1.0
    widths = [hi - lo for lo, hi in (wilson_interval(n // 2, n) for n in (4, 40, 400))]
    assert widths == sorted(widths, reverse=True)
    with pytest.raises(ValueError, match="successes <= n"):
        wilson_interval(6, 5)


def test_rate_text_in_percent() -> None:
    assert rate(3, 5).text() == "60% (3/5) [23\u201388]"
    assert rate(0, 0).text() == "-" and rate(0, 0).value is None
