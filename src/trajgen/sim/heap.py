"""Giving back to the system the memory a scene's compilation or a GL context freed.

Compiling a scene with the Panda frees about 65 MB when it ends (the spec holding the
robot's meshes, the compiler's temporaries); making a GL context frees a model copy and
what the driver used along the way. glibc's allocator keeps freed pages that are not at
the top of its heap, and allocations made in between (the compiled model, other
threads' work) keep them from being reused: a process building one world per episode
grew by them with every episode in flight. malloc_trim(0) returns those pages; the
price is the page faults of taking them again (about 20k per reference episode, 0.05-0.1 s
of system CPU), for about 40-50 MB less per episode in flight.
"""

from __future__ import annotations

import ctypes
import ctypes.util
from collections.abc import Callable
from functools import cache

__all__ = ["return_free_memory"]


@cache
def _malloc_trim() -> Callable[[int], int] | None:
    """glibc's malloc_trim, None where the C library has none (musl, macOS)."""
    name = ctypes.util.find_library("c")
    if name is None:
        return None
    try:
        trim = ctypes.CDLL(name).malloc_trim
    except (OSError, AttributeError):
        return None
    trim.argtypes = [ctypes.c_size_t]
    trim.restype = ctypes.c_int
    found: Callable[[int], int] = trim
    return found


def return_free_memory() -> None:
    """Hand the pages the C heap holds free back to the system (glibc; elsewhere a no-op).
    Takes about a millisecond; what is in use is untouched."""
    trim = _malloc_trim()
    if trim is not None:
        trim(0)
