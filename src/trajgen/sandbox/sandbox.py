"""Sandbox: the parent's handle on one episode's worker process."""

from __future__ import annotations

import contextlib
import importlib.util
import inspect
import io
import keyword
import os
import shutil
import signal
import subprocess
import sys
import sysconfig
import tempfile
import threading
import time
import weakref
from collections.abc import Callable, Mapping
from pathlib import Path
from types import TracebackType
from typing import Any

from trajgen.sandbox.budget import BlockLimitError, CallBudget, budget_scope
from trajgen.sandbox.capture import capture_stdout
from trajgen.sandbox.forking import ForkedProcess, StartSpec, fork_worker
from trajgen.sandbox.plain import PlainDataError, summarize, to_plain
from trajgen.sandbox.policy import FORBIDDEN_NAMES
from trajgen.sandbox.protocol import (
    FrameReader,
    ProtocolError,
    WorkerGoneError,
    check_call,
    check_done,
    encode,
    write_frame,
)
from trajgen.sandbox.screen import screen_code
from trajgen.sandbox.types import (
    BlockCall,
    BlockResult,
    Confinement,
    Reply,
    SandboxError,
    SandboxLimits,
)

__all__ = [
    "DEFAULT_SANDBOX_LIMITS",
    "Sandbox",
    "clean_stale_dirs",
    "discard_spare",
    "worker_environment",
]

DEFAULT_SANDBOX_LIMITS = SandboxLimits()

# argv carries no host path: the module search path arrives as the first frame
_BOOTSTRAP = (
    "import os, sys, json\n"
    "def rd(fd, n):\n"
    "    b = b''\n"
    "    while len(b) < n:\n"
    "        c = os.read(fd, n - len(b))\n"
    "        if not c:\n"
    "            os._exit(70)\n"
    "        b += c\n"
    "    return b\n"
    "r = int(sys.argv[1])\n"
    "sys.path[:0] = json.loads(rd(r, int.from_bytes(rd(r, 4), 'big')))['path']\n"
    "from trajgen.sandbox.worker import main\n"
    "main(r, int(sys.argv[2]), int(sys.argv[3]))\n"
)
WORKER_NAME = "trajgen-sandbox-worker"
"""The worker's argv[0] when the interpreter finds its library without its own path."""
LANDLOCK_SWITCH = "TRAJGEN_SANDBOX_LANDLOCK"
"""Environment variable of the parent: "off" starts workers without Landlock, so that
tests prove seccomp and the uid alone; "on" (or unset) applies it where the kernel has it."""
TEMPLATE_SWITCH = "TRAJGEN_SANDBOX_TEMPLATE"
"""Environment variable of the parent: "off" starts every worker cold (a fresh
interpreter each); "on" (or unset) forks them from the process's template, falling back
to a cold start when the template cannot fork."""
_FORK_TIMEOUT_S = 20.0  # s for the template to fork (its imports count the first time)
_TMP_PREFIX = "trajgen-sandbox-"
_STALE_AFTER_S = 60.0
_CPU_POLL_S = 0.25
_SEND_TIMEOUT_S = 5.0  # s of the worker's own time to take a frame (it only reads)
_MAX_ERROR_TEXT = 2000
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


def clean_stale_dirs(root: str | None = None, older_than_s: float = _STALE_AFTER_S) -> int:
    """Remove worker directories left by killed parents; returns how many were removed.

    A worker's directory lives from its creation until the worker is ready (or
    killed); the interpreter needs it only while it starts, so one older than
    older_than_s is left by a killed parent or belongs to a pre-started worker
    that no longer needs it.
    """
    base = Path(root or tempfile.gettempdir())
    removed = 0
    now = time.time()
    with contextlib.suppress(OSError):
        for path in base.glob(f"{_TMP_PREFIX}*"):
            with contextlib.suppress(OSError):
                if path.is_dir() and now - path.stat().st_mtime > older_than_s:
                    shutil.rmtree(path)
                    removed += 1
    return removed


def worker_environment() -> dict[str, str]:
    """The complete environment a worker starts with (no inherited variables)."""
    return dict(_WORKER_ENV)


def _worker_argv0() -> str:
    """WORKER_NAME when the interpreter finds its standard library from its build prefix
    (it then needs no path in argv), else its own path."""
    if sysconfig.get_config_var("prefix") == sys.base_prefix:
        return WORKER_NAME
    return sys.executable


def _template_wanted() -> bool:
    value = os.environ.get(TEMPLATE_SWITCH, "on")
    if value not in ("on", "off"):
        raise SandboxError(f"{TEMPLATE_SWITCH} must be 'on' or 'off', got {value[:40]!r}")
    return value == "on"


def _template_spec() -> StartSpec:
    return StartSpec(
        (_worker_argv0(), "-I", "-S"), worker_environment(), tuple(_search_path()), _TMP_PREFIX
    )


def _landlock_wanted() -> bool:
    value = os.environ.get(LANDLOCK_SWITCH, "on")
    if value not in ("on", "off"):
        raise SandboxError(f"{LANDLOCK_SWITCH} must be 'on' or 'off', got {value[:40]!r}")
    return value == "on"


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
    """One running worker process and its pipes.

    The process starts at once: forked from the template (forking.py), its imports
    done, or cold (command given, TEMPLATE_SWITCH off, or no template forking), when it
    imports its modules itself; the pid, wait and kill come from a ForkedProcess or a
    subprocess.Popen. It applies its settings
    (the API's names, the limits) and its confinement only when configure() sends
    them, so it can be started before the Sandbox that will use it (see _spare).
    command: the program to start instead of the Python worker (see Sandbox).
    """

    def __init__(self, command: tuple[str, ...] | None = None) -> None:
        self.stderr = tempfile.TemporaryFile()  # noqa: SIM115 (closed in kill)
        self.started = time.perf_counter()
        self.owner_pid = os.getpid()
        self.owner_thread = threading.get_ident()
        self.tmpdir: str | None = None
        self.reader: FrameReader | None = None
        self.confinement: Confinement | None = None
        self.ready_s: float | None = None
        self.proc: subprocess.Popen[bytes] | ForkedProcess
        if command is None and _template_wanted() and self._fork():
            return
        self._start_cold(command)

    def _fork(self) -> bool:
        """Fork the worker from this process's template; False when there is none."""
        to_child_r, to_child = os.pipe()
        from_child, from_child_w = os.pipe()
        try:
            forked = fork_worker(
                (to_child_r, from_child_w, self.stderr.fileno()), _template_spec(), _FORK_TIMEOUT_S
            )
        finally:
            os.close(to_child_r)
            os.close(from_child_w)
        if forked is None:
            os.close(to_child)
            os.close(from_child)
            return False
        self.proc, self.to_child, self.from_child = forked, to_child, from_child
        os.set_blocking(self.to_child, False)
        os.set_blocking(self.from_child, False)
        return True

    def _start_cold(self, command: tuple[str, ...] | None) -> None:
        to_child_r, self.to_child = os.pipe()
        self.from_child, from_child_w = os.pipe()
        # an empty directory for the worker to start in, removed once it is ready (the
        # interpreter resolves its start-up paths against it, as argv[0] holds none)
        self.tmpdir = tempfile.mkdtemp(prefix=_TMP_PREFIX)
        try:
            argv = command or (_worker_argv0(), "-I", "-S", "-c", _BOOTSTRAP)
            self.proc = subprocess.Popen(
                [*argv, str(to_child_r), str(from_child_w), str(os.getpid())],
                executable=sys.executable if command is None else None,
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
        with contextlib.suppress(WorkerGoneError, TimeoutError):  # it then never gets ready
            self.send({"op": "path", "path": _search_path()})

    def configure(self, api_names: list[str], limits: SandboxLimits) -> None:
        """Send the settings; the worker confines itself and then reports ready."""
        self.reader = FrameReader(self.from_child, limits.max_message_bytes)
        settings = {
            "api": api_names,
            "max_call_items": limits.max_call_items,
            "max_output_chars": limits.max_output_chars,
            "memory_bytes": limits.memory_bytes,
            "cpu_total_s": limits.cpu_total_s,
            "landlock": _landlock_wanted(),
        }
        self.send(settings | {"op": "settings"})

    def waiting_s(self) -> float:
        """s the worker has waited for a busy CPU over its life (0 when unknown)."""
        return _runqueue_wait_s(f"/proc/{self.proc.pid}/schedstat")

    def after_s(self, timeout_s: float) -> Callable[[], float]:
        """A deadline timeout_s from now that moves on while the worker waits for a CPU."""
        start, waited = time.monotonic(), self.waiting_s()
        return lambda: start + timeout_s + max(self.waiting_s() - waited, 0.0)

    def send(self, message: dict[str, Any], timeout_s: float = _SEND_TIMEOUT_S) -> None:
        """Write a frame; the worker must take it within timeout_s of its own time."""
        write_frame(self.to_child, encode(message), self.after_s(timeout_s))

    def wait_ready(self, limits: SandboxLimits) -> Confinement:
        if self.confinement is not None:
            return self.confinement
        assert self.reader is not None, "configure() first"
        deadline = self.after_s(limits.startup_timeout_s)
        try:
            message = None
            while message is None and time.monotonic() < deadline():
                message = self.reader.read(min(deadline(), time.monotonic() + _CPU_POLL_S))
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
        if self.tmpdir is not None:
            shutil.rmtree(self.tmpdir, ignore_errors=True)
        self.confinement = _confinement(message.get("confinement"))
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

    def cpu_s(self) -> float | None:
        """CPU seconds the worker has used (user + system), None when unknown."""
        try:
            raw = Path(f"/proc/{self.proc.pid}/stat").read_bytes()
            fields = raw.rsplit(b")", 1)[1].split()
            return (int(fields[11]) + int(fields[12])) / _CLOCK_TICKS
        except (OSError, IndexError, ValueError):
            return None

    def exit_status(self, wait_s: float = 2.0) -> int | None:
        try:
            return self.proc.wait(timeout=wait_s)
        except subprocess.TimeoutExpired:
            return None

    def kill(self) -> None:
        if isinstance(self.proc, subprocess.Popen):  # a forked one's template kills its group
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
        if self.tmpdir is not None:
            shutil.rmtree(self.tmpdir, ignore_errors=True)


_CLOCK_TICKS = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100


class _SpareSlot:
    """This thread's pre-started worker (at most one); killed with the slot, i.e. when
    the thread ends or the interpreter exits."""

    def __init__(self) -> None:
        self.held: list[_Worker] = []
        weakref.finalize(self, _kill_all, self.held)


def _kill_all(workers: list[_Worker]) -> None:
    while workers:
        workers.pop().kill()


_spares = threading.local()


def _slot() -> _SpareSlot:
    slot: _SpareSlot | None = getattr(_spares, "slot", None)
    if slot is None:
        slot = _spares.slot = _SpareSlot()
    return slot


def _take_spare() -> _Worker | None:
    """The worker this thread pre-started, if it is still starting or waiting.

    A spare serves only the process and thread that started it: the parent-death
    signal follows the thread that spawned the worker, and a forked child does not
    own its parent's workers. Each spare is used once, by one Sandbox.
    """
    held = _slot().held
    while held:
        worker = held.pop()
        if (
            worker.owner_pid == os.getpid()
            and worker.owner_thread == threading.get_ident()
            and worker.proc.poll() is None
        ):
            return worker
        if worker.owner_pid == os.getpid():
            worker.kill()
    return None


def _keep_spare() -> None:
    """Start the next worker now, so that the next Sandbox of this thread finds it
    imported and waiting for its settings."""
    held = _slot().held
    if not held:
        with contextlib.suppress(SandboxError):  # a bad switch: the next start says so
            held.append(_Worker())


def discard_spare() -> None:
    """Kill this thread's pre-started worker, if any (the next Sandbox starts cold)."""
    _kill_all(_slot().held)


def _confinement(info: object) -> Confinement:
    """The ready frame's report, refused (SandboxError) when it is not what a worker sends."""
    if not isinstance(info, dict):
        raise SandboxError("the sandbox worker's ready frame has no confinement report")
    uid = info.get("dropped_to_uid")
    notes = info.get("notes")
    if (
        type(info.get("seccomp")) is not bool
        or type(info.get("landlock_abi")) is not int
        or type(info.get("memory_bytes")) is not int
        or not (uid is None or type(uid) is int)
        or not isinstance(notes, list)
        or len(notes) > 10
        or not all(isinstance(n, str) and len(n) < 2000 for n in notes)
    ):
        raise SandboxError(
            f"the sandbox worker's confinement report is malformed: {str(info)[:200]}"
        )
    return Confinement(
        seccomp=info["seccomp"],
        landlock_abi=info["landlock_abi"],
        dropped_to_uid=uid,
        memory_bytes=info["memory_bytes"],
        notes=tuple(notes),
    )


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
    if status is None:
        return (
            "the worker process closed its pipe to the sandbox without exiting, so it was "
            "replaced; this happens only when code reaches past the sandbox's Python layers"
        )
    if status >= 0:
        return (
            f"the worker process exited unexpectedly (status {status}); the code may not end "
            "the Python process, so let the block finish or raise an exception"
        )
    try:
        sig = signal.Signals(-status)
    except ValueError:
        return f"the worker process was killed by signal {-status}"
    memory_mb = limits.memory_bytes >> 20
    causes = {
        signal.SIGXCPU: f"the block used more than {limits.cpu_s} s of CPU time; compute less "
        "per block (vectorise with numpy, fewer points)",
        signal.SIGKILL: f"the worker process was killed: it went over its limits ({memory_mb} MB "
        f"of memory, {limits.cpu_total_s} s of CPU over the episode); use smaller arrays",
        signal.SIGSYS: "the block made a system call the sandbox forbids; files, processes, the "
        "network and signals are not available: compute with the allowed modules and act "
        "through the API functions only",
        signal.SIGXFSZ: "the block tried to write a file; files are not available, print "
        "results instead",
        signal.SIGSEGV: "the worker process crashed with a memory fault (SIGSEGV), which happens "
        "when a library is handed memory it does not own (raw buffers, strides, resized "
        "arrays); build arrays with np.array, np.zeros or np.linspace and use plain indexing",
        signal.SIGBUS: "the worker process crashed with a memory fault (SIGBUS); build arrays "
        "with np.array, np.zeros or np.linspace and use plain indexing",
        signal.SIGABRT: "the worker process aborted inside a library (SIGABRT); simplify the "
        "computation that ran last",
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
    for TrajectoryError) with the same message. Arguments are bound against
    the handler's signature first, so a wrong call is a TypeError in the
    model's terms (no self, no host class). While a handler runs,
    budget.current_budget() says which block it serves. No wall-clock limit
    counts the time inside handlers: a handler's work is bounded by its own
    budget (a simulator's poses and simulated seconds).

    Use as a context manager; start() launches the worker in the background (forked from
    the process's template, or cold; or takes the one this thread pre-started). Unless
    prestart is False, close() pre-starts the next one for the thread's next Sandbox:
    while a Sandbox runs, its thread holds its one worker and no spare, so episodes in
    flight cost one worker process each.

    worker_command: a program to start instead of the Python worker, with the same
    pipes (its argv ends with the fd it reads, the fd it writes and the parent's pid;
    the first frame it reads is the module search path, the second the settings).
    Tests stand a native-code program in for a worker whose code has escaped every
    Python layer; such a Sandbox neither takes nor keeps pre-started workers.
    """

    def __init__(
        self,
        api: Mapping[str, Callable[..., Any]],
        limits: SandboxLimits = DEFAULT_SANDBOX_LIMITS,
        *,
        capture_handler_print: bool = True,
        prestart: bool = True,
        worker_command: tuple[str, ...] | None = None,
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
        self._signatures = {name: _signature(h) for name, h in api.items()}
        self._limits = limits
        self._capture = capture_handler_print
        self._command = worker_command
        self._prestart = prestart and worker_command is None
        self._worker: _Worker | None = None
        self._blocks = 0
        self._ran = False  # a worker was started (close() then pre-starts the next)
        self._closed = False
        self.restarts = 0

    # lifecycle -------------------------------------------------------------------------

    def start(self, wait: bool = False) -> None:
        """Start the worker if none is running; with wait, until it is ready."""
        if self._closed:
            raise SandboxError("this Sandbox is closed")
        if self._worker is None:
            if self.restarts == 0:
                clean_stale_dirs()
            _template_wanted()  # refuses a bad switch even when a spare is waiting
            spare = _take_spare() if self._command is None else None
            worker = spare or _Worker(self._command)
            try:
                worker.configure(list(self._api), self._limits)
            except BaseException:
                worker.kill()
                raise
            self._worker = worker
            self._ran = True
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
        """Stop the worker and remove its directory; idempotent. Pre-starts the thread's
        next worker (unless prestart is False) the first time."""
        self._discard_worker()
        if self._prestart and self._ran and not self._closed:
            _keep_spare()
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
        # not close(): a collected Sandbox pre-starts nothing for whichever thread runs this
        with contextlib.suppress(Exception):
            self._discard_worker()
            self._closed = True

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
    def limits(self) -> SandboxLimits:
        return self._limits

    @property
    def worker_pid(self) -> int | None:
        return None if self._worker is None else self._worker.proc.pid

    # running blocks --------------------------------------------------------------------

    def run(self, code: str) -> BlockResult:
        """Run one block in the episode's namespace and report what happened."""
        t0 = time.perf_counter()
        self._blocks += 1
        block = self._blocks
        check = screen_code(code, f"<block {block}>", self._limits.max_code_chars)
        if not check.allowed:
            error_type = "SyntaxError" if check.syntax_error is not None else "SandboxViolation"
            text = check.reason if check.syntax_error else f"SandboxViolation: {check.reason}"
            return BlockResult(block, "", text.rstrip("\n") + "\n", error_type, (), _since(t0))
        worker = self._ready()
        return self._run_in(worker, block, code, t0)

    def _run_in(self, worker: _Worker, block: int, code: str, t0: float) -> BlockResult:
        limits = self._limits
        state = _BlockState(id(self), block, limits)

        def finish_dead(error_type: str, cause: str) -> BlockResult:
            self.restart()
            text, truncated = state.output.text(0)
            error = f"{error_type}: block {block}: {cause}. {_RESTART_NOTE}\n"
            return BlockResult(
                block,
                text,
                error,
                error_type,
                tuple(state.calls),
                _since(t0),
                True,
                truncated,
                state.meta(),
            )

        reader = worker.reader
        assert reader is not None, "a ready worker has its reader"
        try:
            worker.send({"op": "run", "block": block, "code": code})
            cpu0 = worker.cpu_s()
            state.begin(worker.proc.pid)
            while True:
                now = time.monotonic()
                until = state.stop_at()
                message = reader.read(min(until, now + _CPU_POLL_S))
                if message is None:
                    cpu = worker.cpu_s()
                    if cpu is not None and cpu0 is not None and cpu - cpu0 > limits.cpu_s:
                        return finish_dead("WorkerCrash", _death_cause(-signal.SIGXCPU, limits))
                    if time.monotonic() >= state.stop_at():  # waits seen while polling
                        return finish_dead("TimeoutError", state.timeout_cause())
                    continue
                op = message.get("op")
                if op == "call":
                    serving, refused = state.call_started(), state.refused
                    check_call(message, block, self._api)
                    state.output.add(message.get("out", ""))
                    reply = self._handle_call(message, state)
                    worker.send(reply)
                    if state.refused == refused:  # a refused call is the code's own time
                        state.call_ended(serving)
                elif op == "done":
                    check_done(message, block)
                    state.output.add(message.get("out", ""))
                    text, truncated = state.output.text(message.get("dropped", 0))
                    error = message.get("error")
                    meta = state.meta() | {"worker_s": float(message.get("worker_s", 0.0))}
                    return BlockResult(
                        block,
                        text,
                        error,
                        message.get("error_type"),
                        tuple(state.calls),
                        _since(t0),
                        False,
                        truncated,
                        meta,
                    )
                else:
                    raise ProtocolError(f"unexpected message {str(op)[:40]!r}")
        except WorkerGoneError:
            status = worker.exit_status()
            return finish_dead("WorkerCrash", _death_cause(status, limits))
        except (ProtocolError, TimeoutError) as exc:
            return finish_dead(
                "WorkerCrash",
                f"the worker sent a frame the sandbox does not accept ({exc}), so it was "
                "replaced; this happens only when code reaches past the sandbox's Python layers",
            )
        except BaseException:
            self._discard_worker()
            raise

    def _handle_call(self, message: dict[str, Any], state: _BlockState) -> dict[str, Any]:
        name: str = message["name"]
        args: list[Any] = message["args"]
        kwargs: dict[str, Any] = message["kwargs"]
        refusal = state.refusal(name)
        if refusal is not None:
            return _error_reply(refusal)
        printed = io.StringIO()
        h0 = time.monotonic()
        error: str | None = None
        reply: dict[str, Any]
        result = "None"
        try:
            _bind(name, self._signatures[name], args, kwargs)
            capture = capture_stdout(printed) if self._capture else contextlib.nullcontext()
            with capture, budget_scope(state.budget):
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
            reply = _error_reply(exc)
            error = f"{reply['type']}: {reply['message']}"
        text = printed.getvalue()
        if text:
            state.output.add(text if text.endswith("\n") else text + "\n")
        state.record(name, args, kwargs, result, error, time.monotonic() - h0)
        return reply


def _runqueue_wait_s(path: str) -> float:
    """s the task has waited for a CPU while runnable (/proc/.../schedstat), 0 when unknown."""
    try:
        return int(Path(path).read_bytes().split()[1]) / 1e9
    except (OSError, IndexError, ValueError):
        return 0.0


class _BlockState:
    """One block's bookkeeping in the parent: its own time, calls, output.

    The block's own time is what the worker takes outside API calls: wall time
    from the run frame on, less the time serving its calls (from a call frame's
    arrival to the reply written), less the time the worker or this thread
    waited for a busy CPU (the longer of the two between two looks: while the
    worker computes, this thread's waits to poll overlap the worker's own and
    hold nothing up). So neither a slow simulator nor a loaded machine
    moves the limit; the simulator's work is bounded by its own budget (poses,
    simulated seconds) and the worker's CPU by SandboxLimits.cpu_s.
    """

    def __init__(self, owner: int, block: int, limits: SandboxLimits) -> None:
        self.limits = limits
        self.start = time.monotonic()
        self.budget = CallBudget(owner, block)
        self.output = _Output(limits.max_output_chars)
        self.calls: list[BlockCall] = []
        self.in_calls = 0.0
        self.refused = 0
        self.recorded_items = 0
        self._worker_stat = ""
        self._worker_wait0 = 0.0
        self._own_stat = f"/proc/{os.getpid()}/task/{threading.get_native_id()}/schedstat"
        self._own_wait0 = 0.0
        self._own_wait_in_calls = 0.0
        self._waits_seen = (0.0, 0.0)  # (worker, own) at the last look
        self._waited = 0.0

    def begin(self, worker_pid: int) -> None:
        """The run frame is sent: the block's time starts now."""
        self.start = time.monotonic()
        self._worker_stat = f"/proc/{worker_pid}/schedstat"
        self._worker_wait0 = _runqueue_wait_s(self._worker_stat)
        self._own_wait0 = _runqueue_wait_s(self._own_stat)
        self._waits_seen, self._waited = (0.0, 0.0), 0.0

    def call_started(self) -> tuple[float, float]:
        return time.monotonic(), _runqueue_wait_s(self._own_stat)

    def call_ended(self, started: tuple[float, float]) -> None:
        self.in_calls += time.monotonic() - started[0]
        self._own_wait_in_calls += _runqueue_wait_s(self._own_stat) - started[1]

    def waited_s(self) -> float:
        """s the block stood still outside its calls because a CPU was busy."""
        worker = _runqueue_wait_s(self._worker_stat) - self._worker_wait0
        own = _runqueue_wait_s(self._own_stat) - self._own_wait0 - self._own_wait_in_calls
        seen_worker, seen_own = self._waits_seen
        self._waited += max(worker - seen_worker, own - seen_own, 0.0)
        self._waits_seen = (max(worker, seen_worker), max(own, seen_own))
        return self._waited

    def stop_at(self) -> float:
        """monotonic s by which the worker must have answered (its own time used up)."""
        return self.start + self.limits.timeout_s + self.in_calls + self.waited_s()

    def timeout_cause(self) -> str:
        return (
            f"stopped after running for {self.limits.timeout_s:g} s (the limit per block for "
            "the code itself; time inside API calls is not counted)"
        )

    def refusal(self, name: str) -> Exception | None:
        """Why this call is refused without running its handler, or None."""
        if len(self.calls) >= self.limits.max_calls:
            self.refused += 1
            return BlockLimitError(
                f"{name}() was refused: this code block already made {self.limits.max_calls} "
                "API calls, the most one block may; pass many poses to one execute_trajectory "
                "call instead of calling in a loop"
            )
        return None

    def record(
        self, name: str, args: list[Any], kwargs: dict[str, Any], result: str,
        error: str | None, duration_s: float,
    ) -> None:  # fmt: skip
        size = _count_items(args) + _count_items(kwargs)
        if self.recorded_items + size > self.limits.max_record_items:
            args = [summarize(a) for a in args]
            kwargs = {k[:100]: summarize(v) for k, v in kwargs.items()}
            size = len(args) + len(kwargs)
        self.recorded_items += size
        self.calls.append(BlockCall(name, tuple(args), kwargs, result, error, duration_s))

    def meta(self) -> dict[str, float]:
        return {
            "handlers_s": self.in_calls,
            "waited_s": self.waited_s(),
            "refused_calls": float(self.refused),
        }


def _count_items(value: Any) -> int:
    if isinstance(value, list):
        return 1 + sum(_count_items(v) for v in value)
    if isinstance(value, dict):
        return 1 + sum(_count_items(v) for v in value.values())
    if isinstance(value, str):
        return 1 + len(value) // 16
    return 1


def _error_reply(exc: Exception) -> dict[str, Any]:
    base = next((b.__name__ for b in _BUILTIN_BASES if isinstance(exc, b)), "Exception")
    message = str(exc)
    if len(message) > _MAX_ERROR_TEXT:
        message = message[:_MAX_ERROR_TEXT] + " ..."
    return {
        "op": "reply", "ok": False, "type": type(exc).__name__, "base": base, "message": message,
    }  # fmt: skip


def _signature(handler: Callable[..., Any]) -> inspect.Signature | None:
    try:
        return inspect.signature(handler)
    except (TypeError, ValueError):
        return None


def _bind(
    name: str, signature: inspect.Signature | None, args: list[Any], kwargs: dict[str, Any]
) -> None:
    """Refuse arguments the handler does not take, in the model's terms (no self, no classes)."""
    if signature is None:
        return
    try:
        signature.bind(*args, **kwargs)
    except TypeError as exc:
        params = ", ".join(
            ("*" if p.kind is p.VAR_POSITIONAL else "**" if p.kind is p.VAR_KEYWORD else "")
            + p.name
            + ("=..." if p.default is not p.empty else "")
            for p in signature.parameters.values()
        )
        raise TypeError(f"{name}(): {exc} (call it as {name}({params}))") from None


def _since(t0: float) -> float:
    return time.perf_counter() - t0
