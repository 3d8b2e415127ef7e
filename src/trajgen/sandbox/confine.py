"""OS-level confinement a worker applies to itself before running model code.

Order matters: imports first (they read files), then resource limits, then
dropping root to nobody and every capability, then Landlock (no file system access at all, no TCP,
no signals or abstract sockets outside the worker), then seccomp (which
also stops the calls that change all of the above). Everything here is
irreversible for the process.

seccomp is an allowlist: every system call fails with EPERM unless it is one
of the groups in ALLOWED_SYSCALLS (memory without PROT_EXEC, clocks and
sleeping, in-process locks, entropy, signals within the process, exit, closing
descriptors), read on the parent's pipe only, write on its pipe to the parent
and /dev/null only, tgkill to itself, prlimit64 reading its own limits, and
fcntl's F_GETFD/F_GETFL (no F_SETOWN, F_SETSIG or O_ASYNC: the kernel would
signal another process for the worker's pipe). EPERM rather than a kill: what
CPython tries and may be refused (the traceback module stats and opens source
files) fails as an ordinary OSError, and a forbidden call from escaped code
gets nothing either way. A foreign architecture ABI (int 0x80, x32) kills the
process. The filter is enough on its own: the tests prove it with Landlock
switched off and the worker's uid equal to its target's.
"""

from __future__ import annotations

import contextlib
import ctypes
import errno
import os
import resource
import signal
from dataclasses import dataclass
from typing import Any

__all__ = [
    "ALLOWED_SYSCALLS",
    "SyscallGroup",
    "apply_landlock",
    "apply_seccomp",
    "die_with_parent",
    "drop_capabilities",
    "drop_privileges",
    "landlock_abi",
    "load_seccomp_library",
    "set_resource_limits",
]

_NOBODY = 65534


def set_resource_limits(memory_bytes: int, cpu_total_s: int, max_open_files: int = 64) -> None:
    """Address space, CPU over the worker's life, no file growth, core files or processes.

    Every hard limit equals its soft one, so nothing can be raised later (the
    CPU limit kills with SIGKILL, which cannot be ignored; the per-block CPU
    limit is the parent's to enforce).
    """
    resource.setrlimit(resource.RLIMIT_AS, (memory_bytes, memory_bytes))
    used = resource.getrusage(resource.RUSAGE_SELF)
    spent = int(used.ru_utime + used.ru_stime) + 1
    resource.setrlimit(resource.RLIMIT_CPU, (spent + cpu_total_s, spent + cpu_total_s))
    resource.setrlimit(resource.RLIMIT_FSIZE, (0, 0))
    resource.setrlimit(resource.RLIMIT_CORE, (0, 0))
    resource.setrlimit(resource.RLIMIT_NPROC, (0, 0))
    resource.setrlimit(resource.RLIMIT_NOFILE, (max_open_files, max_open_files))
    with contextlib.suppress(ValueError, OSError):
        resource.setrlimit(resource.RLIMIT_MEMLOCK, (0, 0))


def drop_privileges() -> int | None:
    """When running as root, become nobody; returns the new uid or None."""
    if os.geteuid() != 0:
        return None
    os.setgroups([])
    os.setgid(_NOBODY)
    os.setuid(_NOBODY)
    return _NOBODY


_libc = ctypes.CDLL(None, use_errno=True)
_libc.syscall.restype = ctypes.c_long
_libc.prctl.restype = ctypes.c_int
_PR_SET_PDEATHSIG = 1
_PR_SET_NO_NEW_PRIVS = 38
_PR_CAP_AMBIENT, _PR_CAP_AMBIENT_CLEAR_ALL = 47, 4
_LINUX_CAPABILITY_VERSION_3 = 0x20080522


class _CapHeader(ctypes.Structure):
    _fields_ = [("version", ctypes.c_uint32), ("pid", ctypes.c_int)]


class _CapData(ctypes.Structure):
    _fields_ = [
        ("effective", ctypes.c_uint32),
        ("permitted", ctypes.c_uint32),
        ("inheritable", ctypes.c_uint32),
    ]


def drop_capabilities() -> None:
    """Give up every capability the process holds (a non-root parent may have passed
    ambient ones on); root's are gone already with the uid change."""
    _libc.prctl(_PR_CAP_AMBIENT, _PR_CAP_AMBIENT_CLEAR_ALL, 0, 0, 0)
    header = _CapHeader(_LINUX_CAPABILITY_VERSION_3, 0)
    data = (_CapData * 2)()
    if _libc.capset(ctypes.byref(header), data) != 0:
        raise OSError(ctypes.get_errno(), "capset failed")


def die_with_parent(parent_pid: int) -> None:
    """SIGKILL this process when its parent dies; exit now if it already has.

    The kernel sends the signal when the thread that started the worker exits,
    so a Sandbox must live in the thread that created it.
    """
    if _libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0) != 0:
        raise OSError(ctypes.get_errno(), "prctl(PR_SET_PDEATHSIG) failed")
    if os.getppid() != parent_pid:
        os._exit(70)


_SYS_LANDLOCK_CREATE_RULESET = 444  # same number on x86-64 and aarch64
_SYS_LANDLOCK_RESTRICT_SELF = 446
_LANDLOCK_CREATE_RULESET_VERSION = 1


class _RulesetAttr(ctypes.Structure):
    _fields_ = [
        ("handled_access_fs", ctypes.c_uint64),
        ("handled_access_net", ctypes.c_uint64),
        ("scoped", ctypes.c_uint64),
    ]


def landlock_abi() -> int:
    """The kernel's Landlock ABI version, 0 when Landlock is unavailable."""
    version = _libc.syscall(
        _SYS_LANDLOCK_CREATE_RULESET,
        None,
        ctypes.c_size_t(0),
        ctypes.c_uint32(_LANDLOCK_CREATE_RULESET_VERSION),
    )
    return max(0, int(version))


def _no_new_privs() -> None:
    if _libc.prctl(_PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0) != 0:
        raise OSError(ctypes.get_errno(), "prctl(PR_SET_NO_NEW_PRIVS) failed")


def apply_landlock() -> int:
    """Deny all file system access, TCP, and out-of-domain signals/sockets.

    A ruleset that handles every access right and grants none. Returns the ABI
    used, 0 when the kernel has no Landlock (nothing is applied then).
    """
    abi = landlock_abi()
    if abi <= 0:
        return 0
    fs_bits = {1: 13, 2: 14, 3: 15, 4: 15}.get(abi, 16)
    attr = _RulesetAttr(handled_access_fs=(1 << fs_bits) - 1)
    size = 8
    if abi >= 4:
        attr.handled_access_net = 0b11  # BIND_TCP | CONNECT_TCP
        size = 16
    if abi >= 6:
        attr.scoped = 0b11  # ABSTRACT_UNIX_SOCKET | SIGNAL
        size = 24
    fd = _libc.syscall(
        _SYS_LANDLOCK_CREATE_RULESET,
        ctypes.byref(attr),
        ctypes.c_size_t(size),
        ctypes.c_uint32(0),
    )
    if fd < 0:
        raise OSError(ctypes.get_errno(), "landlock_create_ruleset failed")
    try:
        _no_new_privs()
        if _libc.syscall(_SYS_LANDLOCK_RESTRICT_SELF, ctypes.c_int(fd), ctypes.c_uint32(0)) != 0:
            raise OSError(ctypes.get_errno(), "landlock_restrict_self failed")
    finally:
        os.close(fd)
    return abi


@dataclass(frozen=True)
class SyscallGroup:
    """System calls the worker may make, and why it needs them.

    calls: allowed with any arguments. filtered: allowed only with the arguments
    apply_seccomp states (described in the reason).
    """

    name: str
    reason: str
    calls: tuple[str, ...] = ()
    filtered: tuple[str, ...] = ()


# The allowlist: every system call not named here fails with EPERM. Each group is
# what the worker does after confinement, measured with strace over episodes of
# numpy, math, printing, API calls, errors and the judge's blocks.
ALLOWED_SYSCALLS: tuple[SyscallGroup, ...] = (
    SyscallGroup("pipe protocol", "frames from and to the parent: read only the parent's "
                 "pipe, write only its pipe to the parent and /dev/null on 1 and 2, close "
                 "its own descriptors", ("close",), ("read", "write")),
    SyscallGroup("memory", "CPython's and numpy's allocators; new or changed mappings are "
                 "never executable (no PROT_EXEC), so no code can be added",
                 ("brk", "munmap", "mremap", "madvise", "mbind"), ("mmap", "mprotect")),
    SyscallGroup("clocks and sleeping", "time.time, perf_counter, monotonic, process_time "
                 "and time.sleep", ("clock_gettime", "clock_getres", "gettimeofday",
                                    "clock_nanosleep", "nanosleep")),
    SyscallGroup("locks", "the GIL and the locks of numpy and OpenBLAS inside the one "
                 "process", ("futex", "sched_yield")),
    SyscallGroup("entropy", "random and numpy.random seed themselves from the kernel when "
                 "given no seed", ("getrandom",)),
    SyscallGroup("signals within the process", "a library's abort() raises SIGABRT on "
                 "itself (tgkill only to its own pid) and signal handlers return",
                 ("rt_sigreturn", "rt_sigprocmask", "rt_sigaction", "restart_syscall",
                  "getpid", "gettid"), ("tgkill",)),
    SyscallGroup("own limits and flags, read only", "getrlimit (prlimit64 of pid 0 with no "
                 "new limit) and fcntl F_GETFD/F_GETFL; F_SETOWN, F_SETSIG and O_ASYNC "
                 "would make the kernel signal another process", (), ("prlimit64", "fcntl")),
    SyscallGroup("exit", "ending; the parent reads the exit status", ("exit", "exit_group")),
)  # fmt: skip

# fcntl commands that only read a descriptor's flags; F_SETOWN, F_SETSIG and F_SETFL
# (O_ASYNC) would make the kernel signal another process, so no command that sets is allowed
_F_GETFD, _F_GETFL = 1, 3
_PROT_EXEC = 0x4


def load_seccomp_library() -> Any:
    """Import pyseccomp (it finds and opens libseccomp): before any confinement."""
    import pyseccomp

    return pyseccomp


def apply_seccomp(sc: Any, read_fds: tuple[int, ...], write_fds: tuple[int, ...]) -> None:
    """Load the allowlist filter described in the module docstring; sc is pyseccomp.

    read_fds: the descriptors it may read (the parent's pipe). write_fds: those it
    may write (its pipe to the parent, /dev/null on 1 and 2).
    """
    pid = os.getpid()
    flt = sc.SyscallFilter(sc.ERRNO(errno.EPERM))
    with contextlib.suppress(AttributeError, OSError, ValueError, RuntimeError):
        flt.set_attr(sc.Attr.ACT_BADARCH, sc.KILL_PROCESS)  # a foreign ABI (int 0x80, x32)
    for group in ALLOWED_SYSCALLS:
        for name in group.calls:
            try:
                flt.add_rule(sc.ALLOW, name)
            except (OSError, ValueError, RuntimeError):
                continue  # not a syscall on this architecture
    for fd in read_fds:
        flt.add_rule(sc.ALLOW, "read", sc.Arg(0, sc.EQ, fd))
    for fd in write_fds:
        flt.add_rule(sc.ALLOW, "write", sc.Arg(0, sc.EQ, fd))
    # new memory, never executable: no code can be added to the process
    for name in ("mmap", "mprotect"):
        flt.add_rule(sc.ALLOW, name, sc.Arg(2, sc.MASKED_EQ, _PROT_EXEC, 0))
    # signals only to itself (abort() uses tgkill(own pid, own tid, SIGABRT))
    flt.add_rule(sc.ALLOW, "tgkill", sc.Arg(0, sc.EQ, pid))
    # rlimits: read its own only (getrlimit is prlimit64(0, res, NULL, old)); no changes
    flt.add_rule(sc.ALLOW, "prlimit64", sc.Arg(0, sc.EQ, 0), sc.Arg(2, sc.EQ, 0))
    for command in (_F_GETFD, _F_GETFL):
        flt.add_rule(sc.ALLOW, "fcntl", sc.Arg(1, sc.EQ, command))
    flt.load()
