"""The host's handle on the template process, which forks sandbox workers.

One template per host process (template.py is its side), started the way a worker is
started cold, from a daemon thread that lives as long as the process (the template's
parent-death signal follows the thread that started it). That thread also reads the
template's messages: a fork's pid, a child's exit status. A host process forked from
this one (multiprocessing) never uses its parent's template: it starts its own.
A template that does not start, dies or stops answering is replaced on the next need,
and fork_worker returns None meanwhile (the caller then starts the worker cold). At
exit the host closes its end of the socket: the template kills and reaps its children
and exits, and the host reaps it, so their CPU time is accounted to the host
(RUSAGE_CHILDREN); until then template_cpu_s() says how much it is.
"""

from __future__ import annotations

import atexit
import contextlib
import json
import os
import queue
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import threading
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from trajgen.sandbox.protocol import EXITED, FAILED, FORK, FORKED, KILL, READY
from trajgen.sandbox.protocol import TEMPLATE_MESSAGE as MESSAGE

__all__ = [
    "ForkedProcess",
    "StartSpec",
    "fork_worker",
    "stop_template",
    "template_cpu_s",
    "template_pid",
]

# argv carries no host path: the module search path arrives as the first message
_BOOTSTRAP = (
    "import sys, json, socket\n"
    "s = socket.socket(fileno=int(sys.argv[1]))\n"
    "sys.path[:0] = json.loads(s.recv(1 << 20))['path']\n"
    "from trajgen.sandbox.template import main\n"
    "main(s, int(sys.argv[2]))\n"
)
_START_TIMEOUT_S = 10.0  # s for the keeper thread to spawn a template (not its imports)
_STOP_TIMEOUT_S = 5.0  # s for a closing template to reap its children and exit
_CLOCK_TICKS = os.sysconf("SC_CLK_TCK")


@dataclass(frozen=True)
class StartSpec:
    """How the template is started: as a cold worker is.

    argv: the interpreter's argv before `-c` (argv[0] names no host path where it can).
    env: its whole environment. search_path: the module search path, sent as the first
    message. tmp_prefix: the prefix of the empty directory it starts in.
    """

    argv: tuple[str, ...]
    env: Mapping[str, str]
    search_path: tuple[str, ...]
    tmp_prefix: str


class ForkedProcess:
    """A worker the template forked: the part of subprocess.Popen that a worker handle
    uses (pid, poll, wait, kill). Its exit status comes from the template, which reaps it;
    kill asks the template, which signals only a child it has not reaped (so never a
    reused pid) and its session's group."""

    def __init__(self, template: _Template, pid: int) -> None:
        self.pid = pid
        self.returncode: int | None = None
        self._template = template
        self._exited = threading.Event()

    def poll(self) -> int | None:
        return self.returncode

    def wait(self, timeout: float | None = None) -> int:
        if threading.get_ident() == self._template.reader:
            timeout = 0.0  # a collection on the thread that would deliver the status
        if not self._exited.wait(timeout) or self.returncode is None:
            raise subprocess.TimeoutExpired(f"forked worker {self.pid}", timeout or 0.0)
        return self.returncode

    def kill(self) -> None:
        if self.returncode is None:
            self._template.kill(self.pid)

    def exited(self, status: int) -> None:
        self.returncode = status
        self._exited.set()


class _Pending:
    def __init__(self) -> None:
        self.done = threading.Event()
        self.process: ForkedProcess | None = None


class _Template:
    """One template process, its socket and the children it reported."""

    def __init__(self, spec: StartSpec) -> None:
        ours, theirs = socket.socketpair(socket.AF_UNIX, socket.SOCK_SEQPACKET)
        self.tmpdir = tempfile.mkdtemp(prefix=spec.tmp_prefix)
        self.stderr = tempfile.TemporaryFile()  # noqa: SIM115 (closed when it is reaped)
        try:
            self.proc = subprocess.Popen(
                [*spec.argv, "-c", _BOOTSTRAP, str(theirs.fileno()), str(os.getpid())],
                executable=sys.executable,
                env=dict(spec.env),
                cwd=self.tmpdir,
                stdin=subprocess.DEVNULL,
                stdout=subprocess.DEVNULL,
                stderr=self.stderr,
                pass_fds=(theirs.fileno(),),
                start_new_session=True,
            )
        except BaseException:
            ours.close()
            self.stderr.close()
            shutil.rmtree(self.tmpdir, ignore_errors=True)
            raise
        finally:
            theirs.close()
        self.sock = ours
        self.owner_pid = os.getpid()
        self.alive = True
        self.ready = threading.Event()
        self._lock = threading.Lock()
        self._send_lock = threading.Lock()
        self._pending: dict[int, _Pending] = {}
        self._children: dict[int, ForkedProcess] = {}
        self._requests = 0
        self.reader: int | None = None  # the thread reading the socket, once it does
        with contextlib.suppress(OSError):
            self.sock.send(json.dumps({"path": list(spec.search_path)}).encode())

    def fork(self, fds: tuple[int, int, int], timeout_s: float) -> ForkedProcess | None:
        """A child on these descriptors (its pipe from the host, its pipe to the host, its
        stderr), or None when the template does not fork it within timeout_s."""
        with self._lock:
            if not self.alive:
                return None
            self._requests += 1
            request = self._requests
            pending = self._pending[request] = _Pending()
        try:
            with self._send_lock:
                socket.send_fds(self.sock, [MESSAGE.pack(FORK, request, 0)], list(fds))
            answered = pending.done.wait(timeout_s)
        except OSError:  # it is gone
            answered = False
        if not answered:
            self.stop()  # one that does not answer is replaced; its children die with it
        with self._lock:
            self._pending.pop(request, None)
        return pending.process if answered else None

    def kill(self, pid: int) -> None:
        with contextlib.suppress(OSError), self._send_lock:
            self.sock.send(MESSAGE.pack(KILL, pid, 0))

    def stop(self) -> None:
        """Stop using the template and kill it (its children die with it)."""
        self.alive = False
        with contextlib.suppress(OSError):
            self.sock.shutdown(socket.SHUT_RDWR)
        with contextlib.suppress(OSError):
            self.proc.kill()

    def close(self) -> None:
        """Ask the template to kill and reap its children and exit; reap it."""
        self.alive = False
        with contextlib.suppress(OSError):
            self.sock.shutdown(socket.SHUT_WR)
        try:
            self.proc.wait(timeout=_STOP_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()

    def forget(self) -> None:
        """In a forked host process: drop this process's copy of the parent's socket."""
        self.alive = False
        self.sock.close()

    def serve(self) -> None:
        """Read the template's messages until it is gone, then reap it (keeper thread)."""
        self.reader = threading.get_ident()
        try:
            while True:
                data = self.sock.recv(MESSAGE.size)
                if len(data) != MESSAGE.size:
                    break
                self._dispatch(*MESSAGE.unpack(data))
        except OSError:
            pass
        self.alive = False
        with self._lock:
            pending, children = list(self._pending.values()), list(self._children.values())
            self._children.clear()
        for slot in pending:
            slot.done.set()
        for child in children:  # killed by their parent-death signal with the template
            child.exited(-signal.SIGKILL)
        with contextlib.suppress(subprocess.TimeoutExpired):
            self.proc.wait(timeout=_STOP_TIMEOUT_S)
        if self.proc.returncode is None:
            self.proc.kill()
            self.proc.wait()
        self.sock.close()
        self.stderr.close()
        shutil.rmtree(self.tmpdir, ignore_errors=True)

    def _dispatch(self, kind: bytes, a: int, b: int) -> None:
        if kind == READY:
            self.ready.set()
            shutil.rmtree(self.tmpdir, ignore_errors=True)  # as a worker's, once it is ready
        elif kind in (FORKED, FAILED):
            with self._lock:
                pending = self._pending.get(a)
                child = ForkedProcess(self, b) if kind == FORKED else None
                if child is not None:
                    self._children[child.pid] = child
            if pending is None:
                if child is not None:  # its requester gave up waiting
                    child.kill()
                return
            pending.process = child
            pending.done.set()
        elif kind == EXITED:
            with self._lock:
                exited = self._children.pop(a, None)
            if exited is not None:
                exited.exited(b)

    def cpu_s(self) -> float:
        """CPU s of the template and of the children it reaped, 0 once it is reaped."""
        if self.proc.returncode is not None:
            return 0.0
        try:
            fields = Path(f"/proc/{self.proc.pid}/stat").read_bytes().rsplit(b")", 1)[1].split()
            return sum(int(f) for f in fields[11:15]) / _CLOCK_TICKS
        except (OSError, IndexError, ValueError):
            return 0.0


class _Keeper:
    """The daemon thread that starts the templates and reads their messages; it lives as
    long as the process, so a template's parent-death signal fires only when the process
    ends."""

    def __init__(self) -> None:
        self.owner_pid = os.getpid()
        self._requests: queue.SimpleQueue[tuple[StartSpec, queue.SimpleQueue[object]]]
        self._requests = queue.SimpleQueue()
        self._thread = threading.Thread(
            target=self._run, name="trajgen-sandbox-template", daemon=True
        )
        self._thread.start()

    def start(self, spec: StartSpec) -> _Template | None:
        answer: queue.SimpleQueue[object] = queue.SimpleQueue()
        self._requests.put((spec, answer))
        try:
            started = answer.get(timeout=_START_TIMEOUT_S)
        except queue.Empty:
            return None
        return started if isinstance(started, _Template) else None

    def _run(self) -> None:
        while True:
            spec, answer = self._requests.get()
            try:
                template = _Template(spec)
            except (OSError, subprocess.SubprocessError) as exc:
                answer.put(exc)
                continue
            answer.put(template)
            template.serve()


class _State:
    """This process's keeper thread and template (a forked process starts its own)."""

    def __init__(self) -> None:
        self.lock = threading.Lock()
        self.keeper: _Keeper | None = None
        self.template: _Template | None = None

    def current(self, spec: StartSpec) -> _Template | None:
        """This process's live template, started (or restarted) if needed."""
        with self.lock:
            pid = os.getpid()
            if self.template is not None and self.template.owner_pid != pid:
                self.template.forget()
                self.template = None
            if self.keeper is None or self.keeper.owner_pid != pid:
                self.keeper = _Keeper()
            if self.template is None or not self.template.alive:
                self.template = self.keeper.start(spec)
            return self.template

    def own(self) -> _Template | None:
        """The template, if this process started it."""
        with self.lock:
            template = self.template
        return template if template is not None and template.owner_pid == os.getpid() else None


_state = _State()


def fork_worker(
    fds: tuple[int, int, int], spec: StartSpec, timeout_s: float
) -> ForkedProcess | None:
    """A worker forked from this process's template on fds (its pipe from the host, its
    pipe to the host, its stderr), or None when no template forks it within timeout_s
    (the first one's imports count)."""
    template = _state.current(spec)
    return None if template is None else template.fork(fds, timeout_s)


def template_cpu_s() -> float:
    """CPU s (user + system) of this process's live template and of the workers it has
    reaped: what RUSAGE_CHILDREN does not count until the template is reaped."""
    template = _state.own()
    return 0.0 if template is None else template.cpu_s()


def template_pid() -> int | None:
    """The pid of this process's live template, if any."""
    template = _state.own()
    return None if template is None or not template.alive else template.proc.pid


def stop_template() -> None:
    """Close this process's template: it kills and reaps its workers and exits, and is
    reaped (the next worker starts a new one)."""
    template = _state.own()
    if template is not None:
        with _state.lock:
            _state.template = None
        template.close()


atexit.register(stop_template)
