"""The simulator's background threads (rendering, video) leave signals to the main thread.

A process-directed SIGINT (Ctrl-C at a terminal) goes to any thread that does not block
it. Python runs handlers in the main thread only, and a main thread waiting in readline's
select() is woken only by a signal delivered to it; so threads that only compute block the
signals a user sends.
"""

from __future__ import annotations

import signal

__all__ = ["leave_signals_to_main"]

_USER_SIGNALS = {signal.SIGINT, signal.SIGTERM, signal.SIGHUP, signal.SIGQUIT}


def leave_signals_to_main() -> None:
    """Block SIGINT, SIGTERM, SIGHUP and SIGQUIT in the calling (non-main) thread."""
    signal.pthread_sigmask(signal.SIG_BLOCK, _USER_SIGNALS)
