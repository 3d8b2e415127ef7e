"""Stand-ins for the names that reach past the static check at run time (worker side).

`type(name, bases, namespace)` (and any metaclass reached through `type(cls)`)
creates classes whose namespace keys are strings built at run time, so a
model could define hooks the static check never sees, e.g. an
`__array_interface__` that points numpy at any address. `np.ndarray(shape,
dtype, buffer, offset, strides)` builds an array over raw memory without
bounds checks (a negative offset reads the heap). The model gets:

- `type`: one argument gives the object's class as usual (`type(e).__name__`
  works), except that the class of a class (a metaclass) comes back as this
  stand-in and numpy's array class as the ndarray stand-in; three arguments
  create a class only when every double-underscore key of the namespace is a
  method the static check would let the model define.
- `np.ndarray`: `isinstance(x, np.ndarray)` and `np.ndarray(shape, dtype)` work;
  `buffer=`, `offset=`, `strides=`, subclassing and the class's attributes are
  refused with a message naming what to use instead.
- `functools.cached_property`: caches under its attribute name as usual; a
  double-underscore or non-`str` name (its `attrname` is writable at run time,
  and it writes the instance's `__dict__` directly) is refused.

One rule behind all three: no code path lets model code set an attribute or a
class namespace key that is a dunder, and every such name is an exact `str`
(`type(name) is str`: a subclass's `__hash__` and `__eq__` could make a plain
name match a dunder in a dictionary lookup).
"""

from __future__ import annotations

import builtins
import functools
from collections.abc import Mapping
from typing import Any

import numpy as np

from trajgen.sandbox.policy import ALLOWED_DUNDER_DEFS

__all__ = [
    "SafeCachedProperty",
    "SafeNdarray",
    "SafeType",
    "class_namespace_problem",
    "module_replacements",
]

_real_type = builtins.type
_CLASS_KEYS = frozenset({"__module__", "__qualname__", "__doc__"})


def class_namespace_problem(namespace: object) -> str | None:
    """Why a class namespace built at run time is refused, or None when it is fine."""
    if not isinstance(namespace, dict):
        return None  # type() itself rejects it with its own message
    for key in dict.keys(namespace):
        if _real_type(key) is not str:
            return (
                "type(): class attribute names must be plain strings (not a str subclass), "
                f"got {_real_type(key).__name__}"
            )
        name = key
        if name.startswith("__") and name not in ALLOWED_DUNDER_DEFS and name not in _CLASS_KEYS:
            return (
                f"type(): a class attribute named {name[:40]!r} is not allowed in the sandbox; "
                "define classes with a class statement"
            )
    return None


class _SafeTypeMeta(_real_type):
    def __instancecheck__(self, obj: object) -> bool:
        return isinstance(obj, _real_type)

    def __subclasscheck__(self, sub: Any) -> bool:
        return issubclass(sub, _real_type)

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        if len(args) == 1 and not kwargs:
            found = _real_type(args[0])
            if found is np.ndarray:
                return SafeNdarray
            if issubclass(found, _real_type):
                return SafeType
            return found
        if len(args) == 3:
            problem = class_namespace_problem(args[2])
            if problem is not None:
                raise TypeError(problem)
            for base in args[1] if isinstance(args[1], tuple) else ():
                if isinstance(base, _real_type) and issubclass(base, _real_type):
                    raise TypeError("type(): metaclasses cannot be defined in the sandbox")
        return _real_type(*args, **kwargs)


class SafeType(_real_type, metaclass=_SafeTypeMeta):
    """The sandbox's `type` (see the module docstring)."""


SafeType.__name__ = SafeType.__qualname__ = "type"

_NDARRAY_HINT = (
    "build arrays with np.array, np.zeros, np.empty, np.linspace or np.arange and use slicing"
)


class _SafeNdarrayMeta(_real_type):
    def __new__(mcs, name: str, bases: tuple[type, ...], namespace: dict[str, Any]) -> Any:
        if any(isinstance(b, _SafeNdarrayMeta) for b in bases):
            raise TypeError(
                f"subclassing np.ndarray is not supported in the sandbox; {_NDARRAY_HINT}"
            )
        return super().__new__(mcs, name, bases, namespace)

    def __instancecheck__(self, obj: object) -> bool:
        return isinstance(obj, np.ndarray)

    def __subclasscheck__(self, sub: Any) -> bool:
        return sub is self or (isinstance(sub, _real_type) and issubclass(sub, np.ndarray))

    def __call__(
        self,
        shape: Any,
        dtype: Any = float,
        buffer: Any = None,
        offset: Any = 0,
        strides: Any = None,
        order: Any = None,
    ) -> Any:
        if buffer is not None or strides is not None or (offset is not None and offset != 0):
            raise TypeError(
                "np.ndarray(..., buffer=, offset=, strides=) is not available in the sandbox "
                f"(it can reach memory outside the array); {_NDARRAY_HINT}"
            )
        return np.ndarray(shape, dtype, order=order or "C")

    def __getattr__(self, name: str) -> Any:
        raise AttributeError(
            f"np.ndarray.{name} is not available in the sandbox; np.ndarray serves isinstance "
            f"checks and np.ndarray(shape, dtype); call methods on arrays instead"
        )


class SafeNdarray(metaclass=_SafeNdarrayMeta):
    """The sandbox's `np.ndarray` (see the module docstring)."""


SafeNdarray.__name__ = SafeNdarray.__qualname__ = "ndarray"
SafeNdarray.__module__ = "numpy"


def _cache_name_problem(name: object) -> str | None:
    if name is None:
        return None
    if _real_type(name) is not str:
        return f"its name must be a plain string, got {_real_type(name).__name__}"
    if name.startswith("__"):
        return f"an attribute named {name[:40]!r} is not allowed in the sandbox"
    return None


class SafeCachedProperty(functools.cached_property):  # type: ignore[type-arg]
    """The sandbox's `functools.cached_property` (see the module docstring)."""

    def __setattr__(self, key: str, value: Any) -> None:
        if key == "attrname":
            problem = _cache_name_problem(value)
            if problem is not None:
                raise ValueError(f"functools.cached_property: {problem}; use a plain name")
        object.__setattr__(self, key, value)

    def __get__(self, instance: Any, owner: type | None = None) -> Any:
        problem = _cache_name_problem(self.attrname)
        if problem is not None:  # set past __setattr__ (e.g. copied from another object)
            raise ValueError(f"functools.cached_property: {problem}; use a plain name")
        return super().__get__(instance, owner)


SafeCachedProperty.__name__ = SafeCachedProperty.__qualname__ = "cached_property"
SafeCachedProperty.__module__ = "functools"


def guarded_names() -> Mapping[str, Any]:
    """Builtins replaced by their stand-ins."""
    return {"type": SafeType}


def module_replacements() -> Mapping[str, Mapping[str, Any]]:
    """Names of allowed modules replaced by their stand-ins: module -> name -> stand-in."""
    return {"numpy": {"ndarray": SafeNdarray}, "functools": {"cached_property": SafeCachedProperty}}
