"""The benchmarks' shared method: pinned thread counts, interleaved variants, settled spreads.

Import this module first (before numpy, mujoco or cv2): it pins the BLAS/OpenMP pools
to one thread so that a figure measures the code, not how many threads a library chose
on a shared machine. Then compare() runs the variants in rounds, each round running
every variant once in a rotated order, so load on the machine hits all variants alike;
it stops when the median of each ratio to the baseline has settled (changed by less
than `tolerance` over the last three rounds) or at a time cap. Ratios are paired per
round (this round's variant time over this round's baseline time), and reported as the
median with the interquartile range; times are reported as min and median.
"""

from __future__ import annotations

import os

for _var in (
    "OMP_NUM_THREADS",
    "OPENBLAS_NUM_THREADS",
    "MKL_NUM_THREADS",
    "NUMEXPR_NUM_THREADS",
    "VECLIB_MAXIMUM_THREADS",
):
    os.environ.setdefault(_var, "1")
os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("PYOPENGL_PLATFORM", "egl")

import platform  # noqa: E402
import statistics  # noqa: E402
import time  # noqa: E402
from collections.abc import Callable, Mapping  # noqa: E402
from dataclasses import dataclass  # noqa: E402

__all__ = ["Comparison", "Ratio", "Timing", "compare", "machine"]


@dataclass(frozen=True)
class Timing:
    """One variant's samples. min_s, median_s: s per call; spread: (p75 - p25) / median."""

    name: str
    samples_s: tuple[float, ...]

    @property
    def min_s(self) -> float:
        return min(self.samples_s)

    @property
    def median_s(self) -> float:
        return statistics.median(self.samples_s)

    @property
    def spread(self) -> float:
        return _iqr(self.samples_s) / self.median_s


@dataclass(frozen=True)
class Ratio:
    """baseline time / variant time per round (> 1: the variant is faster).

    median: of the paired per-round ratios; p25, p75: their quartiles; of_mins: the ratio
    of the two minimum times.
    """

    variant: str
    baseline: str
    per_round: tuple[float, ...]
    of_mins: float

    @property
    def median(self) -> float:
        return statistics.median(self.per_round)

    @property
    def p25(self) -> float:
        return _quantile(self.per_round, 0.25)

    @property
    def p75(self) -> float:
        return _quantile(self.per_round, 0.75)


@dataclass(frozen=True)
class Comparison:
    """What compare() measured: rounds run, whether the ratios settled before the cap."""

    timings: dict[str, Timing]
    ratios: dict[str, Ratio]
    rounds: int
    settled: bool
    wall_s: float

    def summary(self) -> dict[str, object]:
        """A JSON-able digest: per variant min/median ms and spread, per ratio median/IQR."""
        return {
            "rounds": self.rounds,
            "settled": self.settled,
            "wall_s": round(self.wall_s, 2),
            "timings": {
                k: {
                    "min_ms": round(t.min_s * 1e3, 4),
                    "median_ms": round(t.median_s * 1e3, 4),
                    "spread": round(t.spread, 3),
                }
                for k, t in self.timings.items()
            },
            "ratios": {
                k: {
                    "median": round(r.median, 3),
                    "p25": round(r.p25, 3),
                    "p75": round(r.p75, 3),
                    "of_mins": round(r.of_mins, 3),
                }
                for k, r in self.ratios.items()
            },
        }


def _quantile(xs: tuple[float, ...] | list[float], q: float) -> float:
    s = sorted(xs)
    if len(s) == 1:
        return s[0]
    pos = q * (len(s) - 1)
    lo = int(pos)
    hi = min(lo + 1, len(s) - 1)
    return s[lo] + (s[hi] - s[lo]) * (pos - lo)


def _iqr(xs: tuple[float, ...]) -> float:
    return _quantile(xs, 0.75) - _quantile(xs, 0.25)


def compare(
    variants: Mapping[str, Callable[[], object]],
    *,
    baseline: str,
    per_call: Mapping[str, int] | None = None,
    min_rounds: int = 7,
    max_rounds: int = 200,
    time_cap_s: float = 60.0,
    tolerance: float = 0.02,
    warmup: bool = True,
) -> Comparison:
    """Time each variant in interleaved rounds until every ratio to baseline settles.

    variants: name -> a callable doing one unit of work. per_call: how many units one
    call does (its time is divided by it), e.g. a fast function run 100 times per call
    so that one sample is long enough to time. tolerance: relative change of a ratio's
    running median over the last three rounds below which it counts as settled.
    """
    if baseline not in variants:
        raise KeyError(f"baseline {baseline!r} is not a variant; variants: {sorted(variants)}")
    names = list(variants)
    units = {k: (per_call or {}).get(k, 1) for k in names}
    if warmup:
        for k in names:
            variants[k]()
    samples: dict[str, list[float]] = {k: [] for k in names}
    others = [k for k in names if k != baseline]
    history: dict[str, list[float]] = {k: [] for k in others}
    t0 = time.perf_counter()
    rounds = 0
    settled = False
    while rounds < max_rounds:
        order = names[rounds % len(names) :] + names[: rounds % len(names)]
        for k in order:
            start = time.perf_counter()
            variants[k]()
            samples[k].append((time.perf_counter() - start) / units[k])
        rounds += 1
        for k in others:
            ratios = [b / v for b, v in zip(samples[baseline], samples[k], strict=True)]
            history[k].append(statistics.median(ratios))
        if rounds >= min_rounds:
            settled = all(
                max(abs(h[-1] - h[-1 - j]) for j in (1, 2, 3)) <= tolerance * abs(h[-1])
                for h in history.values()
            )
            if settled or time.perf_counter() - t0 > time_cap_s:
                break
    timings = {k: Timing(k, tuple(v)) for k, v in samples.items()}
    ratio = {
        k: Ratio(
            k,
            baseline,
            tuple(b / v for b, v in zip(samples[baseline], samples[k], strict=True)),
            timings[baseline].min_s / timings[k].min_s,
        )
        for k in others
    }
    return Comparison(timings, ratio, rounds, settled, time.perf_counter() - t0)


def machine() -> dict[str, object]:
    """What the figures were measured on: cores usable, load average, Python, platform."""
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:
        cores = os.cpu_count() or 1
    load = os.getloadavg() if hasattr(os, "getloadavg") else (float("nan"),) * 3
    return {
        "cores": cores,
        "load_avg_1m": round(load[0], 2),
        "python": platform.python_version(),
        "platform": platform.platform(terse=True),
    }
