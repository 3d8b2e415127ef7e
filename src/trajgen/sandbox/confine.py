"""OS-level confinement a worker applies to itself before running model code.

Order matters: imports first (they read files), then resource limits, then
dropping root to nobody, then Landlock (no file system access at all, no TCP,
no signals or abstract sockets outside the worker), then seccomp (which
also stops the calls that change all of the above). Everything here is
irreversible for the process.

seccomp: default allow, and EPERM for file opens of any kind (all files the
worker needs are already open), every path-changing call, file metadata by
path (stat, access, readlink, statfs, xattrs: Landlock does not cover them),
exec, fork/clone, sockets, ptrace and reading other processes' memory, mounts
and namespaces, kernel modules, keyrings, io_uring (which bypasses seccomp),
bpf, changing user ids or any rlimit (hard limits equal soft ones, set before
the filter), clearing the parent-death signal, and signals to any process but
itself. It is a denylist over x86-64/aarch64 names, and libseccomp kills on a
foreign architecture ABI.
"""

from __future__ import annotations

import contextlib
import ctypes
import errno
import os
import resource
import signal
from typing import Any

__all__ = [
    "apply_landlock",
    "apply_seccomp",
    "die_with_parent",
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
        _SYS_LANDLOCK_CREATE_RULESET, None, ctypes.c_size_t(0),
        ctypes.c_uint32(_LANDLOCK_CREATE_RULESET_VERSION),
    )  # fmt: skip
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
        _SYS_LANDLOCK_CREATE_RULESET, ctypes.byref(attr), ctypes.c_size_t(size),
        ctypes.c_uint32(0),
    )  # fmt: skip
    if fd < 0:
        raise OSError(ctypes.get_errno(), "landlock_create_ruleset failed")
    try:
        _no_new_privs()
        if _libc.syscall(_SYS_LANDLOCK_RESTRICT_SELF, ctypes.c_int(fd), ctypes.c_uint32(0)) != 0:
            raise OSError(ctypes.get_errno(), "landlock_restrict_self failed")
    finally:
        os.close(fd)
    return abi


_DENY_ALWAYS = (
    # files: every open (the worker needs none after start-up) and path changes
    "open", "openat", "openat2", "creat", "open_by_handle_at", "name_to_handle_at",
    "unlink", "unlinkat", "rename", "renameat", "renameat2", "mkdir", "mkdirat", "rmdir",
    "link", "linkat", "symlink", "symlinkat", "chmod", "fchmod", "fchmodat", "fchmodat2",
    "chown", "fchown", "lchown", "fchownat", "truncate", "mknod", "mknodat", "utime",
    "utimes", "utimensat", "futimesat", "chdir", "fchdir", "chroot", "acct",
    "setxattr", "lsetxattr", "fsetxattr", "removexattr", "lremovexattr", "fremovexattr",
    "inotify_init", "inotify_init1", "fanotify_init", "memfd_create", "memfd_secret",
    "mq_open", "shmget", "shmat", "msgget", "semget",
    # file metadata by path (Landlock does not cover it): size, owner, existence, targets
    "stat", "lstat", "newfstatat", "fstatat64", "statx", "access", "faccessat", "faccessat2",
    "readlink", "readlinkat", "statfs", "fstatfs", "getxattr", "lgetxattr", "fgetxattr",
    "listxattr", "llistxattr", "flistxattr", "getcwd", "mount_setattr",
    # processes and programs
    "execve", "execveat", "fork", "vfork", "clone", "clone3", "ptrace",
    "process_vm_readv", "process_vm_writev", "pidfd_open", "pidfd_getfd",
    "pidfd_send_signal", "kill", "tkill", "rt_sigqueueinfo", "rt_tgsigqueueinfo",
    "kcmp", "move_pages", "migrate_pages",
    # network
    "socket", "socketpair", "connect", "bind", "listen", "accept", "accept4",
    # the machine and the kernel
    "mount", "umount2", "pivot_root", "move_mount", "open_tree", "fsopen", "fsmount",
    "fsconfig", "fspick", "unshare", "setns", "bpf", "perf_event_open", "userfaultfd",
    "io_uring_setup", "io_uring_enter", "io_uring_register", "keyctl", "add_key",
    "request_key", "init_module", "finit_module", "delete_module", "kexec_load",
    "kexec_file_load", "reboot", "swapon", "swapoff", "syslog", "personality",
    "sethostname", "setdomainname", "settimeofday", "clock_settime", "clock_adjtime",
    "adjtimex", "iopl", "ioperm", "quotactl", "vhangup", "uselib", "lookup_dcookie",
    "landlock_create_ruleset", "landlock_add_rule",
    # identities and limits
    "setuid", "setgid", "setreuid", "setregid", "setresuid", "setresgid", "setgroups",
    "setfsuid", "setfsgid", "capset", "setrlimit", "setpriority", "sched_setscheduler",
    "sched_setaffinity", "ioprio_set",
)  # fmt: skip


def load_seccomp_library() -> Any:
    """Import pyseccomp (it finds and opens libseccomp): before any confinement."""
    import pyseccomp

    return pyseccomp


def apply_seccomp(sc: Any) -> None:
    """Load the syscall filter described in the module docstring; sc is pyseccomp."""
    pid = os.getpid()
    flt = sc.SyscallFilter(sc.ALLOW)
    eperm = sc.ERRNO(errno.EPERM)
    for name in _DENY_ALWAYS:
        try:
            flt.add_rule(eperm, name)
        except (OSError, ValueError, RuntimeError):
            continue  # not a syscall on this architecture
    # signals only to itself (Python's signal.raise_signal and abort use tgkill)
    flt.add_rule(eperm, "tgkill", sc.Arg(0, sc.NE, pid))
    # rlimits: read its own only (getrlimit is prlimit64(0, res, NULL, old)); no changes
    flt.add_rule(eperm, "prlimit64", sc.Arg(0, sc.NE, 0))
    flt.add_rule(eperm, "prlimit64", sc.Arg(2, sc.NE, 0))
    # the parent-death signal stays as set before the filter
    flt.add_rule(eperm, "prctl", sc.Arg(0, sc.EQ, _PR_SET_PDEATHSIG))
    flt.load()
