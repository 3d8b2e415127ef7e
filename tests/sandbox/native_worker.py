"""A stand-in for a worker whose code has escaped every Python layer.

Started by Sandbox(worker_command=...) in the worker's place, it confines itself
exactly as the worker does (trajgen.sandbox.worker.confine_self) and then acts
through raw libc calls, as native code inside a confined worker could: the code
of each block names what it does (see BEHAVIOURS). "ok" answers as a worker
would, so a test can show that the episode goes on after the misbehaviour.
"""

from __future__ import annotations

import ctypes
import json
import os
import signal
import sys
import time
from collections.abc import Callable

READ, WRITE, PARENT = int(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3])
libc = ctypes.CDLL(None, use_errno=True)


def read_exact(n: int) -> bytes:
    data = b""
    while len(data) < n:
        chunk = os.read(READ, n - len(data))
        if not chunk:
            os._exit(70)
        data += chunk
    return data


def read_frame() -> dict[str, object]:
    message: dict[str, object] = json.loads(read_exact(int.from_bytes(read_exact(4), "big")))
    return message


def raw_write(data: bytes) -> int:
    """write(2) through libc until all is written or it fails; the errno or 0."""
    view = memoryview(data)
    while view:
        n = libc.write(WRITE, bytes(view[: 1 << 16]), len(view[: 1 << 16]))
        if n < 0:
            return ctypes.get_errno()
        view = view[n:]
    return 0


def frame(message: dict[str, object]) -> bytes:
    body = json.dumps(message).encode()
    return len(body).to_bytes(4, "big") + body


def done(block: int, out: str) -> None:
    raw_write(frame({"op": "done", "block": block, "out": out, "dropped": 0, "error": None,
                     "error_type": None, "worker_s": 0.0}))  # fmt: skip


def sleep_forever() -> None:
    while True:
        time.sleep(3600)


def close_pipes(block: int) -> None:
    libc.close(READ)
    libc.close(WRITE)
    sleep_forever()


def oversized_header(block: int) -> None:
    raw_write(b"\xff" * 4096)
    sleep_forever()


def garbage(block: int) -> None:
    raw_write(frame({"op": "done"})[:4] + os.urandom(len(frame({"op": "done"})) - 4))
    sleep_forever()


def flood(block: int) -> None:
    """One frame that claims 16 MB - 1 bytes and then never ends, as fast as it can write."""
    raw_write(((16 << 20) - 1).to_bytes(4, "big"))
    chunk = b"x" * (1 << 16)
    while raw_write(chunk) == 0:
        pass
    sleep_forever()


def flood_calls(block: int) -> None:
    """Valid calls without ever reading a reply, each carrying 10 kB of output."""
    call = frame({"op": "call", "block": block, "name": "ping", "args": [], "kwargs": {},
                  "out": "y" * 10_000})  # fmt: skip
    while raw_write(call) == 0:
        pass
    sleep_forever()


def forged_frame(block: int) -> None:
    raw_write(frame({"op": "ready", "confinement": {}}))
    sleep_forever()


def wrong_block(block: int) -> None:
    done(block + 7, "from another block\n")
    sleep_forever()


def die_mid_message(block: int) -> None:
    message = frame({"op": "done", "block": block, "out": "z" * 1000})
    raw_write(message[: len(message) // 2])
    libc._exit(0)


def crash(block: int) -> None:
    getattr(libc, "raise")(signal.SIGSEGV)


def silent(block: int) -> None:
    sleep_forever()


def signal_parent(block: int) -> None:
    """Every way native code has to signal the parent; each must fail (EPERM)."""
    results = {}

    def attempt(name: str, fn: Callable[[], int]) -> None:
        ctypes.set_errno(0)
        results[name] = "allowed" if fn() >= 0 else os.strerror(ctypes.get_errno())

    attempt("kill", lambda: libc.kill(PARENT, signal.SIGTERM))
    attempt("kill_group", lambda: libc.kill(0, signal.SIGTERM))
    attempt("kill_all", lambda: libc.kill(-1, signal.SIGKILL))
    attempt("tgkill", lambda: libc.syscall(234, PARENT, PARENT, signal.SIGKILL))
    attempt("setown", lambda: libc.fcntl(WRITE, 8, PARENT))  # F_SETOWN
    attempt("setsig", lambda: libc.fcntl(WRITE, 10, signal.SIGKILL))  # F_SETSIG
    attempt("o_async", lambda: libc.fcntl(WRITE, 4, 0o20000))  # F_SETFL, O_ASYNC
    attempt("fioasync", lambda: libc.ioctl(WRITE, 0x5452, ctypes.byref(ctypes.c_int(1))))
    done(block, "".join(f"{k}: {v}\n" for k, v in results.items()))


BEHAVIOURS: dict[str, Callable[[int], None]] = {
    f.__name__: f
    for f in (
        close_pipes,
        oversized_header,
        garbage,
        flood,
        flood_calls,
        forged_frame,
        wrong_block,
        die_mid_message,
        crash,
        silent,
        signal_parent,
    )
}


def main() -> None:
    sys.path[:0] = list(read_frame()["path"])  # type: ignore[call-overload]
    from trajgen.sandbox.worker import confine_self

    settings = read_frame()
    confinement = confine_self(READ, WRITE, settings, PARENT)
    raw_write(frame({"op": "ready", "confinement": confinement}))
    while True:
        message = read_frame()
        if message["op"] != "run":
            return
        block, code = int(message["block"]), str(message["code"]).strip()  # type: ignore[call-overload]
        if code == "ok":
            done(block, "ok\n")
        else:
            BEHAVIOURS[code](block)


if __name__ == "__main__":
    main()
