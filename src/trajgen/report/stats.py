"""Rates with 95% Wilson score intervals, the counts behind them, and the exact McNemar
test of two paired success records."""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["Z_95", "Rate", "mcnemar_exact", "rate", "wilson_interval"]

Z_95 = 1.959963984540054
"""The standard normal quantile for a two-sided 95% interval."""


def wilson_interval(successes: int, n: int, z: float = Z_95) -> tuple[float, float]:
    """The Wilson score interval (low, high) for successes out of n, as fractions in [0, 1].

    n = 0 gives (0.0, 1.0): no trial says nothing.
    """
    if n < 0 or successes < 0 or successes > n:
        raise ValueError(f"need 0 <= successes <= n, got successes={successes}, n={n}")
    if n == 0:
        return 0.0, 1.0
    p = successes / n
    z2 = z * z
    centre = (p + z2 / (2 * n)) / (1 + z2 / n)
    half = z / (1 + z2 / n) * math.sqrt(p * (1 - p) / n + z2 / (4 * n * n))
    low = 0.0 if successes == 0 else max(0.0, centre - half)
    high = 1.0 if successes == n else min(1.0, centre + half)
    return low, high


@dataclass(frozen=True)
class Rate:
    """k of n, with value = k / n (None when n = 0) and its 95% Wilson interval (fractions)."""

    k: int
    n: int
    low: float
    high: float

    @property
    def value(self) -> float | None:
        return self.k / self.n if self.n else None

    def text(self) -> str:
        """'60% (3/5) [23-88]' in percent; '-' when n = 0."""
        if self.n == 0:
            return "-"
        assert self.value is not None
        return (
            f"{100 * self.value:.0f}% ({self.k}/{self.n}) "
            f"[{100 * self.low:.0f}\u2013{100 * self.high:.0f}]"
        )


def rate(k: int, n: int) -> Rate:
    low, high = wilson_interval(k, n)
    return Rate(k, n, low, high)


def mcnemar_exact(b: int, c: int) -> float:
    """The two-sided exact McNemar p-value of b pairs where only the first succeeded and c
    where only the second did: under "equally good", each of the n = b + c discordant
    pairs favours either with probability 1/2, p = min(1, 2 * P(X <= min(b, c))) for X ~
    Binomial(n, 1/2). No discordant pair gives 1.0."""
    if b < 0 or c < 0:
        raise ValueError(f"need counts >= 0, got b={b}, c={c}")
    n = b + c
    if n == 0:
        return 1.0
    tail = sum(math.comb(n, i) for i in range(min(b, c) + 1))
    return min(1.0, (2 * tail) / (1 << n))
