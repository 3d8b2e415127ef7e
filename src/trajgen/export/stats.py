"""Feature statistics as LeRobot datasets carry them (meta/stats.json, and per episode
in meta/episodes): min, max, mean, std, count and the quantiles QUANTILES, per
dimension of a vector, per channel of an image (shape (3, 1, 1), pixels in [0, 1])."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["QUANTILES", "ImageStats", "Stats", "as_json", "merge_stats", "vector_stats"]

QUANTILES = (0.01, 0.10, 0.50, 0.90, 0.99)
"""The quantiles each feature's statistics hold (keys q01, q10, q50, q90, q99)."""
_PIXEL_STRIDE = 8  # image quantiles from every 8th pixel of each row and column

Stats = dict[str, NDArray[np.float64]]


def _key(q: float) -> str:
    return f"q{round(q * 100):02d}"


def vector_stats(values: NDArray[np.generic]) -> Stats:
    """Statistics of (N,) or (N, D) values over N frames (each dimension apart)."""
    a = np.asarray(values, dtype=np.float64)
    a = a.reshape(len(a), -1)
    out: Stats = {
        "min": a.min(axis=0),
        "max": a.max(axis=0),
        "mean": a.mean(axis=0),
        "std": a.std(axis=0),
        "count": np.array([len(a)], dtype=np.float64),
    }
    for q in QUANTILES:
        out[_key(q)] = np.quantile(a, q, axis=0)
    return out


class ImageStats:
    """Per-channel statistics of an episode's (H, W, 3) uint8 frames, added one by one:
    moments over every pixel, quantiles over a regular subsample of them."""

    def __init__(self) -> None:
        self._n = 0
        self._sum = np.zeros(3)
        self._sq = np.zeros(3)
        self._min = np.full(3, 255.0)
        self._max = np.zeros(3)
        self._samples: list[NDArray[np.uint8]] = []

    def add(self, image: NDArray[np.uint8]) -> None:
        px = image.reshape(-1, 3).astype(np.float64)
        self._n += len(px)
        self._sum += px.sum(axis=0)
        self._sq += (px * px).sum(axis=0)
        self._min = np.minimum(self._min, px.min(axis=0))
        self._max = np.maximum(self._max, px.max(axis=0))
        self._samples.append(image[::_PIXEL_STRIDE, ::_PIXEL_STRIDE].reshape(-1, 3).copy())

    def stats(self) -> Stats:
        """The statistics so far, pixels scaled to [0, 1], each of shape (3, 1, 1)."""
        mean = self._sum / self._n
        std = np.sqrt(np.maximum(self._sq / self._n - mean * mean, 0.0))
        picked = np.concatenate(self._samples).astype(np.float64)

        def shaped(v: NDArray[np.float64]) -> NDArray[np.float64]:
            return (v / 255.0).reshape(3, 1, 1)

        out: Stats = {
            "min": shaped(self._min),
            "max": shaped(self._max),
            "mean": shaped(mean),
            "std": shaped(std),
            "count": np.array([len(self._samples)], dtype=np.float64),
        }
        for q in QUANTILES:
            out[_key(q)] = shaped(np.quantile(picked, q, axis=0))
        return out


def merge_stats(parts: Sequence[Stats]) -> Stats:
    """The statistics of the union of parts (one per episode): extremes of extremes,
    count-weighted means, pooled standard deviation, count-weighted quantiles (an
    estimate, as LeRobot aggregates them)."""
    counts = np.array([p["count"][0] for p in parts])
    w = counts / counts.sum()

    def weighted(key: str) -> NDArray[np.float64]:
        return np.asarray(sum(wi * p[key] for wi, p in zip(w, parts, strict=True)))

    mean = weighted("mean")
    var = np.asarray(
        sum(wi * (p["std"] ** 2 + (p["mean"] - mean) ** 2) for wi, p in zip(w, parts, strict=True))
    )
    out: Stats = {
        "min": np.min([p["min"] for p in parts], axis=0),
        "max": np.max([p["max"] for p in parts], axis=0),
        "mean": mean,
        "std": np.sqrt(var),
        "count": np.array([counts.sum()]),
    }
    for q in QUANTILES:
        out[_key(q)] = weighted(_key(q))
    return out


def as_json(stats: dict[str, Stats]) -> dict[str, dict[str, Any]]:
    """Statistics per feature as JSON values (nested lists of floats; count as ints)."""
    return {
        feature: {
            k: (v.astype(np.int64).tolist() if k == "count" else v.tolist()) for k, v in s.items()
        }
        for feature, s in stats.items()
    }
