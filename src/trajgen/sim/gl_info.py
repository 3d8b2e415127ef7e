"""The GL renderer that drew this process's images, as its driver names it."""

from __future__ import annotations

import ctypes
import os
from functools import cache

__all__ = ["gl_renderer", "note_gl_renderer"]

_GL_RENDERER = 0x1F01
_LIBRARIES = {
    "egl": ("libOpenGL.so.0", "libGL.so.1"),
    "osmesa": ("libOSMesa.so.8", "libOSMesa.so.6", "libOSMesa.so"),
}
"""Where glGetString lives for each MUJOCO_GL backend (others: the system's libGL)."""


def _read() -> bytes | None:
    """glGetString(GL_RENDERER) of the current context through the GL library the
    backend uses (a call of well under a millisecond); None when there is none."""
    names = _LIBRARIES.get(os.environ.get("MUJOCO_GL", ""), ("libGL.so.1", "libOpenGL.so.0"))
    for name in names:
        try:
            get = ctypes.CDLL(name).glGetString
        except (OSError, AttributeError):
            continue
        get.restype = ctypes.c_char_p
        get.argtypes = [ctypes.c_uint]
        found = get(_GL_RENDERER)
        return found if isinstance(found, bytes) else None
    return None


@cache
def _first_renderer() -> str | None:
    """GL_RENDERER of the context current when first called (e.g. "llvmpipe (LLVM 15.0.6,
    256 bits)"), None when the driver does not say."""
    name = _read()
    return None if name is None else name.decode("utf-8", "replace")


def note_gl_renderer() -> None:
    """Read the renderer string of the current GL context, once per process (a context
    must be current: call it right after making the first one current)."""
    _first_renderer()


def gl_renderer() -> str | None:
    """The renderer string noted by note_gl_renderer; None when this process has not
    rendered (or the driver did not name its renderer)."""
    if not _first_renderer.cache_info().currsize:
        return None
    return _first_renderer()
