"""Read chosen rows of several MjData arrays with one numpy call per sample.

MjData keeps its fixed-size arrays (qpos, ctrl, xpos, geom_xmat, ...) in one buffer of
d.nbuffer bytes. A Gather views the span of that buffer covering the arrays it was given
and reads all chosen rows with a single np.take, which at a control tick costs about
what one small copy does instead of one per array. If the arrays do not lie in one
span (another MuJoCo layout), it reads them one by one; the values are the same.
"""

from __future__ import annotations

import ctypes
from collections.abc import Sequence

import mujoco
import numpy as np
from numpy.typing import NDArray

__all__ = ["Gather"]


class Gather:
    """Rows of MjData arrays, read together.

    fields: (name, attribute of MjData, row indices); every attribute must be a float64
    array of d (e.g. "xpos", "geom_xmat"). sample() returns one flat float64 row;
    split() cuts stacked rows (T, L) into each field's (T, rows, width) array.
    """

    def __init__(
        self, d: mujoco.MjData, fields: Sequence[tuple[str, str, NDArray[np.int64]]]
    ) -> None:
        self._d = d
        arrays = [np.asarray(getattr(d, attr)) for _, attr, _ in fields]
        for (name, attr, _), a in zip(fields, arrays, strict=True):
            if a.dtype != np.float64 or not a.flags["C_CONTIGUOUS"]:
                raise ValueError(f"field {name!r}: d.{attr} is not a contiguous float64 array")
        widths = [a.reshape(a.shape[0], -1).shape[1] for a in arrays]
        self._layout: list[tuple[str, int, int, int]] = []  # name, start, rows, width
        col = 0
        for (name, _, rows), w in zip(fields, widths, strict=True):
            self._layout.append((name, col, len(rows), w))
            col += len(rows) * w
        self.width = col
        base = min(a.ctypes.data for a in arrays)
        end = max(a.ctypes.data + a.nbytes for a in arrays)
        self._view: NDArray[np.float64] | None = None
        if end - base <= int(d.nbuffer) and all((a.ctypes.data - base) % 8 == 0 for a in arrays):
            buf = (ctypes.c_double * ((end - base) // 8)).from_address(base)
            self._view = np.ctypeslib.as_array(buf)
            self._index = np.concatenate(
                [
                    (
                        (a.ctypes.data - base) // 8 + np.asarray(rows)[:, None] * w + np.arange(w)
                    ).ravel()
                    for a, (_, _, rows), w in zip(arrays, fields, widths, strict=True)
                ]
            ).astype(np.intp)
        self._arrays = [
            (a.reshape(a.shape[0], -1), np.asarray(rows))
            for a, (_, _, rows) in zip(arrays, fields, strict=True)
        ]

    def sample(self) -> NDArray[np.float64]:
        """(L,) float64, the chosen rows of every field now."""
        if self._view is not None:
            return self._view[self._index]
        return np.concatenate([a[rows].ravel() for a, rows in self._arrays])

    def split(self, rows: NDArray[np.float64]) -> dict[str, NDArray[np.float64]]:
        """Each field's (T, rows, width) from stacked samples (T, L)."""
        t = rows.shape[0]
        return {
            name: rows[:, start : start + n * w].reshape(t, n, w)
            for name, start, n, w in self._layout
        }
