"""Capturing what one handler call prints, and only that (parent side).

contextlib.redirect_stdout swaps sys.stdout for the whole process: any other
thread's print during the call would land in the model's output. Here
sys.stdout becomes (once) a dispatcher that writes to the capture buffer of
the current thread when it has one and to the original stream otherwise.
"""

from __future__ import annotations

import sys
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any, TextIO

__all__ = ["capture_stdout"]


class _ThreadStdout:
    """A stdout that sends each thread's writes to that thread's target, if any."""

    def __init__(self, fallback: TextIO) -> None:
        self.fallback = fallback
        self.local = threading.local()

    def _target(self) -> Any:
        return getattr(self.local, "target", None) or self.fallback

    def write(self, text: str) -> int:
        written: int = self._target().write(text)
        return written

    def flush(self) -> None:
        self._target().flush()

    def __getattr__(self, name: str) -> Any:
        return getattr(self.fallback, name)


@contextmanager
def capture_stdout(into: Any) -> Iterator[None]:
    """Send this thread's prints to into (a writable text stream) inside the with-block."""
    current = sys.stdout
    if not isinstance(current, _ThreadStdout):
        current = _ThreadStdout(current)
        sys.stdout = current
    previous = getattr(current.local, "target", None)
    current.local.target = into
    try:
        yield
    finally:
        current.local.target = previous
