"""The template process: import the worker's modules once, then fork workers on request.

Started by Sandbox (forking.py) as `python -I -S -c <bootstrap> <fd> <pid>`, the way a
worker is started cold (empty environment, empty temporary directory, its own
session, no host path in argv or environment; the module search path is the first
message on its socket). It imports numpy and the worker's modules, then only waits on
its one socket for requests; it never runs model code, never confines itself and holds
nothing secret. It is single-threaded, so fork is safe.

Each request carries three descriptors: the worker's pipe from the host, its pipe to
the host and its stderr file. The child closes the socket and every other descriptor,
starts its own session, dies with the template (PR_SET_PDEATHSIG) and then runs
worker.main exactly as a worker started cold does after its imports (it confines itself
on its settings). The template dies with the host, reaps its children (a pidfd per
child) and reports each one's pid at fork and its exit status at exit. On end-of-file
from the host it kills and reaps every child and exits, so that their CPU time is
accounted to the host when it reaps the template. Never imported by the host's code path.
"""

from __future__ import annotations

import contextlib
import gc
import os
import select
import signal
import socket
import sys
import traceback
from typing import Any

from trajgen.sandbox import confine, worker
from trajgen.sandbox.namespace import build_modules
from trajgen.sandbox.protocol import EXITED, FAILED, FORK, FORKED, KILL, READY
from trajgen.sandbox.protocol import TEMPLATE_MESSAGE as MESSAGE

__all__ = ["main"]

_FDS_PER_FORK = 3
_CHILD_ERROR_EXIT = 1


def _send(sock: socket.socket, kind: bytes, a: int, b: int) -> None:
    sock.sendall(MESSAGE.pack(kind, a, b))


def _kill(pid: int) -> None:
    """SIGKILL a live (unreaped) child and, once it leads its own group, the group."""
    with contextlib.suppress(OSError):
        if os.getpgid(pid) == pid:
            os.killpg(pid, signal.SIGKILL)
    with contextlib.suppress(OSError):
        os.kill(pid, signal.SIGKILL)


def _child(sock: socket.socket, fds: list[int], modules: dict[str, Any]) -> None:
    """The forked worker: never returns."""
    code = _CHILD_ERROR_EXIT
    try:
        template_pid = os.getppid()
        sock.close()
        rfd, wfd, errfd = fds
        os.dup2(errfd, 2)
        os.close(errfd)
        low, high = sorted((rfd, wfd))
        top = os.sysconf("SC_OPEN_MAX")
        os.closerange(3, low)
        os.closerange(low + 1, high)
        os.closerange(high + 1, max(top, high + 1))
        os.setsid()
        confine.die_with_parent(template_pid)
        _reseed()
        worker.main(rfd, wfd, template_pid, modules)
        code = 0
    except SystemExit as exc:
        code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    except BaseException:
        with contextlib.suppress(BaseException):
            traceback.print_exc()
    finally:
        with contextlib.suppress(BaseException):
            sys.stderr.flush()
        os._exit(code)


def _reseed() -> None:
    """Seed numpy's global generator from the kernel, as a fresh import does (the random
    module reseeds itself in a forked child)."""
    numpy = sys.modules.get("numpy")
    if numpy is not None:
        numpy.random.seed()


class _Children:
    """The live children: pid by pidfd, each reaped once its pidfd reports its exit."""

    def __init__(self, sock: socket.socket, poller: select.poll) -> None:
        self.sock = sock
        self.poller = poller
        self.by_fd: dict[int, int] = {}

    def fork(self, request: int, fds: list[int], modules: dict[str, Any]) -> None:
        try:
            if len(fds) != _FDS_PER_FORK:
                raise OSError(0, "a fork request carries three descriptors")
            sys.stderr.flush()
            pid = os.fork()
            if pid == 0:
                _child(self.sock, fds, modules)
            try:
                pidfd = os.pidfd_open(pid)
            except OSError:  # a child it could not watch is not left running
                _kill(pid)
                os.waitpid(pid, 0)
                raise
        except OSError as exc:
            _send(self.sock, FAILED, request, exc.errno or 0)
            return
        finally:
            for fd in fds:
                with contextlib.suppress(OSError):
                    os.close(fd)
        self.by_fd[pidfd] = pid
        self.poller.register(pidfd, select.POLLIN)
        _send(self.sock, FORKED, request, pid)

    def kill(self, pid: int) -> None:
        if pid in self.by_fd.values():  # not yet reaped: the pid is still this child's
            _kill(pid)

    def reap(self, pidfd: int) -> None:
        pid = self.by_fd.pop(pidfd)
        self.poller.unregister(pidfd)
        os.close(pidfd)
        _, status = os.waitpid(pid, 0)
        _send(self.sock, EXITED, pid, os.waitstatus_to_exitcode(status))

    def end(self) -> None:
        for pid in self.by_fd.values():
            _kill(pid)
        for pidfd in list(self.by_fd):
            with contextlib.suppress(OSError):
                self.reap(pidfd)


def _receive(sock: socket.socket) -> tuple[bytes, list[int]]:
    data, fds, _flags, _addr = socket.recv_fds(sock, MESSAGE.size, _FDS_PER_FORK)
    return data, fds


def main(sock: socket.socket, host_pid: int) -> None:
    """Template entry point: import, report ready, then serve fork and kill requests
    until the host's end of the socket closes."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    confine.die_with_parent(host_pid)
    modules = build_modules()
    with contextlib.suppress(Exception):  # a child that cannot load it says so itself
        confine.load_seccomp_library()
    gc.collect()
    gc.freeze()  # the children's collections then leave the shared pages unwritten
    poller = select.poll()
    poller.register(sock, select.POLLIN)
    children = _Children(sock, poller)
    try:
        _send(sock, READY, 0, 0)
        while True:
            for fd, _events in poller.poll():
                if fd in children.by_fd:
                    children.reap(fd)
                    continue
                data, fds = _receive(sock)
                if len(data) != MESSAGE.size:
                    for extra in fds:
                        os.close(extra)
                    return  # end of file (or a broken host): stop
                kind, a, _b = MESSAGE.unpack(data)
                if kind == FORK:
                    children.fork(a, fds, modules)
                elif kind == KILL:
                    children.kill(a)
    except (BrokenPipeError, ConnectionResetError):
        return
    finally:
        children.end()
