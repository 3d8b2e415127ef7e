"""Messages between the parent and a worker: length-prefixed JSON over pipes.

JSON and never pickle: the parent decodes what an untrusted worker sends, and
unpickling would run its code. Each frame is a 4-byte big-endian length and a
UTF-8 JSON object with an "op" key. NaN and infinities are allowed (a NaN pose
must reach the trajectory check to get its proper message).

parent -> worker: {"op": "run", "block": n, "code": str}
                  {"op": "reply", "ok": true, "value": plain}
                  {"op": "reply", "ok": false, "type": str, "base": str, "message": str}
worker -> parent: {"op": "ready", "confinement": {...}}
                  {"op": "call", "block": n, "name": str, "args": list, "kwargs": dict,
                   "out": str}
                  {"op": "done", "block": n, "out": str, "dropped": int, "error": str|null,
                   "error_type": str|null, "worker_s": float}

host <-> template (template.py, forking.py): one fixed-size TEMPLATE_MESSAGE per
socket message (a kind byte, two integers), the first from the host being the JSON
module search path; a FORK request carries the child's three descriptors (SCM_RIGHTS).
The template runs no model code, so the host trusts it as it trusts a worker's exit
status.

The parent never trusts a worker's frame: check_call and check_done refuse
(ProtocolError) any frame of the wrong block, with fields of the wrong type,
negative or absurd counts, or an error text longer than a worker ever writes.
"""

from __future__ import annotations

import json
import os
import select
import struct
import time
from collections.abc import Callable
from typing import Any

from trajgen.errors import SandboxError

TEMPLATE_MESSAGE = struct.Struct("=cqq")
"""Every message between the host and the template: a kind and two integers."""
FORK = b"F"  # host -> template: (request id, 0) with the three descriptors
KILL = b"K"  # host -> template: (pid, 0): SIGKILL that child and its session's group
READY = b"R"  # template -> host: (0, 0): imports done
FORKED = b"P"  # template -> host: (request id, pid)
FAILED = b"E"  # template -> host: (request id, errno): the fork failed
EXITED = b"X"  # template -> host: (pid, status as Popen.returncode gives it)

__all__ = [
    "EXITED",
    "FAILED",
    "FORK",
    "FORKED",
    "HEADER",
    "KILL",
    "MAX_ERROR_CHARS",
    "READY",
    "TEMPLATE_MESSAGE",
    "FrameReader",
    "ProtocolError",
    "WorkerGoneError",
    "check_call",
    "check_done",
    "decode",
    "encode",
    "read_frame_blocking",
    "write_frame",
]

HEADER = struct.Struct(">I")


class ProtocolError(SandboxError):
    """The other side sent something that is not a valid frame."""


class WorkerGoneError(SandboxError):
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


def write_frame(fd: int, data: bytes, deadline: float | Callable[[], float] | None = None) -> None:
    """Write all of data to fd; with a deadline (monotonic s, or a function giving it
    as it moves), fd must be non-blocking."""
    view = memoryview(data)
    while view:
        if deadline is not None:
            left = (deadline() if callable(deadline) else deadline) - time.monotonic()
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


MAX_ERROR_CHARS = 8_200
"""The longest error text a worker sends (it cuts its tracebacks to 8000 characters)."""
_MAX_TYPE_CHARS = 100
_MAX_DROPPED = 1 << 50


def _is_int(value: object) -> bool:
    return type(value) is int


def _is_number(value: object) -> bool:
    return type(value) in (int, float)


def check_call(message: dict[str, Any], block: int, api: Any) -> None:
    """Refuse a "call" frame that a correct worker cannot have sent for this block."""
    name = message.get("name")
    if message.get("block") != block or not _is_int(message.get("block")):
        raise ProtocolError(f"a call frame for block {message.get('block')!r} during block {block}")
    if not isinstance(name, str) or name not in api:
        raise ProtocolError(f"a call of unknown function {str(name)[:40]!r}")
    if not isinstance(message.get("args"), list) or not isinstance(message.get("kwargs"), dict):
        raise ProtocolError(f"a call of {name!r} whose args are not a list and a dict")
    if not isinstance(message.get("out", ""), str):
        raise ProtocolError("a call frame whose output is not text")


def check_done(message: dict[str, Any], block: int) -> None:
    """Refuse a "done" frame that a correct worker cannot have sent for this block."""
    if message.get("block") != block or not _is_int(message.get("block")):
        raise ProtocolError(f"a done frame for block {message.get('block')!r} during block {block}")
    if not isinstance(message.get("out", ""), str):
        raise ProtocolError("a done frame whose output is not text")
    dropped = message.get("dropped", 0)
    if not _is_int(dropped) or not 0 <= dropped <= _MAX_DROPPED:
        raise ProtocolError(f"a done frame with a dropped count of {str(dropped)[:40]}")
    error, error_type = message.get("error"), message.get("error_type")
    if (error is None) != (error_type is None):
        raise ProtocolError("a done frame with an error but no error type, or the reverse")
    if error is not None:
        if not isinstance(error, str) or len(error) > MAX_ERROR_CHARS:
            raise ProtocolError("a done frame whose error is not text of at most 8200 characters")
        if (
            not isinstance(error_type, str)
            or len(error_type) > _MAX_TYPE_CHARS
            or not error_type.isidentifier()
        ):
            raise ProtocolError(f"a done frame with error type {str(error_type)[:40]!r}")
    worker_s = message.get("worker_s", 0.0)
    if not _is_number(worker_s) or not 0.0 <= worker_s < 1e7:
        raise ProtocolError(f"a done frame with worker time {str(worker_s)[:40]}")
