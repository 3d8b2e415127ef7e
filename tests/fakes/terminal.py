"""A program on a pseudo-terminal, driven as a person at a keyboard would (stdlib only).

    with Terminal([sys.executable, "-c", "..."]) as t:
        t.expect("trajgen> ")
        t.send_line("pick up the apple")
        t.send_interrupt()            # Ctrl-C: the terminal sends SIGINT to the program

The child runs in its own session with the pty as its controlling terminal, so
Ctrl-C reaches it (and its foreground process group) exactly as from a shell.
"""

from __future__ import annotations

import os
import pty
import re
import select
import signal
import time
from collections.abc import Mapping, Sequence

__all__ = ["Terminal", "TerminalTimeoutError"]

_ANSI = re.compile(r"\x1b\[[0-9;?]*[A-Za-z]|\x1b\][^\x07]*\x07|\r")


class TerminalTimeoutError(AssertionError):
    """The expected text did not appear in time; the message holds what did."""


class Terminal:
    """argv on a pty. text: everything it printed so far, ANSI codes and CRs removed."""

    def __init__(
        self, argv: Sequence[str], *, env: Mapping[str, str] | None = None, cols: int = 120
    ) -> None:
        self.argv = list(argv)
        self.env = dict(os.environ if env is None else env)
        self.env.setdefault("COLUMNS", str(cols))
        self.env.setdefault("TERM", "dumb")
        self.raw = ""
        self._seen = 0
        self.pid = 0
        self.fd = -1

    def start(self) -> Terminal:
        pid, fd = pty.fork()
        if pid == 0:  # the child: exec straight away
            try:
                os.execvpe(self.argv[0], self.argv, self.env)
            finally:
                os._exit(127)
        self.pid, self.fd = pid, fd
        return self

    @property
    def text(self) -> str:
        return _ANSI.sub("", self.raw)

    def _read(self, timeout: float) -> bool:
        ready, _, _ = select.select([self.fd], [], [], timeout)
        if not ready:
            return True
        try:
            data = os.read(self.fd, 65536)
        except OSError:  # the child closed the terminal
            return False
        if not data:
            return False
        self.raw += data.decode("utf-8", "replace")
        return True

    def expect(self, pattern: str, timeout: float = 60.0) -> str:
        """Wait for pattern (a regex) in the output after the last match; returns the
        output up to and including it."""
        rx = re.compile(pattern)
        deadline = time.monotonic() + timeout
        while True:
            text = self.text
            m = rx.search(text, self._seen)
            if m is not None:
                chunk = text[self._seen : m.end()]
                self._seen = m.end()
                return chunk
            left = deadline - time.monotonic()
            if left <= 0 or not self._read(min(left, 0.2)):
                if rx.search(self.text, self._seen) is not None:
                    continue
                raise TerminalTimeoutError(
                    f"{pattern!r} did not appear within {timeout} s; output since the last "
                    f"match:\n{self.text[self._seen :][-3000:]}"
                )

    def send_line(self, line: str) -> None:
        os.write(self.fd, line.encode() + b"\r")

    def send_interrupt(self) -> None:
        """Ctrl-C, typed at the terminal."""
        os.write(self.fd, b"\x03")

    def wait(self, timeout: float = 60.0) -> int:
        """Read until the child exits; its exit code (negative: killed by that signal)."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            done, status = os.waitpid(self.pid, os.WNOHANG)
            if done:
                while self._read(0.05):
                    pass
                self.pid = 0
                return os.waitstatus_to_exitcode(status)
            self._read(0.1)
        raise TerminalTimeoutError(
            f"the program did not exit within {timeout} s:\n{self.text[-3000:]}"
        )

    def close(self) -> None:
        if self.pid:
            try:
                os.kill(self.pid, signal.SIGKILL)
                os.waitpid(self.pid, 0)
            except (ProcessLookupError, ChildProcessError):
                pass
            self.pid = 0
        if self.fd >= 0:
            os.close(self.fd)
            self.fd = -1

    def __enter__(self) -> Terminal:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()
