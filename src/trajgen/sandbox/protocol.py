"""Messages between the parent and a worker: length-prefixed JSON over pipes.

JSON and never pickle: the parent decodes what an untrusted worker sends, and
unpickling would run its code. Each frame is a 4-byte big-endian length and a
UTF-8 JSON object with an "op" key. NaN and infinities are allowed (a NaN pose
must reach the trajectory check to get its proper message).

parent -> worker: {"op": "run", "block": n, "code": str, "cpu_s": int}
                  {"op": "reply", "ok": true, "value": plain}
                  {"op": "reply", "ok": false, "type": str, "base": str, "message": str}
worker -> parent: {"op": "ready", "confinement": {...}}
                  {"op": "call", "name": str, "args": list, "kwargs": dict, "out": str}
                  {"op": "done", "out": str, "dropped": int, "error": str|null,
                   "error_type": str|null}
"""

from __future__ import annotations

import json
import os
import select
import struct
import time
from typing import Any

__all__ = [
    "HEADER",
    "FrameReader",
    "ProtocolError",
    "WorkerGoneError",
    "decode",
    "encode",
    "read_frame_blocking",
    "write_frame",
]

HEADER = struct.Struct(">I")


class ProtocolError(Exception):
    """The other side sent something that is not a valid frame."""


class WorkerGoneError(Exception):
    """The pipe closed: the other process exited or was killed."""


def encode(message: dict[str, Any]) -> bytes:
    body = json.dumps(message, separators=(",", ":"), allow_nan=True).encode("utf-8")
    return HEADER.pack(len(body)) + body


def decode(body: bytes) -> dict[str, Any]:
    try:
        message = json.loads(body.decode("utf-8"))
    except (ValueError, RecursionError) as exc:
        raise ProtocolError(f"undecodable message: {exc}") from None
    if not isinstance(message, dict) or not isinstance(message.get("op"), str):
        raise ProtocolError("a message must be a JSON object with an 'op' string")
    return message


def write_frame(fd: int, data: bytes, deadline: float | None = None) -> None:
    """Write all of data to fd; with a deadline, fd must be non-blocking."""
    view = memoryview(data)
    while view:
        if deadline is not None:
            left = deadline - time.monotonic()
            if left <= 0:
                raise TimeoutError("the other side stopped reading")
            poller = select.poll()
            poller.register(fd, select.POLLOUT)
            if not poller.poll(max(1, int(left * 1000))):
                continue
        try:
            n = os.write(fd, view)
        except BlockingIOError:
            continue
        except (BrokenPipeError, OSError) as exc:
            raise WorkerGoneError(str(exc)) from None
        view = view[n:]


class FrameReader:
    """Incremental reader of frames from a non-blocking fd, bounded in size."""

    def __init__(self, fd: int, max_bytes: int) -> None:
        self.fd = fd
        self.max_bytes = max_bytes
        self._buf = bytearray()
        self._poller = select.poll()
        self._poller.register(fd, select.POLLIN)

    def _frame_ready(self) -> dict[str, Any] | None:
        if len(self._buf) < HEADER.size:
            return None
        (length,) = HEADER.unpack_from(self._buf)
        if length > self.max_bytes:
            raise ProtocolError(
                f"message of {length} bytes is larger than the limit of {self.max_bytes}"
            )
        if len(self._buf) < HEADER.size + length:
            return None
        body = bytes(self._buf[HEADER.size : HEADER.size + length])
        del self._buf[: HEADER.size + length]
        return decode(body)

    def read(self, deadline: float) -> dict[str, Any] | None:
        """The next message, or None when the deadline passes first."""
        while True:
            message = self._frame_ready()
            if message is not None:
                return message
            left = deadline - time.monotonic()
            if left <= 0:
                return None
            if not self._poller.poll(max(1, int(left * 1000))):
                continue
            try:
                chunk = os.read(self.fd, 1 << 20)
            except BlockingIOError:
                continue
            except OSError as exc:
                raise WorkerGoneError(str(exc)) from None
            if not chunk:
                raise WorkerGoneError("end of file")
            self._buf += chunk


def read_frame_blocking(fd: int) -> dict[str, Any]:
    """Worker side: block until one whole frame has arrived on fd."""
    header = _read_exact(fd, HEADER.size)
    (length,) = HEADER.unpack(header)
    return decode(_read_exact(fd, length))


def _read_exact(fd: int, n: int) -> bytes:
    parts = bytearray()
    while len(parts) < n:
        chunk = os.read(fd, n - len(parts))
        if not chunk:
            raise WorkerGoneError("end of file")
        parts += chunk
    return bytes(parts)
