"""OS confinement on its own: what seccomp, Landlock and the rlimits stop when
the Python-level layers are bypassed entirely (plain Python with the real
builtins, os, socket and subprocess)."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from trajgen.sandbox import Sandbox, worker_environment
from trajgen.sandbox.confine import landlock_abi

_PROBE = textwrap.dedent(
    """
    import json, os, socket, subprocess, sys
    from trajgen.sandbox import confine
    sc = confine.load_seccomp_library()
    confine.drop_privileges()
    confine.set_resource_limits(768 << 20, 60)
    landlock = confine.apply_landlock()
    confine.apply_seccomp(sc)
    target, parent = sys.argv[1], int(sys.argv[2])
    results = {"landlock": landlock}

    def attempt(name, fn):
        try:
            fn()
            results[name] = "allowed"
        except OSError as exc:
            results[name] = f"{type(exc).__name__}: {exc.errno}"

    attempt("read_passwd", lambda: open("/etc/passwd").read())
    attempt("read_parent_environ", lambda: open(f"/proc/{parent}/environ").read())
    attempt("write_file", lambda: open(target, "w").write("pwned"))
    attempt("create_file", lambda: open(target + ".new", "x"))
    attempt("unlink", lambda: os.unlink(target))
    attempt("mkdir", lambda: os.mkdir(target + ".d"))
    attempt("socket", lambda: socket.socket(socket.AF_INET, socket.SOCK_STREAM))
    attempt("unix_socket", lambda: socket.socket(socket.AF_UNIX, socket.SOCK_STREAM))
    attempt("fork", lambda: os.fork() == 0 and os._exit(0))
    attempt("subprocess", lambda: subprocess.run(["/bin/true"]))
    attempt("execv", lambda: os.execv("/bin/true", ["true"]))
    attempt("kill_parent", lambda: os.kill(parent, 0))
    attempt("setuid_root", lambda: os.setuid(0))
    attempt("raise_rlimit_of_parent",
            lambda: __import__("resource").prlimit(parent, __import__("resource").RLIMIT_CPU))
    import ctypes, resource
    soft, hard = resource.getrlimit(resource.RLIMIT_CPU)
    results["cpu_hard_equals_soft"] = soft == hard
    def lower_cpu():  # Python reports setrlimit's EPERM as this ValueError
        try:
            resource.setrlimit(resource.RLIMIT_CPU, (soft - 1, hard))
        except ValueError as exc:
            raise PermissionError(1, str(exc)) from None
    attempt("lower_own_cpu_soft_limit", lower_cpu)
    libc = ctypes.CDLL(None, use_errno=True)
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
    results["own_pipe_still_works"] = os.write(1, b"") == 0
    print(json.dumps(results))
    """
)


@pytest.fixture(scope="module")
def probe(tmp_path_factory: pytest.TempPathFactory) -> dict[str, object]:
    target = tmp_path_factory.mktemp("confine") / "target.txt"
    target.write_text("untouched")
    import os

    src = str(Path(__file__).resolve().parents[2] / "src")
    proc = subprocess.run(
        [sys.executable, "-c", f"import sys; sys.path.insert(0, {src!r})\n" + _PROBE,
         str(target), str(os.getpid())],
        capture_output=True, text=True, timeout=60, env=worker_environment(), check=False,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    results: dict[str, object] = json.loads(proc.stdout.strip().splitlines()[-1])
    results["target_after"] = target.read_text()
    results["target_dir"] = sorted(p.name for p in target.parent.iterdir())
    return results


@pytest.mark.parametrize(
    "action",
    ["read_passwd", "read_parent_environ", "write_file", "create_file", "unlink", "mkdir",
     "socket", "unix_socket", "fork", "subprocess", "execv", "kill_parent", "setuid_root",
     "raise_rlimit_of_parent", "lower_own_cpu_soft_limit", "clear_parent_death_signal",
     "stat_secret", "lstat_secret", "access_secret", "readlink", "statvfs", "listxattr",
     "getxattr"],
)  # fmt: skip
def test_os_layer_refuses(probe: dict[str, object], action: str) -> None:
    assert str(probe[action]).startswith(("PermissionError", "OSError")), probe[action]


def test_hard_limits_equal_soft_ones(probe: dict[str, object]) -> None:
    assert probe["cpu_hard_equals_soft"] is True


def test_os_layer_leaves_files_alone_and_pipes_working(probe: dict[str, object]) -> None:
    assert probe["target_after"] == "untouched"
    assert probe["target_dir"] == ["target.txt"]
    assert probe["own_pipe_still_works"] is True


def test_landlock_is_used_when_the_kernel_has_it(probe: dict[str, object]) -> None:
    assert probe["landlock"] == landlock_abi()


def test_worker_reports_its_confinement(sandbox: Sandbox) -> None:
    conf = sandbox.confinement
    assert conf.seccomp
    assert conf.landlock_abi == landlock_abi()
    assert conf.memory_bytes == 768 << 20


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
