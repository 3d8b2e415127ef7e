"""The GL renderer that drew this process's images, as its driver names it."""

from __future__ import annotations

from functools import cache

__all__ = ["gl_renderer", "note_gl_renderer"]


@cache
def _first_renderer() -> str | None:
    """GL_RENDERER of the context current when first called (e.g. "llvmpipe (LLVM 15.0.6,
    256 bits)"), None when the driver does not say."""
    try:
        from OpenGL import GL

        name = GL.glGetString(GL.GL_RENDERER)
    except Exception:  # no GL library or no current context: nothing to say
        return None
    return name.decode("utf-8", "replace") if isinstance(name, bytes) else None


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
