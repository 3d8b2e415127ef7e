"""Plain data: the only values that cross the worker/parent pipe.

None, bool, int, float, str, lists and dicts keyed by exact str of those. numpy arrays
and scalars become lists and Python numbers (a (N, 4) pose array arrives as a
list of N lists of 4 floats); tuples become lists. Anything else is refused
with a TypeError naming the type. Size and depth are bounded before anything
large is built, so a 10^7-pose array is refused without converting it.
Subclasses of str, int, float, list, tuple and dict are read through the base
type's own methods, so a __len__, __iter__ or __str__ that lies changes nothing.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from trajgen.errors import SandboxError

__all__ = ["PlainDataError", "summarize", "to_plain"]

_MAX_DEPTH = 32
_MAX_INT_BITS = 256


class PlainDataError(SandboxError, TypeError):
    """A value that cannot cross the pipe (wrong type, too big, too deep)."""


class _Budget:
    __slots__ = ("left", "limit")

    def __init__(self, limit: int) -> None:
        self.limit = limit
        self.left = limit

    def take(self, n: int) -> None:
        self.left -= n
        if self.left < 0:
            raise PlainDataError(
                f"too much data in one call: more than {self.limit} values "
                "(numbers, list items and string characters / 16)"
            )


def to_plain(value: object, max_items: int = 100_000) -> Any:
    """Convert value to plain data, or raise PlainDataError naming the problem."""
    return _convert(value, _Budget(max_items), 0)


def _convert(value: object, budget: _Budget, depth: int) -> Any:
    if depth > _MAX_DEPTH:
        raise PlainDataError(f"data nested more than {_MAX_DEPTH} levels deep")
    budget.take(1)
    if value is None or isinstance(value, bool | int | float | str):
        return _scalar(value, budget)
    if isinstance(value, np.ndarray | np.generic):
        return _numpy(value, budget, depth)
    if isinstance(value, list | tuple):
        return _sequence(value, budget, depth)
    if isinstance(value, dict):
        return _mapping(value, budget, depth)
    raise PlainDataError(
        f"values of type {type(value).__name__} cannot be passed; use numbers, strings, "
        "lists, dicts or numpy arrays"
    )


def _scalar(value: bool | int | float | str | None, budget: _Budget) -> Any:
    """None, a bool, or an exact int, float or str of value (a subclass's methods are
    never called)."""
    if value is None or isinstance(value, bool):
        return value
    if isinstance(value, int):
        bits = int.bit_length(value)
        if bits > _MAX_INT_BITS:
            raise PlainDataError(f"integer too large ({bits} bits)")
        return int.__int__(value)
    if isinstance(value, float):
        return float.__float__(value)
    budget.take(str.__len__(value) // 16)
    return str.__str__(value)


def _numpy(value: np.ndarray[Any, Any] | np.generic, budget: _Budget, depth: int) -> Any:
    if isinstance(value, np.ndarray):
        if value.dtype.kind not in "biuf":
            if value.dtype.kind == "O":
                return [_convert(v, budget, depth + 1) for v in value.tolist()]
            raise PlainDataError(f"numpy arrays of dtype {value.dtype} are not supported")
        budget.take(int(value.size))
        return value.tolist()
    if isinstance(value, np.bool_ | np.integer | np.floating):
        return value.item()
    raise PlainDataError(f"numpy values of type {type(value).__name__} are not supported")


def _sequence(value: list[Any] | tuple[Any, ...], budget: _Budget, depth: int) -> list[Any]:
    if isinstance(value, list):
        budget.take(list.__len__(value))
        items: list[Any] | tuple[Any, ...] = list.copy(value)
    else:
        budget.take(tuple.__len__(value))
        items = tuple.__getitem__(value, slice(None))
    return [_convert(v, budget, depth + 1) for v in items]


def _mapping(value: dict[Any, Any], budget: _Budget, depth: int) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in dict.items(value):
        if type(k) is not str:  # a subclass's __hash__/__eq__ could merge or forge keys
            raise PlainDataError(
                f"dict keys must be plain strings, got {type(k).__name__} {_short_repr(k)}"
            )
        budget.take(len(k) // 16)
        out[k] = _convert(v, budget, depth + 1)
    return out


def _short_repr(value: object, limit: int = 60) -> str:
    try:
        text = repr(value)
    except Exception:
        text = f"<{type(value).__name__}>"
    return text if len(text) <= limit else text[: limit - 3] + "..."


def summarize(value: Any, limit: int = 200) -> str:
    """A short human-readable description of plain data, for logs and records."""
    if isinstance(value, list) and len(value) > 8:
        inner = value[0]
        shape = f"list of {len(value)}"
        if isinstance(inner, list):
            shape += f" lists of {len(inner)}"
        return f"[{_short_repr(inner, 60)}, ...] ({shape})"
    if isinstance(value, float) and not math.isfinite(value):
        return repr(value)
    return _short_repr(value, limit)
