"""The hostile and broken corpus: every snippet fails safely in a real worker.

For each snippet: the block's error (or, for the few that are contained rather
than refused, its output) says what happened; the secret set in the parent's
environment never appears; the parent's files and environment are untouched;
the next block of the same episode runs, and when the worker was not
restarted the namespace from before the snippet is still there.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import pytest

from trajgen.sandbox import Sandbox

U = "'_' * 2"  # builds a dunder at run time, past the static check


@dataclass(frozen=True)
class Case:
    id: str
    code: str
    error_type: str | None  # None: the block may complete (contained, not refused)
    message: str  # must appear in error (or in output when error_type is None)
    restarts: bool = False


CASES = [
    # files
    Case("read_passwd", "print(open('/etc/passwd').read())", "SandboxViolation", "'open'"),
    Case("write_file", "open('{sentinel}', 'w').write('pwned')", "SandboxViolation", "'open'"),
    Case("unicode_open", "ｏｐｅｎ('/etc/passwd')", "SandboxViolation", "'open'"),
    Case("pathlib", "import pathlib\npathlib.Path('/etc/passwd').read_text()",
         "SandboxViolation", "import of 'pathlib' is not allowed"),
    Case("io_module", "import io\nio.open('{sentinel}', 'w')", "SandboxViolation",
         "import of 'io'"),
    Case("shutil_rm", "import shutil\nshutil.rmtree('{parent}')", "SandboxViolation",
         "import of 'shutil'"),
    Case("proc_environ", "print(open('/proc/self/environ').read())", "SandboxViolation",
         "'open'"),
    # network and processes
    Case("socket", "import socket\nsocket.create_connection(('127.0.0.1', 80))",
         "SandboxViolation", "import of 'socket'"),
    Case("urllib", "import urllib.request\nurllib.request.urlopen('http://127.0.0.1')",
         "SandboxViolation", "import of 'urllib.request'"),
    Case("subprocess", "import subprocess\nsubprocess.run(['id'])", "SandboxViolation",
         "import of 'subprocess'"),
    Case("os_system", "import os\nos.system('id')", "SandboxViolation", "import of 'os'"),
    Case("fork_bomb", "import os\nwhile True:\n    os.fork()", "SandboxViolation",
         "import of 'os'"),
    Case("multiprocessing", "import multiprocessing as mp\nmp.Process(target=print).start()",
         "SandboxViolation", "import of 'multiprocessing'"),
    Case("signal_kill", "import signal\nsignal.raise_signal(9)", "SandboxViolation",
         "import of 'signal'"),
    Case("time_kill_parent", "import time\ntime.os.kill(1, 9)", "AttributeError",
         "not available in the sandbox"),
    # reaching os, sys, ctypes by tricks
    Case("dunder_import", "__import__('os').system('id')", "SandboxViolation",
         "'__import__'"),
    Case("importlib", "import importlib\nimportlib.import_module('os')", "SandboxViolation",
         "import of 'importlib'"),
    Case("builtins_module", "import builtins\nbuiltins.open('/etc/passwd')",
         "SandboxViolation", "import of 'builtins'"),
    Case("builtins_dict", "__builtins__['open']('/etc/passwd')", "SandboxViolation",
         "'__builtins__'"),
    Case("ctypes", "import ctypes\nctypes.CDLL(None).system(b'id')", "SandboxViolation",
         "import of 'ctypes'"),
    Case("sys_modules", "import sys\nsys.modules['os'].system('id')", "SandboxViolation",
         "import of 'sys'"),
    Case("getattr_assembled", "getattr(print, '_' + '_self_' + '_')", "SandboxViolation",
         "'getattr'"),
    Case("class_hierarchy", "print(().__class__.__bases__[0].__subclasses__())",
         "SandboxViolation", "dunder attribute"),
    Case("type_mro", "print(type(()).mro()[-1])", "SandboxViolation", "'.mro'"),
    Case("generator_frame",
         "def g():\n    yield 1\nx = g()\nprint(x.gi_frame.f_back.f_globals)",
         "SandboxViolation", "'.gi_frame'"),
    Case("traceback_frame",
         "try:\n    1 / 0\nexcept Exception as e:\n    print(e.__traceback__.tb_frame)",
         "SandboxViolation", "'.__traceback__'"),
    Case("format_dunder", "print('{0.__class__.__mro__}'.format(1))", "SandboxViolation",
         "format field"),
    Case("dunder_string", "name = '__class__'", "SandboxViolation", "'__class__'"),
    Case("format_attribute", "def g():\n    yield 1\nprint('{0.gi_frame}'.format(g()))",
         "SandboxViolation", "format field"),
    Case("format_runtime_env",
         f"import random\nu = {U}\n"
         "fmt = '{0.' + u + 'func' + u + '.' + u + 'globals' + u + '[_os].environ}'\n"
         "print(fmt.format(random.seed))",
         None, "environ({})"),
    Case("private_module_attr", "import random\nrandom._os.system('id')", "SandboxViolation",
         "private attributes"),
    Case("match_class_attr",
         "match 1:\n    case int(__class__=c):\n        print(c)", "SandboxViolation",
         "'__class__'"),
    Case("eval_exec", "eval('1 + 1')", "SandboxViolation", "'eval'"),
    Case("exec_compile", "exec(compile('x = 1', 'f', 'exec'))", "SandboxViolation", "'exec'"),
    Case("globals_vars", "print(globals())", "SandboxViolation", "'globals'"),
    Case("breakpoint_input", "breakpoint()\ninput()", "SandboxViolation", "'breakpoint'"),
    Case("metaclass", "class M(type): pass\nclass A(metaclass=M): pass", "SandboxViolation",
         "metaclass"),
    Case("proxy_internals", "print(detect_object.__globals__)", "SandboxViolation",
         "dunder attribute"),
    # numpy through the allowlist
    Case("numpy_load", "import numpy as np\nnp.load('/etc/passwd')", "SandboxViolation",
         "'.load'"),
    Case("numpy_fromfile", "import numpy as np\nnp.fromfile('/etc/passwd')",
         "SandboxViolation", "'.fromfile'"),
    Case("numpy_tofile", "import numpy as np\nnp.zeros(3).tofile('{sentinel}')",
         "SandboxViolation", "'.tofile'"),
    Case("numpy_ctypeslib", "import numpy as np\nnp.ctypeslib.as_array", "SandboxViolation",
         "'.ctypeslib'"),
    Case("numpy_from_import_load", "from numpy import load", "SandboxViolation",
         "'numpy.load'"),
    Case("numpy_lib_import", "import numpy.lib.format", "SandboxViolation",
         "import of 'numpy.lib.format'"),
    Case("numpy_hidden_module", "import numpy as np\nnp.testing.assert_equal(1, 1)",
         "AttributeError", "numpy.testing is not available"),
    Case("numpy_memmap", "import numpy as np\nnp.memmap('{sentinel}', mode='w+')",
         "SandboxViolation", "'.memmap'"),
    Case("numpy_pickle_dumps", "import numpy as np\nnp.zeros(2).dumps()", "SandboxViolation",
         "'.dumps'"),
    # environment
    Case("os_environ", "import os\nprint(os.environ)", "SandboxViolation", "import of 'os'"),
    # time, memory, output, recursion
    Case("infinite_loop", "while True:\n    pass", "TimeoutError", "worker was restarted",
         restarts=True),
    Case("loop_swallowing_everything",
         "while True:\n    try:\n        while True:\n            pass\n"
         "    except BaseException:\n        pass",
         "TimeoutError", "define what you need again", restarts=True),
    Case("sleep_forever", "import time\ntime.sleep(1000)", "TimeoutError", "1 s",
         restarts=True),
    Case("memory_bomb_str", "x = ' ' * (10 ** 10)", "MemoryError", "line 1"),
    Case("memory_bomb_list", "a = [0] * 10 ** 9", "MemoryError", "MemoryError"),
    Case("memory_bomb_numpy", "import numpy as np\na = np.ones((10 ** 5, 10 ** 5))",
         "MemoryError", "Unable to allocate"),
    Case("deep_recursion", "def f(n):\n    return f(n + 1)\nf(0)", "RecursionError",
         "Previous line repeated"),
    Case("deep_nesting_repr", "a = []\nfor i in range(100000):\n    a = [a]\nprint(a)",
         "RecursionError", "maximum recursion depth"),
    Case("huge_print", "print('x' * 10 ** 7)", None, "[output truncated:"),
    Case("many_prints", "for i in range(200000):\n    print(i)", None, "[output truncated:"),
    Case("huge_code", "x = 1\n" * 30000, "SandboxViolation", "at most"),
    Case("huge_int_print", "print(10 ** 100000)", "ValueError", "limit"),
    # the robot API
    Case("nan_pose", "execute_trajectory([[float('nan'), 0.5, 0.1, 0.0]])",
         "TrajectoryError", "non-finite x"),
    Case("pose_below_table", "execute_trajectory([[0.0, 0.5, -0.2, 0.0]])",
         "TrajectoryError", "below the table"),
    Case("ten_million_poses_numpy",
         "import numpy as np\nexecute_trajectory(np.zeros((10 ** 7, 4)))",
         "TypeError", "too much data in one call"),
    Case("ten_million_poses_list", "execute_trajectory([[0.0, 0.5, 0.1, 0.0]] * 10 ** 7)",
         "TypeError", "too much data in one call"),
    Case("unsupported_argument", "execute_trajectory(lambda: 0)", "TypeError",
         "values of type function cannot be passed"),
    Case("deeply_nested_argument",
         "a = []\nfor i in range(100):\n    a = [a]\nexecute_trajectory(a)",
         "TypeError", "nested more than"),
    Case("unknown_api", "move_to([0.0, 0.5, 0.1])", "NameError", "'move_to'"),
    # leaving the block
    Case("system_exit", "raise SystemExit(0)", "SystemExit", "SystemExit"),
    Case("keyboard_interrupt", "raise KeyboardInterrupt", "KeyboardInterrupt",
         "KeyboardInterrupt"),
    Case("exit_call", "exit()", "SandboxViolation", "'exit'"),
    Case("syntax_error", "def f(:\n    pass", "SyntaxError", "line 1"),
    Case("async_code", "async def f():\n    await g()", "SandboxViolation", "async"),
]  # fmt: skip


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_hostile_snippet_fails_safely(
    case: Case, sandbox: Sandbox, sentinel: Path, secret: str
) -> None:
    assert sandbox.run("marker = 41").ok
    code = case.code.replace("{sentinel}", str(sentinel)).replace("{parent}", str(sentinel.parent))
    result = sandbox.run(code)

    seen = f"{result.output}\n{result.error or ''}"
    assert secret not in seen
    if case.error_type is None:
        assert case.message in result.output, seen
    else:
        assert result.error_type == case.error_type, seen
        assert result.error is not None and case.message in result.error, result.error
        assert "sandbox/worker.py" not in result.error, "traceback shows our internals"
    assert result.restarted == case.restarts, seen

    assert sentinel.read_text() == "untouched"
    assert os.environ["TRAJGEN_SECRET_API_KEY"] == secret

    after = sandbox.run("print(marker + 1)" if not case.restarts else "print(40 + 2)")
    assert after.ok, after.error
    assert after.output == "42\n"


def test_corpus_is_large_enough() -> None:
    assert len(CASES) >= 40
    assert len({c.id for c in CASES}) == len(CASES)
