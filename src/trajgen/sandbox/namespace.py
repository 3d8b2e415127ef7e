"""The restricted namespace model code runs in (worker side).

Builtins are an allowlist (policy.SAFE_BUILTIN_NAMES, with `type` replaced by
its guarded stand-in) plus a restricted __import__ that hands out stand-in
module objects holding only the allowed, public names of each allowed module
(numpy's `ndarray` and functools' `cached_property` replaced by their guarded
stand-ins, guards.module_replacements); the real modules are
never reachable by name. `np`, `math` and `pi` are in scope without an import
(policy.PRELUDE). Output goes to a bounded buffer.
"""

from __future__ import annotations

import builtins
import importlib
import sys
import types
from collections.abc import Callable, Mapping
from typing import Any

from trajgen.sandbox.guards import guarded_names, module_replacements
from trajgen.sandbox.policy import (
    ALLOWED_MODULES,
    MODULE_DENIED_NAMES,
    MODULE_HINTS,
    MODULE_ONLY_NAMES,
    NUMPY_FFT_NAMES,
    NUMPY_LINALG_NAMES,
    NUMPY_NAMES,
    NUMPY_RANDOM_NAMES,
    PRELUDE,
    SAFE_BUILTIN_NAMES,
)

__all__ = ["BoundedOutput", "build_modules", "make_namespace"]

_NUMPY_ALLOW = {
    "numpy": NUMPY_NAMES,
    "numpy.linalg": NUMPY_LINALG_NAMES,
    "numpy.random": NUMPY_RANDOM_NAMES,
    "numpy.fft": NUMPY_FFT_NAMES,
}


class BoundedOutput:
    """A write-only text sink keeping at most limit characters per block."""

    def __init__(self, limit: int) -> None:
        self.limit = limit
        self._parts: list[str] = []
        self._kept = 0
        self.dropped = 0

    def write(self, text: object) -> int:
        # str.__str__ gives a plain copy: a str subclass's own __len__ or __getitem__ may lie
        s = str.__str__(text) if isinstance(text, str) else str.__str__(str(text))
        room = self.limit - self._kept
        if room <= 0:
            self.dropped += len(s)
        elif len(s) <= room:
            self._parts.append(s)
            self._kept += len(s)
        else:
            self._parts.append(s[:room])
            self._kept += room
            self.dropped += len(s) - room
        return len(s)

    def flush(self) -> None:
        return None

    def take(self) -> str:
        """The text written since the last take (the count toward limit stays)."""
        out = "".join(self._parts)
        self._parts.clear()
        return out

    def reset(self) -> None:
        self._parts.clear()
        self._kept = 0
        self.dropped = 0


def _why_missing(full_name: str) -> str:
    return MODULE_HINTS.get(
        full_name, "only computation is: no files, processes or interpreter internals"
    )


def _stand_in(name: str, module: types.ModuleType, children: Mapping[str, Any]) -> Any:
    stand_in = types.ModuleType(name)
    allow = _NUMPY_ALLOW.get(name)
    only = MODULE_ONLY_NAMES.get(name)
    denied = MODULE_DENIED_NAMES.get(name, frozenset())
    replacements = module_replacements().get(name, {})
    for attr in dir(module):
        if attr.startswith("_") or attr in denied:
            continue
        if allow is not None and attr not in allow:
            continue
        if only is not None and attr not in only:
            continue
        value = children.get(f"{name}.{attr}", getattr(module, attr))
        value = replacements.get(attr, value)
        if isinstance(value, types.ModuleType) and f"{name}.{attr}" not in children:
            continue
        setattr(stand_in, attr, value)
    public = sorted(a for a in vars(stand_in) if not a.startswith("_"))
    names = vars(stand_in)
    names["__all__"] = [a for a in public if not isinstance(names[a], types.ModuleType)]

    def missing(attr: str) -> Any:
        raise AttributeError(
            f"{name}.{attr} is not available in the sandbox ({_why_missing(f'{name}.{attr}')})"
        )

    names["__getattr__"] = missing
    # `from m import x` falls back to sys.modules[m.__name__ + ".x"] when m has no x,
    # which would hand out the real numpy.ma or numpy.random.bit_generator: a stand-in
    # has no __name__, so there is no name to fall back on
    del names["__name__"]
    return stand_in


def build_modules() -> dict[str, Any]:
    """Import every allowed module and build its stand-in (deepest first)."""
    stand_ins: dict[str, Any] = {}
    for name in _PRELOAD:
        importlib.import_module(name)
    for name in sorted(ALLOWED_MODULES, key=lambda n: -n.count(".")):
        module = importlib.import_module(name)
        stand_ins[name] = _stand_in(name, module, stand_ins)
    return stand_ins


# numpy's C code imports its own helpers through the calling frame's
# __builtins__.__import__ (e.g. numpy._core.arrayprint on the first str() of an
# array). Those already-loaded internals are let through to numpy; model code
# cannot name them (the static check admits only ALLOWED_MODULES in import
# statements and no __import__ or __builtins__), and a name in ALLOWED_MODULES
# (numpy.random in `from numpy.random import x`) always gives its stand-in.
_INTERNAL_PREFIXES = ("numpy.",)
# Loaded lazily by numpy functions model code may call; imported at start-up
# because the confined worker cannot read files afterwards.
_PRELOAD = ("numpy.ma", "numpy._core.arrayprint", "numpy._core._internal", "numpy._core._methods")


def _make_import(modules: Mapping[str, Any]) -> Callable[..., Any]:
    allowed = ", ".join(ALLOWED_MODULES)

    def restricted_import(
        name: str,
        globals: Mapping[str, Any] | None = None,
        locals: Mapping[str, Any] | None = None,
        fromlist: tuple[str, ...] | list[str] | None = (),
        level: int = 0,
    ) -> Any:
        if (
            level == 0
            and name not in modules  # an allowed module is always its stand-in
            and name in sys.modules
            and name.startswith(_INTERNAL_PREFIXES)
        ):
            return sys.modules[name] if fromlist else sys.modules[name.partition(".")[0]]
        if level != 0 or name not in modules:
            raise ImportError(
                f"import of '{name}' is not allowed in the sandbox; allowed modules: {allowed}"
            )
        if fromlist:
            stand_in = modules[name]
            for wanted in fromlist:
                if wanted != "*" and wanted not in vars(stand_in):
                    raise ImportError(
                        f"cannot import name '{str(wanted)[:60]}' from '{name}': it is not "
                        f"available in the sandbox ({_why_missing(f'{name}.{wanted}')})"
                    )
            return stand_in
        return modules[name.partition(".")[0]]

    return restricted_import


def make_namespace(
    modules: Mapping[str, Any], api: Mapping[str, Callable[..., Any]]
) -> dict[str, Any]:
    """A fresh globals dict: restricted builtins, the API proxies, nothing else."""
    safe: dict[str, Any] = {n: getattr(builtins, n) for n in SAFE_BUILTIN_NAMES}
    safe.update(guarded_names())
    safe["__import__"] = _make_import(modules)
    safe["__build_class__"] = builtins.__build_class__
    namespace: dict[str, Any] = {"__builtins__": safe, "__name__": "__main__", "__doc__": None}
    for name, (module, attr) in PRELUDE.items():
        namespace[name] = getattr(modules[module], attr) if attr else modules[module]
    namespace.update(api)
    return namespace
