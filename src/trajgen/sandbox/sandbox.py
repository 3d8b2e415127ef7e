"""Sandbox: the parent's handle on one episode's worker process."""

from __future__ import annotations

import contextlib
import importlib.util
import io
import json
import keyword
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from types import TracebackType
from typing import Any

from trajgen.sandbox.check import check_code
from trajgen.sandbox.plain import PlainDataError, summarize, to_plain
from trajgen.sandbox.policy import FORBIDDEN_NAMES
from trajgen.sandbox.protocol import (
    FrameReader,
    ProtocolError,
    WorkerGoneError,
    encode,
    write_frame,
)
from trajgen.sandbox.types import (
    BlockResult,
    CallRecord,
    Confinement,
    Reply,
    SandboxError,
    SandboxLimits,
)

__all__ = ["DEFAULT_SANDBOX_LIMITS", "Sandbox"]

DEFAULT_SANDBOX_LIMITS = SandboxLimits()

_BOOTSTRAP = (
    "import sys, json; sys.path[:0] = json.loads(sys.argv[1]); "
    "from trajgen.sandbox.worker import main; main(int(sys.argv[2]), int(sys.argv[3]))"
)
_WORKER_ENV = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
_BUILTIN_BASES = (
    ValueError,
    TypeError,
    KeyError,
    IndexError,
    LookupError,
    ZeroDivisionError,
    ArithmeticError,
    OverflowError,
    AttributeError,
    NotImplementedError,
    TimeoutError,
    AssertionError,
    RuntimeError,
)
_RESTART_NOTE = (
    "The Python worker was restarted: every variable, function and import from earlier "
    "blocks is gone, so define what you need again."
)


def worker_environment() -> dict[str, str]:
    """The complete environment a worker starts with (no inherited variables)."""
    return dict(_WORKER_ENV)


def _search_path() -> list[str]:
    paths: list[str] = []
    for name in ("trajgen", "numpy", "pyseccomp"):
        spec = importlib.util.find_spec(name)
        if spec is None or spec.origin is None:
            continue
        origin = Path(spec.origin)
        root = origin.parent.parent if origin.name == "__init__.py" else origin.parent
        if str(root) not in paths:
            paths.append(str(root))
    return paths


class _Worker:
    """One running worker process and its pipes."""

    def __init__(self, api_names: list[str], limits: SandboxLimits) -> None:
        to_child_r, self.to_child = os.pipe()
        self.from_child, from_child_w = os.pipe()
        self.tmpdir = tempfile.mkdtemp(prefix="trajgen-sandbox-")
        self.stderr = tempfile.TemporaryFile()  # noqa: SIM115 (closed in kill)
        self.started = time.perf_counter()
        try:
            self.proc = subprocess.Popen(
                [
                    sys.executable,
                    "-I",
                    "-S",
                    "-c",
                    _BOOTSTRAP,
                    json.dumps(_search_path()),
                    str(to_child_r),
                    str(from_child_w),
                ],
                env=worker_environment(),
                cwd=self.tmpdir,
                stdin=subprocess.DEVNULL,
                stdout=subprocess.DEVNULL,
                stderr=self.stderr,
                pass_fds=(to_child_r, from_child_w),
                start_new_session=True,
            )
        finally:
            os.close(to_child_r)
            os.close(from_child_w)
        os.set_blocking(self.to_child, False)
        os.set_blocking(self.from_child, False)
        self.reader = FrameReader(self.from_child, limits.max_message_bytes)
        self.confinement: Confinement | None = None
        self.ready_s: float | None = None
        settings = {
            "api": api_names,
            "max_call_items": limits.max_call_items,
            "max_output_chars": limits.max_output_chars,
            "memory_bytes": limits.memory_bytes,
            "cpu_total_s": limits.cpu_total_s,
        }
        self.send(settings | {"op": "settings"}, deadline=time.monotonic() + 5.0)

    def send(self, message: dict[str, Any], deadline: float) -> None:
        write_frame(self.to_child, encode(message), deadline)

    def wait_ready(self, limits: SandboxLimits) -> Confinement:
        if self.confinement is not None:
            return self.confinement
        try:
            message = self.reader.read(time.monotonic() + limits.startup_timeout_s)
        except (WorkerGoneError, ProtocolError) as exc:
            raise SandboxError(
                f"the sandbox worker failed to start ({exc}): {self._stderr()}"
            ) from None
        if message is None:
            raise SandboxError(
                f"the sandbox worker did not start within {limits.startup_timeout_s} s"
            )
        if message.get("op") != "ready":
            raise SandboxError(f"the sandbox worker sent {message.get('op')!r} before 'ready'")
        info = message.get("confinement") or {}
        self.confinement = Confinement(
            seccomp=bool(info.get("seccomp")),
            landlock_abi=int(info.get("landlock_abi") or 0),
            dropped_to_uid=info.get("dropped_to_uid"),
            memory_bytes=int(info.get("memory_bytes") or 0),
            notes=tuple(str(n) for n in info.get("notes") or ()),
        )
        self.ready_s = time.perf_counter() - self.started
        if limits.require_seccomp and not self.confinement.seccomp:
            raise SandboxError(
                f"the seccomp filter could not be loaded ({'; '.join(self.confinement.notes)}); "
                "install libseccomp2 (scripts/system-deps.sh) or pass "
                "SandboxLimits(require_seccomp=False) to run with the other layers only"
            )
        return self.confinement

    def _stderr(self) -> str:
        with contextlib.suppress(OSError, ValueError):
            self.stderr.seek(0)
            return self.stderr.read(4000).decode("utf-8", "replace").strip() or "(no output)"
        return "(no output)"

    def exit_status(self, wait_s: float = 2.0) -> int | None:
        try:
            return self.proc.wait(timeout=wait_s)
        except subprocess.TimeoutExpired:
            return None

    def kill(self) -> None:
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(self.proc.pid, signal.SIGKILL)
        with contextlib.suppress(ProcessLookupError):
            self.proc.kill()
        with contextlib.suppress(subprocess.TimeoutExpired):
            self.proc.wait(timeout=5.0)
        for fd in (self.to_child, self.from_child):
            with contextlib.suppress(OSError):
                os.close(fd)
        self.stderr.close()
        shutil.rmtree(self.tmpdir, ignore_errors=True)


class _Output:
    """The block's output as the model will see it, bounded."""

    def __init__(self, limit: int) -> None:
        self.limit = limit
        self.parts: list[str] = []
        self.kept = 0
        self.dropped = 0

    def add(self, text: str) -> None:
        room = self.limit - self.kept
        if len(text) <= room:
            self.parts.append(text)
            self.kept += len(text)
        else:
            self.parts.append(text[: max(room, 0)])
            self.kept += max(room, 0)
            self.dropped += len(text) - max(room, 0)

    def text(self, extra_dropped: int) -> tuple[str, bool]:
        dropped = self.dropped + extra_dropped
        out = "".join(self.parts)
        if dropped:
            if out and not out.endswith("\n"):
                out += "\n"
            out += (
                f"[output truncated: {dropped} more characters were printed; at most "
                f"{self.limit} are shown per block]\n"
            )
        return out, bool(dropped)


def _death_cause(status: int | None, limits: SandboxLimits) -> str:
    if status is None or status >= 0:
        return f"the worker process exited unexpectedly (status {status})"
    try:
        sig = signal.Signals(-status)
    except ValueError:
        return f"the worker process was killed by signal {-status}"
    causes = {
        signal.SIGXCPU: f"the block used more than {limits.cpu_s} s of CPU time",
        signal.SIGKILL: "the worker process was killed (out of memory or over its limits)",
        signal.SIGSYS: "the block made a system call the sandbox forbids",
        signal.SIGXFSZ: "the block tried to write a file",
    }
    return causes.get(sig, f"the worker process crashed ({sig.name})")


class Sandbox:
    """Runs a model's code blocks in one confined worker process per episode.

    api: the functions the model may call, by name; each becomes a proxy in
    the worker that sends (name, args, kwargs) back here, where the real
    handler runs. Handlers receive plain data (numpy arrays arrive as lists)
    and return plain data, optionally wrapped in Reply(value, text) to show
    text; anything they print to stdout is shown too (capture_handler_print).
    A handler's exception is re-raised in the model's code as an exception
    of the same class name (a subclass of its builtin base, e.g. ValueError
    for TrajectoryError) with the same message.

    Use as a context manager; the worker starts at once in the background.
    """

    def __init__(
        self,
        api: Mapping[str, Callable[..., Any]],
        limits: SandboxLimits = DEFAULT_SANDBOX_LIMITS,
        *,
        capture_handler_print: bool = True,
    ) -> None:
        for name, handler in api.items():
            if (
                not isinstance(name, str)
                or not name.isidentifier()
                or keyword.iskeyword(name)
                or name.startswith("_")
                or name in FORBIDDEN_NAMES
            ):
                raise ValueError(
                    f"API name {name!r} is not usable: names must be public identifiers "
                    "(letters, digits, underscores, not starting with '_') and not one of "
                    f"{sorted(FORBIDDEN_NAMES)}"
                )
            if not callable(handler):
                raise TypeError(f"API handler for {name!r} is not callable: {handler!r}")
        self._api = dict(api)
        self._limits = limits
        self._capture = capture_handler_print
        self._worker: _Worker | None = None
        self._blocks = 0
        self._closed = False
        self.restarts = 0

    # lifecycle -------------------------------------------------------------------------

    def start(self, wait: bool = False) -> None:
        """Start the worker if none is running; with wait, until it is ready."""
        if self._closed:
            raise SandboxError("this Sandbox is closed")
        if self._worker is None:
            self._worker = _Worker(list(self._api), self._limits)
        if wait:
            self._ready()

    def _ready(self) -> _Worker:
        self.start()
        assert self._worker is not None
        try:
            self._worker.wait_ready(self._limits)
        except SandboxError:
            self._discard_worker()
            raise
        return self._worker

    def _discard_worker(self) -> None:
        if self._worker is not None:
            self._worker.kill()
            self._worker = None

    def restart(self) -> None:
        """Kill the worker and start a fresh one (an empty namespace)."""
        self._discard_worker()
        self.restarts += 1
        self.start()

    def close(self) -> None:
        """Stop the worker and remove its directory; idempotent."""
        self._discard_worker()
        self._closed = True

    def __enter__(self) -> Sandbox:
        self.start()
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    def __del__(self) -> None:
        with contextlib.suppress(Exception):
            self.close()

    @property
    def confinement(self) -> Confinement:
        """What the current worker applied (starts it and waits if needed)."""
        confinement = self._ready().confinement
        assert confinement is not None
        return confinement

    @property
    def startup_s(self) -> float | None:
        """Seconds the current worker took from spawn to ready, once known."""
        return None if self._worker is None else self._worker.ready_s

    @property
    def worker_pid(self) -> int | None:
        return None if self._worker is None else self._worker.proc.pid

    # running blocks --------------------------------------------------------------------

    def run(self, code: str) -> BlockResult:
        """Run one block in the episode's namespace and report what happened."""
        t0 = time.perf_counter()
        self._blocks += 1
        block = self._blocks
        check = check_code(code, f"<block {block}>", self._limits.max_code_chars)
        if not check.allowed:
            error_type = "SyntaxError" if check.syntax_error is not None else "SandboxViolation"
            text = check.reason if check.syntax_error else f"SandboxViolation: {check.reason}"
            return BlockResult(block, "", text.rstrip("\n") + "\n", error_type, (), _since(t0))
        worker = self._ready()
        return self._run_in(worker, block, code, t0)

    def _run_in(self, worker: _Worker, block: int, code: str, t0: float) -> BlockResult:
        limits = self._limits
        output = _Output(limits.max_output_chars)
        calls: list[CallRecord] = []
        in_handlers = 0.0
        start = time.monotonic()

        def finish_dead(error_type: str, cause: str) -> BlockResult:
            self.restart()
            text, truncated = output.text(0)
            error = f"{error_type}: block {block}: {cause}. {_RESTART_NOTE}\n"
            return BlockResult(
                block, text, error, error_type, tuple(calls), _since(t0), True, truncated
            )

        try:
            worker.send(
                {"op": "run", "block": block, "code": code, "cpu_s": limits.cpu_s},
                deadline=time.monotonic() + 5.0,
            )
            while True:
                deadline = start + limits.timeout_s + in_handlers
                message = worker.reader.read(deadline)
                if message is None:
                    return finish_dead(
                        "TimeoutError",
                        f"stopped after running for {limits.timeout_s:g} s (the limit per "
                        "block; time inside API calls is not counted)",
                    )
                op = message.get("op")
                output.add(str(message.get("out") or ""))
                if op == "call":
                    h0 = time.monotonic()
                    reply = self._handle_call(message, output, calls)
                    in_handlers += time.monotonic() - h0
                    worker.send(reply, deadline=time.monotonic() + 5.0)
                elif op == "done":
                    text, truncated = output.text(int(message.get("dropped") or 0))
                    error = message.get("error")
                    error_type = message.get("error_type")
                    return BlockResult(
                        block,
                        text,
                        str(error) if error is not None else None,
                        str(error_type) if error_type is not None else None,
                        tuple(calls),
                        _since(t0),
                        False,
                        truncated,
                        {
                            "worker_s": float(message.get("worker_s") or 0.0),
                            "handlers_s": in_handlers,
                        },
                    )
                else:
                    raise ProtocolError(f"unexpected message {op!r}")
        except WorkerGoneError:
            status = worker.exit_status()
            return finish_dead("WorkerCrash", _death_cause(status, limits))
        except (ProtocolError, TimeoutError) as exc:
            return finish_dead("WorkerCrash", f"the worker broke the protocol ({exc})")
        except BaseException:
            self._discard_worker()
            raise

    def _handle_call(
        self, message: dict[str, Any], output: _Output, calls: list[CallRecord]
    ) -> dict[str, Any]:
        name = message.get("name")
        args = message.get("args")
        kwargs = message.get("kwargs")
        if (
            not isinstance(name, str)
            or name not in self._api
            or not isinstance(args, list)
            or not isinstance(kwargs, dict)
            or not all(isinstance(k, str) and k.isidentifier() for k in kwargs)
        ):
            raise ProtocolError(f"malformed call of {str(name)[:40]!r}")
        printed = io.StringIO()
        h0 = time.perf_counter()
        error: str | None = None
        reply: dict[str, Any]
        result = "None"
        try:
            redirect = contextlib.redirect_stdout(printed) if self._capture else _null()
            with redirect:
                value = self._api[name](*args, **kwargs)
            if isinstance(value, Reply):
                printed.write(value.text)
                value = value.value
            try:
                plain = to_plain(value, self._limits.max_call_items)
            except PlainDataError as exc:
                raise TypeError(
                    f"internal error: {name}() returned an unusable value ({exc})"
                ) from None
            result = summarize(plain)
            reply = {"op": "reply", "ok": True, "value": plain}
        except Exception as exc:
            base = next((b.__name__ for b in _BUILTIN_BASES if isinstance(exc, b)), "Exception")
            error = f"{type(exc).__name__}: {exc}"
            reply = {
                "op": "reply",
                "ok": False,
                "type": type(exc).__name__,
                "base": base,
                "message": str(exc),
            }
        text = printed.getvalue()
        if text:
            output.add(text if text.endswith("\n") else text + "\n")
        calls.append(
            CallRecord(name, tuple(args), dict(kwargs), result, error, time.perf_counter() - h0)
        )
        return reply


@contextlib.contextmanager
def _null() -> Any:
    yield


def _since(t0: float) -> float:
    return time.perf_counter() - t0
