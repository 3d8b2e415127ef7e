"""The worker process: confine itself, then run blocks in one namespace.

Started by Sandbox as `python -I -S -c <bootstrap> <fd> <fd> <pid>` with an
empty environment in an empty temporary directory (argv and environment name
no host path: the module search path is the first frame on the pipe), or forked
from the template process (template.py), which did the imports and started the same
way; either way it talks to the parent only over two pipe file descriptors. Never
imported by the parent's code path.
"""

from __future__ import annotations

import linecache
import os
import signal
import sys
import time
import traceback
import types
from collections.abc import Callable
from typing import Any

from trajgen.sandbox import confine
from trajgen.sandbox.namespace import BoundedOutput, build_modules, make_namespace
from trajgen.sandbox.plain import PlainDataError, to_plain
from trajgen.sandbox.protocol import (
    WorkerGoneError,
    encode,
    read_frame_blocking,
    write_frame,
)

__all__ = ["confine_self", "main"]

_BASES: dict[str, type[Exception]] = {
    cls.__name__: cls
    for cls in (
        ValueError,
        TypeError,
        KeyError,
        IndexError,
        LookupError,
        RuntimeError,
        ArithmeticError,
        ZeroDivisionError,
        OverflowError,
        AttributeError,
        NotImplementedError,
        TimeoutError,
        AssertionError,
    )
}


class ApiError(Exception):
    """Base of the exceptions re-raised in model code for failed API calls."""


_PARENT_GONE_EXIT = 70


def _proxy_template(call: Callable[[str, tuple[Any, ...], dict[str, Any]], Any], name: str) -> Any:
    def proxy(*args: Any, **kwargs: Any) -> Any:
        return call(name, args, kwargs)

    return proxy


def make_proxy(call: Callable[[str, tuple[Any, ...], dict[str, Any]], Any], name: str) -> Any:
    """An API function for model code whose globals hold nothing (not this module's)."""
    inner = _proxy_template(call, name)
    proxy = types.FunctionType(inner.__code__, {"__builtins__": {}}, name, None, inner.__closure__)
    proxy.__qualname__ = name
    return proxy


class _Worker:
    def __init__(
        self, rfd: int, wfd: int, settings: dict[str, Any], modules: dict[str, Any]
    ) -> None:
        self.rfd = rfd
        self.wfd = wfd
        self.max_items = int(settings["max_call_items"])
        self.output = BoundedOutput(int(settings["max_output_chars"]))
        self.modules = modules
        api = {name: make_proxy(self._call, name) for name in settings["api"]}
        self.namespace = make_namespace(self.modules, api)
        self._error_classes: dict[tuple[str, str], type[Exception]] = {}
        self._in_call = False
        self._block = 0

    def send(self, message: dict[str, Any]) -> None:
        write_frame(self.wfd, encode(message))

    def _error_class(self, name: str, base: str) -> type[Exception]:
        key = (name, base)
        if key not in self._error_classes:
            safe_name = name if name.isidentifier() else "ApiError"
            bases: tuple[type, ...] = (ApiError, _BASES[base]) if base in _BASES else (ApiError,)
            self._error_classes[key] = type(safe_name, bases, {"__module__": "builtins"})
        return self._error_classes[key]

    def _call(self, name: str, args: tuple[Any, ...], kwargs: dict[str, Any]) -> Any:
        if self._in_call:
            raise RuntimeError(f"{name}() cannot be called while another API call runs")
        try:
            plain_args = to_plain(list(args), self.max_items)
            plain_kwargs = to_plain(kwargs, self.max_items)
        except PlainDataError as exc:
            raise TypeError(f"{name}(): {exc}") from None
        self._in_call = True
        try:
            self.send(
                {
                    "op": "call",
                    "block": self._block,
                    "name": name,
                    "args": plain_args,
                    "kwargs": plain_kwargs,
                    "out": self.output.take(),
                }
            )
            reply = read_frame_blocking(self.rfd)
        except WorkerGoneError:
            os._exit(_PARENT_GONE_EXIT)  # the parent is gone: nothing may run on
        finally:
            self._in_call = False
        if reply.get("ok"):
            return reply.get("value")
        cls = self._error_class(str(reply.get("type")), str(reply.get("base")))
        raise cls(str(reply.get("message")))

    def run(self, block: int, code: str) -> dict[str, Any]:
        filename = f"<block {block}>"
        linecache.cache[filename] = (len(code), None, code.splitlines(True), filename)
        self.output.reset()
        self._block = block
        sys.stdout = sys.stderr = self.output
        error = error_type = None
        try:
            exec(compile(code, filename, "exec"), self.namespace)
        except BaseException as exc:
            error_type = type(exc).__name__
            error = _format_error(exc)
        out = self.output.take()
        return {
            "op": "done",
            "block": block,
            "out": out,
            "dropped": self.output.dropped,
            "error": error,
            "error_type": error_type,
        }


def _format_error(exc: BaseException) -> str:
    try:
        frames = [
            f for f in traceback.extract_tb(exc.__traceback__) if f.filename.startswith("<block ")
        ]
        lines = ["Traceback (most recent call last):\n"] if frames else []
        lines += traceback.StackSummary.from_list(frames).format()
        lines += traceback.format_exception_only(type(exc), exc)
        text = "".join(lines)
    except BaseException:
        text = f"{type(exc).__name__}: (the error message could not be formatted)\n"
    return text if len(text) <= 8000 else text[:4000] + "\n...\n" + text[-4000:]


def confine_self(
    rfd: int, wfd: int, settings: dict[str, Any], parent_pid: int | None
) -> dict[str, Any]:
    """Apply every OS layer to this process (irreversible) and say what is in force.

    Call after every import that reads a file: nothing can be opened afterwards.
    settings["landlock"] False leaves Landlock out (the switch of the tests that
    prove the other layers alone). Returns the ready frame's confinement report.
    """
    notes: list[str] = []
    try:
        seccomp_lib = confine.load_seccomp_library()
    except Exception as exc:
        seccomp_lib = None
        notes.append(f"seccomp: {exc}")
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 2)
    os.close(devnull)
    uid = confine.drop_privileges()
    confine.drop_capabilities()
    if parent_pid is not None:  # after the uid change, which clears the parent-death signal
        confine.die_with_parent(parent_pid)
    memory = int(settings["memory_bytes"])
    confine.set_resource_limits(memory, int(settings["cpu_total_s"]))
    abi = 0
    if settings.get("landlock", True) is not True:
        notes.append("landlock: switched off by the parent")
    else:
        try:
            abi = confine.apply_landlock()
        except OSError as exc:
            notes.append(f"landlock: {exc}")
    seccomp = False
    if seccomp_lib is not None:
        try:
            confine.apply_seccomp(seccomp_lib, read_fds=(rfd,), write_fds=(wfd, 1, 2))
            seccomp = True
        except Exception as exc:
            notes.append(f"seccomp: {exc}")
    os.environ.clear()
    return {
        "seccomp": seccomp,
        "landlock_abi": abi,
        "dropped_to_uid": uid,
        "memory_bytes": memory,
        "notes": notes,
    }


def main(
    rfd: int, wfd: int, parent_pid: int | None = None, modules: dict[str, Any] | None = None
) -> None:
    """Worker entry point: import the allowed modules, then wait for the settings
    (the first frame after the search path), then confine.

    The imports do not depend on the settings, so a worker can be started before
    the parent knows what it will run (a pre-started spare); until its settings
    arrive it runs no code of anyone's and exits when the parent's pipe closes.
    parent_pid: the pid that started this worker; the worker dies with it
    (PR_SET_PDEATHSIG) and exits at once if it is already gone.
    modules: the stand-ins build_modules() made, when a worker forked from the template
    (template.py) starts here with its imports done (parent_pid is then the template's).
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if modules is None:
        modules = build_modules()
    try:
        settings = read_frame_blocking(rfd)
    except WorkerGoneError:
        os._exit(_PARENT_GONE_EXIT)
    worker = _Worker(rfd, wfd, settings, modules)
    worker.send({"op": "ready", "confinement": confine_self(rfd, wfd, settings, parent_pid)})
    while True:
        try:
            message = read_frame_blocking(rfd)
        except WorkerGoneError:
            os._exit(_PARENT_GONE_EXIT)
        if message["op"] != "run":
            return
        start = time.perf_counter()
        reply = worker.run(int(message["block"]), str(message["code"]))
        reply["worker_s"] = time.perf_counter() - start
        worker.send(reply)
