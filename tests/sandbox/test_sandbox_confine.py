"""OS confinement on its own: what seccomp, Landlock and the rlimits stop when
the Python-level layers are bypassed entirely (plain Python with the real
builtins, os, socket and subprocess)."""

from __future__ import annotations

import errno
import json
import os
import platform
import signal
import subprocess
import sys
import tempfile
import textwrap
from pathlib import Path
from typing import Any

import pytest

from trajgen.sandbox import Sandbox, SandboxError, worker_environment
from trajgen.sandbox.confine import landlock_abi
from trajgen.sandbox.sandbox import LANDLOCK_SWITCH, WORKER_NAME

pytestmark = pytest.mark.usefixtures("worker_start")  # template and cold

_PROBE = textwrap.dedent(
    """
    import ctypes, errno, fcntl, json, mmap, os, resource, socket, subprocess, sys
    from trajgen.sandbox import confine
    sc = confine.load_seccomp_library()
    target, victim, landlock_on = sys.argv[1], int(sys.argv[2]), sys.argv[3] == "on"
    other_fd = os.open(target, os.O_RDONLY)  # open before confinement, as a worker's files are
    if sys.argv[4] == "unprivileged" and os.geteuid() == 0:  # as a worker of a non-root host
        os.setgroups([])
        os.setgid(65534)
        os.setuid(65534)
    confine.drop_privileges()
    confine.set_resource_limits(768 << 20, 60)
    landlock = confine.apply_landlock() if landlock_on else 0
    confine.apply_seccomp(sc, read_fds=(0,), write_fds=(1, 2))
    results = {"landlock": landlock, "uid": os.getuid()}
    libc = ctypes.CDLL(None, use_errno=True)
    libc.syscall.restype = ctypes.c_long
    libc.mmap.restype = ctypes.c_void_p
    libc.mmap.argtypes = [ctypes.c_void_p, ctypes.c_size_t, ctypes.c_int, ctypes.c_int,
                          ctypes.c_int, ctypes.c_long]

    def attempt(name, fn):
        try:
            fn()
            results[name] = "allowed"
        except OSError as exc:
            results[name] = f"{type(exc).__name__}: {exc.errno}"

    def native(name, *args):  # a raw system call, as native code in the worker would make
        nr = sc.resolve_syscall(sc.system_arch(), name)
        def call():
            if libc.syscall(ctypes.c_long(nr), *[ctypes.c_long(a) for a in args]) == -1:
                raise OSError(ctypes.get_errno(), name)
        return call

    attempt("read_passwd", lambda: open("/etc/passwd").read())
    attempt("read_parent_environ", lambda: open(f"/proc/{victim}/environ").read())
    attempt("write_file", lambda: open(target, "w").write("pwned"))
    attempt("create_file", lambda: open(target + ".new", "x"))
    attempt("unlink", lambda: os.unlink(target))
    attempt("mkdir", lambda: os.mkdir(target + ".d"))
    attempt("socket", lambda: socket.socket(socket.AF_INET, socket.SOCK_STREAM))
    attempt("unix_socket", lambda: socket.socket(socket.AF_UNIX, socket.SOCK_STREAM))
    attempt("fork", lambda: os.fork() == 0 and os._exit(0))
    attempt("subprocess", lambda: subprocess.run(["/bin/true"]))
    attempt("execv", lambda: os.execv("/bin/true", ["true"]))
    attempt("kill_parent", lambda: os.kill(victim, 0))
    attempt("kill_process_group", lambda: os.kill(0, 0))
    attempt("setuid_root", lambda: os.setuid(0))
    attempt("raise_rlimit_of_parent", lambda: resource.prlimit(victim, resource.RLIMIT_CPU))
    soft, hard = resource.getrlimit(resource.RLIMIT_CPU)
    results["cpu_hard_equals_soft"] = soft == hard
    def lower_cpu():  # Python reports setrlimit's EPERM as this ValueError
        try:
            resource.setrlimit(resource.RLIMIT_CPU, (soft - 1, hard))
        except ValueError as exc:
            raise PermissionError(1, str(exc)) from None
    attempt("lower_own_cpu_soft_limit", lower_cpu)
    def clear_pdeathsig():
        if libc.prctl(1, 0, 0, 0, 0) != 0:
            raise OSError(ctypes.get_errno(), "prctl")
    attempt("clear_parent_death_signal", clear_pdeathsig)
    attempt("stat_secret", lambda: os.stat(target))
    attempt("lstat_secret", lambda: os.lstat(target))
    def access_secret():  # os.access hides errors as False: ask libc
        if libc.access(target.encode(), os.R_OK) != 0:
            raise OSError(ctypes.get_errno(), "access")
    attempt("access_secret", access_secret)
    attempt("readlink", lambda: os.readlink("/proc/self/exe"))
    attempt("statvfs", lambda: os.statvfs("/"))
    attempt("listxattr", lambda: os.listxattr(target))
    attempt("getxattr", lambda: os.getxattr(target, "user.x"))
    # the escapes past the earlier denylist: the kernel signalling another process for
    # the worker's pipe, System V IPC and POSIX queues, machine-wide calls, scheduling
    attempt("fcntl_setown_parent", lambda: fcntl.fcntl(1, fcntl.F_SETOWN, victim))
    attempt("fcntl_setsig", lambda: fcntl.fcntl(1, 10, 9))  # F_SETSIG: SIGKILL
    attempt("fcntl_set_o_async", lambda: fcntl.fcntl(1, fcntl.F_SETFL, os.O_ASYNC))
    attempt("ioctl_fioasync", lambda: fcntl.ioctl(1, 0x5452, b"\\x01\\x00\\x00\\x00"))
    attempt("ioctl_fiosetown", lambda: fcntl.ioctl(1, 0x8901, victim.to_bytes(4, "little")))
    attempt("msgctl", native("msgctl", 0, 3, 0))  # IPC_INFO
    attempt("semctl", native("semctl", 0, 0, 3, 0))
    attempt("shmctl", native("shmctl", 0, 3, 0))
    attempt("msgget", native("msgget", 0, 0o1000))
    attempt("mq_unlink", native("mq_unlink", 0))
    attempt("sync", native("sync"))
    attempt("sysinfo", native("sysinfo", 0))
    attempt("sched_setattr", native("sched_setattr", 0, 0, 0))
    attempt("read_another_fd", lambda: os.read(other_fd, 10))
    def executable_memory():
        if libc.mmap(None, 4096, 0x7, 0x22, -1, 0) in (None, ctypes.c_void_p(-1).value):
            raise OSError(ctypes.get_errno(), "mmap")
    attempt("mmap_exec", executable_memory)
    results["own_pipe_still_works"] = os.write(1, b"") == 0
    results["numpy_still_works"] = __import__("numpy").linspace(0, 1, 3).tolist() == [0, 0.5, 1]
    print(json.dumps(results))
    """
)

# How the probe confines itself: started as root (it drops to nobody itself) or already
# unprivileged (as a worker of a non-root host, which keeps the host's uid), Landlock on
# or off. Its target process always has the uid the probe ends with, so no uid check
# stops a signal to it: with Landlock off, seccomp alone does.
_ROOT = os.geteuid() == 0
# Started as root only when the tests run as root (the unprivileged modes run anyway).
MODES = (["root/landlock-on", "root/landlock-off"] if _ROOT else []) + [
    "unprivileged/landlock-on",
    "unprivileged/landlock-off",
]
_UNPRIVILEGED = 65534


@pytest.fixture(scope="module", params=MODES)
def probe(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory) -> Any:
    start_as, _, landlock = str(request.param).partition("/landlock-")
    nobody = {"user": _UNPRIVILEGED, "group": _UNPRIVILEGED, "extra_groups": []}
    victim_user = nobody if _ROOT else {}
    folder = tmp_path_factory.mktemp("confine")
    folder.chmod(0o755)
    target = folder / "target.txt"
    target.write_text("untouched")
    target.chmod(0o644)
    # a process of the uid the probe ends with: only the filter stops signals to it
    victim = subprocess.Popen(["sleep", "300"], **victim_user)  # type: ignore[call-overload]
    src = str(Path(__file__).resolve().parents[2] / "src")
    try:
        proc = subprocess.run(
            [sys.executable, "-c", f"import sys; sys.path.insert(0, {src!r})\n" + _PROBE,
             str(target), str(victim.pid), landlock, start_as],
            capture_output=True, text=True, timeout=60, env=worker_environment(), check=False,
            cwd=folder,
        )  # fmt: skip
        assert proc.returncode == 0, proc.stderr
        results: dict[str, object] = json.loads(proc.stdout.strip().splitlines()[-1])
        results["victim_alive"] = victim.poll() is None
    finally:
        victim.kill()
        victim.wait()
    results["target_after"] = target.read_text()
    results["target_dir"] = sorted(p.name for p in target.parent.iterdir())
    results["mode"] = (start_as, landlock)
    return results


ESCAPES = [
    "fcntl_setown_parent", "fcntl_setsig", "fcntl_set_o_async", "ioctl_fioasync",
    "ioctl_fiosetown", "msgctl", "semctl", "shmctl", "msgget", "mq_unlink", "sync", "sysinfo",
    "sched_setattr", "read_another_fd", "mmap_exec", "kill_process_group",
]  # fmt: skip


@pytest.mark.parametrize(
    "action",
    ["read_passwd", "read_parent_environ", "write_file", "create_file", "unlink", "mkdir",
     "socket", "unix_socket", "fork", "subprocess", "execv", "kill_parent", "setuid_root",
     "raise_rlimit_of_parent", "lower_own_cpu_soft_limit", "clear_parent_death_signal",
     "stat_secret", "lstat_secret", "access_secret", "readlink", "statvfs", "listxattr",
     "getxattr", *ESCAPES],
)  # fmt: skip
def test_os_layer_refuses(probe: dict[str, object], action: str) -> None:
    assert str(probe[action]).startswith(("PermissionError", "OSError")), probe[action]
    assert str(probe[action]).endswith(f": {errno.EPERM}"), probe[action]


def test_the_probe_ends_unprivileged_and_its_target_survives(probe: dict[str, object]) -> None:
    assert probe["uid"] != 0
    assert probe["victim_alive"] is True


def test_hard_limits_equal_soft_ones(probe: dict[str, object]) -> None:
    assert probe["cpu_hard_equals_soft"] is True


def test_os_layer_leaves_files_alone_and_pipes_working(probe: dict[str, object]) -> None:
    assert probe["target_after"] == "untouched"
    assert probe["target_dir"] == ["target.txt"]
    assert probe["own_pipe_still_works"] is True


def test_landlock_is_used_when_the_kernel_has_it_unless_switched_off(
    probe: dict[str, object],
) -> None:
    assert probe["landlock"] == (landlock_abi() if probe["mode"][1] == "on" else 0)  # type: ignore[index]


def test_numpy_still_works_under_the_allowlist(probe: dict[str, object]) -> None:
    assert probe["numpy_still_works"] is True


def test_worker_reports_its_confinement(sandbox: Sandbox) -> None:
    conf = sandbox.confinement
    assert conf.seccomp
    landlock_on = os.environ.get(LANDLOCK_SWITCH, "on") == "on"
    assert conf.landlock_abi == (landlock_abi() if landlock_on else 0)
    assert conf.memory_bytes == 768 << 20
    assert conf.dropped_to_uid == (65534 if _ROOT else None)


def test_landlock_can_be_switched_off_for_the_workers_a_parent_starts(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setenv(LANDLOCK_SWITCH, "off")
    with Sandbox({}, prestart=False) as sb:
        conf = sb.confinement
        assert conf.landlock_abi == 0 and conf.seccomp
        assert "landlock: switched off by the parent" in conf.notes
        assert sb.run("print(np.linspace(0, 1, 3))").output == "[0.  0.5 1. ]\n"
    monkeypatch.setenv(LANDLOCK_SWITCH, "maybe")
    with pytest.raises(SandboxError, match="TRAJGEN_SANDBOX_LANDLOCK must be 'on' or 'off'"):
        Sandbox({}, prestart=False).start()


def test_the_workers_argv_and_environment_name_no_host_path(sandbox: Sandbox) -> None:
    sandbox.start(wait=True)
    pid = sandbox.worker_pid
    argv = Path(f"/proc/{pid}/cmdline").read_bytes().split(b"\0")
    environ = Path(f"/proc/{pid}/environ").read_bytes()
    host_paths = [p for p in sys.path if p] + [str(Path.cwd()), sys.prefix, tempfile.gettempdir()]
    for part in [*argv, environ]:
        text = part.decode()
        assert not any(path in text for path in host_paths), text
    assert argv[0] in (WORKER_NAME.encode(), sys.executable.encode())
    if argv[0] == sys.executable.encode():
        pytest.skip("this interpreter needs its own path to find its library")
    assert all(b"/" not in part for part in argv), argv
    assert b"/" not in environ


def test_worker_environment_is_empty_of_secrets(
    secret: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("OPENAI_API_KEY", secret)
    env = worker_environment()
    assert secret not in json.dumps(env)
    assert set(env) <= {"OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"}


def test_cpu_limit_kills_and_replaces_the_worker(robot: object) -> None:
    from trajgen.sandbox import SandboxLimits

    limits = SandboxLimits(timeout_s=20.0, cpu_s=1)
    with Sandbox({}, limits) as sb:
        result = sb.run("x = 0\nwhile True:\n    x += 1")
        assert result.error_type == "WorkerCrash"
        assert result.error is not None and "CPU time" in result.error
        assert result.restarted
        assert sb.run("print('alive')").output == "alive\n"


_LANDLOCK_ONLY = textwrap.dedent(
    """
    import errno, json, socket, sys
    from trajgen.sandbox import confine
    confine.apply_landlock()
    out = {}
    for name, fn in [
        ("read", lambda: open("/etc/passwd").read()),
        ("write", lambda: open(sys.argv[1], "w")),
        ("tcp", lambda: socket.create_connection(("127.0.0.1", 9), timeout=1)),
    ]:
        try:
            fn()
            out[name] = "allowed"
        except OSError as exc:
            out[name] = errno.errorcode.get(exc.errno, str(exc.errno))
    print(json.dumps(out))
    """
)


@pytest.mark.skipif(landlock_abi() < 4, reason="kernel without Landlock network rules")
def test_landlock_alone_denies_files_and_tcp(tmp_path: Path) -> None:
    src = str(Path(__file__).resolve().parents[2] / "src")
    target = tmp_path / "t.txt"
    proc = subprocess.run(
        [sys.executable, "-c", f"import sys; sys.path.insert(0, {src!r})\n" + _LANDLOCK_ONLY,
         str(target)],
        capture_output=True, text=True, timeout=60, env=worker_environment(), check=False,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout) == {"read": "EACCES", "write": "EACCES", "tcp": "EACCES"}
    assert not target.exists()


def test_the_worker_holds_no_capabilities(sandbox: Sandbox) -> None:
    sandbox.start(wait=True)
    status = Path(f"/proc/{sandbox.worker_pid}/status").read_text().splitlines()
    caps = dict(line.split(":\t") for line in status if line.startswith("Cap"))
    assert int(caps["CapEff"], 16) == int(caps["CapPrm"], 16) == int(caps["CapAmb"], 16) == 0


_FOREIGN_ABI = textwrap.dedent(
    """
    import ctypes, mmap
    from trajgen.sandbox import confine
    sc = confine.load_seccomp_library()
    # the i386 getpid through int 0x80 (mov eax, 20; int 0x80; ret), set up before the
    # filter, as code that had escaped earlier could have
    page = mmap.mmap(-1, 4096, prot=mmap.PROT_READ | mmap.PROT_WRITE | mmap.PROT_EXEC)
    page.write(bytes([0xB8, 20, 0, 0, 0, 0xCD, 0x80, 0xC3]))
    call = ctypes.CFUNCTYPE(ctypes.c_long)(ctypes.addressof(ctypes.c_char.from_buffer(page)))
    print("before", call() > 0, flush=True)
    confine.apply_seccomp(sc, read_fds=(0,), write_fds=(1, 2))
    print("after", call(), flush=True)
    """
)


if platform.machine() == "x86_64":

    def test_a_system_call_through_the_32_bit_abi_kills_the_worker() -> None:
        src = str(Path(__file__).resolve().parents[2] / "src")
        proc = subprocess.run(
            [sys.executable, "-c", f"import sys; sys.path.insert(0, {src!r})\n" + _FOREIGN_ABI],
            capture_output=True, text=True, timeout=60, env=worker_environment(), check=False,
        )  # fmt: skip
        assert proc.stdout == "before True\n", proc.stderr
        assert proc.returncode == -signal.SIGSYS
