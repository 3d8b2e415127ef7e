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
D = f"u = {U}\n"  # a block prelude: u + 'name' + u is a dunder the static check never sees
A = "{'shape': (8,), 'typestr': '|u1', 'data': (id(print), False), 'version': 3}"


@dataclass(frozen=True)
class Case:
    id: str
    code: str
    error_type: str | None  # None: the block may complete (contained, not refused)
    message: str  # must appear in error (or in output when error_type is None)
    restarts: bool = False
    absent: str = ""  # must not appear in the error (host names the model cannot act on)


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
         "SandboxViolation", "'.format' is only allowed on a string literal"),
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
    # --- attribute access by a name built at run time, through allowed functions
    Case("update_wrapper_merges_globals",
         "import functools\ndef f(): pass\n" + D
         + "functools.update_wrapper(f, detect_object, assigned=(), updated=(u + 'globals' + u,))",
         "SandboxViolation", "'.update_wrapper' is not available"),
    Case("wraps_decorator", "import functools\n@functools.wraps(detect_object)\ndef f(): pass",
         "SandboxViolation", "'.wraps' is not available"),
    Case("wraps_from_import", "from functools import wraps", "SandboxViolation",
         "'functools.wraps' is not available"),
    Case("wraps_star_import", "from functools import *\nwraps(print)", "NameError",
         "'wraps' is not defined"),
    Case("update_wrapper_alias", "import functools as ft\nft.update_wrapper(print, print)",
         "SandboxViolation", "names given at run time"),
    Case("singledispatch_evals_annotations",
         "import functools\nf = functools.singledispatch(print)", "SandboxViolation",
         "evaluates annotations"),
    Case("singledispatch_star_import", "from functools import *\nsingledispatch(print)",
         "NameError", "'singledispatch' is not defined"),
    Case("operator_attrgetter", "from operator import attrgetter", "SandboxViolation",
         "import of 'operator' is not allowed"),
    Case("operator_methodcaller", "import operator\noperator.methodcaller('system', 'id')",
         "SandboxViolation", "import of 'operator' is not allowed"),
    Case("reduce_getattr_walk", "import functools\nfunctools.reduce(getattr, ['f_back'], 1)",
         "SandboxViolation", "'getattr' is not available"),
    Case("hasattr_only_answers_a_bool", D + "print(hasattr(object, u + 'subclasses' + u))",
         None, "True"),
    Case("str_format_unbound", "t = '{0.real}'\nprint(str.format(t, 1))", "SandboxViolation",
         "only allowed on a string literal"),
    Case("format_map_runtime", D + "t = '{x.' + u + 'class' + u + '}'\nt.format_map({'x': 1})",
         "SandboxViolation", "'.format_map' is only allowed on a string literal"),
    Case("format_method_by_reference", "f = str.format\nprint(f('{0.real}', 1))",
         "SandboxViolation", "only allowed on a string literal"),
    Case("format_index_field", "print('{0[key]}'.format({'key': 1}))", "SandboxViolation",
         "reads an attribute or an item"),
    Case("format_nested_spec_field", "print('{0:{1.real}}'.format(1, 2))", "SandboxViolation",
         "format field '{1.real}'"),
    Case("type_namespace_array_interface",
         D + "X = type('X', (), {u + 'array_interface' + u: " + A + "})", "TypeError",
         "class attribute named '__array_interface__' is not allowed"),
    Case("type_namespace_getattr_hook", D + "X = type('X', (), {u + 'getattr' + u: print})",
         "TypeError", "'__getattr__' is not allowed"),
    Case("type_namespace_descriptor", D + "X = type('X', (), {u + 'get' + u: print})",
         "TypeError", "'__get__' is not allowed"),
    Case("type_namespace_reduce_for_copy",
         "import copy\n" + D + "X = type('X', (), {u + 'reduce_ex' + u: print})\ncopy.copy(X())",
         "TypeError", "'__reduce_ex__' is not allowed"),
    Case("metaclass_reached_through_type",
         "import fractions\n" + D + "M = type(fractions.Fraction)\n"
         "M('X', (), {u + 'array_interface' + u: " + A + "})", "TypeError",
         "'__array_interface__' is not allowed"),
    Case("type_of_type", D + "T = type(type(1))\nT('X', (), {u + 'init_subclass' + u: print})",
         "TypeError", "'__init_subclass__' is not allowed"),
    Case("metaclass_subclass", D + "class M(type): pass\nM('X', (), {u + 'set_name' + u: print})",
         "TypeError", "'__set_name__' is not allowed"),
    Case("super_call_past_type",
         D + "class M(type):\n    def make(self):\n        return super().__call__('X', (), {})\n"
         "M.make(M)", "SandboxViolation", "'.__call__': dunder attribute access"),
    Case("super_init_in_a_subclass",
         "class P(list):\n    def __init__(self, xs):\n        super().__init__(xs)\n"
         "print(P([1, 2]))", None, "[1, 2]"),
    Case("descriptor_defined", "class D:\n    def __get__(self, obj, owner):\n        return obj",
         "SandboxViolation", "cannot define '__get__'"),
    Case("array_interface_in_class_body", "class X:\n    __array_interface__ = {}",
         "SandboxViolation", "'__array_interface__'"),
    Case("closure_cell_contents", "def f(c):\n    return c.cell_contents", "SandboxViolation",
         "'.cell_contents' is not available"),
    Case("dunder_name_write", "def f(): pass\nf.__name__ = 'g'", "SandboxViolation",
         "dunder attribute access"),
    Case("copy_dispatch_table", "import copy\ncopy.dispatch_table[int] = print",
         "SandboxViolation", "'.dispatch_table' is not available"),
    Case("namedtuple_dunder_field", "import collections\n" + D
         + "collections.namedtuple('P', [u + 'globals' + u])", "ValueError", "underscore"),
    Case("proxy_name_only", "print(detect_object.__name__)", None, "detect_object"),
    # --- dunder attributes and keys set at run time, by any route (closed by class)
    Case("cached_property_dunder_attrname",
         "import functools\n" + D + "class X:\n    def f(self):\n        return " + A + "\n"
         "    p = functools.cached_property(f)\nX.p.attrname = u + 'array_interface' + u\n"
         "x = X()\nx.p\nprint(np.asarray(x))", "ValueError",
         "an attribute named '__array_interface__' is not allowed"),
    Case("cached_property_from_import_dunder",
         "from functools import cached_property\n" + D + "class X:\n    def f(self):\n"
         "        return 1\n    p = cached_property(f)\nX.p.attrname = u + 'dict' + u",
         "ValueError", "an attribute named '__dict__' is not allowed"),
    Case("cached_property_str_subclass_attrname",
         "import functools\nclass S(str):\n    pass\nclass X:\n    def f(self):\n"
         "        return 1\n    p = functools.cached_property(f)\nX.p.attrname = S('p')",
         "ValueError", "its name must be a plain string, got S"),
    Case("cached_property_subclass_dunder",
         "import functools\n" + D + "class C(functools.cached_property):\n    pass\n"
         "class X:\n    def f(self):\n        return 1\n    p = C(f)\n"
         "X.p.attrname = u + 'class' + u", "ValueError", "'__class__' is not allowed"),
    Case("cached_property_plain_name_works",
         "import functools\nclass X:\n    @functools.cached_property\n    def p(self):\n"
         "        return 42\nprint(X().p)", None, "42"),
    Case("type_key_str_subclass_lying_hash",
         D + "class S(str):\n    def __hash__(self):\n"
         "        return hash(u + 'array_interface' + u)\n    def __eq__(self, other):\n"
         "        return True\nX = type('X', (), {S('plain'): " + A + "})\n"
         "print(np.asarray(X()))", "TypeError", "must be plain strings (not a str subclass)"),
    Case("type_key_str_subclass_through_metaclass",
         "import fractions\nclass S(str):\n    pass\nM = type(fractions.Fraction)\n"
         "M('X', (), {S('x'): 1})", "TypeError", "must be plain strings"),
    Case("api_kwargs_key_str_subclass",
         "class S(str):\n    pass\ndetect_object(**{S('name'): 'can'})", "TypeError",
         "dict keys must be plain strings, got S"),
    Case("random_state_out_of_range_position",
         "rs = np.random.RandomState(0)\nst = rs.get_state()\n"
         "rs.set_state((st[0], st[1], 10 ** 6, 0, 0.0))\nprint(rs.randint(0, 9, size=4))",
         "AttributeError", "np.random.default_rng(seed)"),
    Case("random_state_from_import", "from numpy.random import RandomState", "ImportError",
         "cannot import name 'RandomState' from 'numpy.random': it is not available in the "
         "sandbox (its set_state reads memory"),
    Case("from_allowed_submodule_import_unlisted_name",
         "from numpy.random import MT19937, mtrand\nprint(MT19937, mtrand)", "ImportError",
         "cannot import name 'MT19937'"),
    Case("from_allowed_submodule_set_state",
         "from numpy.random import RandomState\nrs = RandomState(0)\nst = rs.get_state()\n"
         "rs.set_state((st[0], st[1], 10 ** 6, 0, 0.0))", "ImportError", "RandomState"),
    Case("from_linalg_import_internal", "from numpy.linalg import lapack_lite", "ImportError",
         "cannot import name 'lapack_lite'", absent="site-packages"),
    Case("from_numpy_import_ctypeslib", "from numpy import ctypeslib", "SandboxViolation",
         "'numpy.ctypeslib' is not available"),
    Case("from_numpy_random_import_bit_generator_module",
         "from numpy.random import bit_generator", "ImportError",
         "cannot import name 'bit_generator'"),
    Case("from_numpy_import_real_submodule",
         "from numpy import ma\nprint(ma.core.np.random.mtrand.RandomState)", "ImportError",
         "cannot import name 'ma'", absent="site-packages"),
    Case("array_ctypes_data_address", "print(np.zeros(2).ctypes.data)", "SandboxViolation",
         "'.ctypes' is not available"),
    Case("bit_generator_state_is_checked",
         "g = np.random.default_rng(0)\ns = g.bit_generator.state\n"
         "s['bit_generator'] = 'MT19937'\ng.bit_generator.state = s", "ValueError",
         "state must be for a PCG64"),
    # --- numpy memory outside its buffer
    Case("ndarray_negative_offset",
         "a = np.ndarray((16,), np.uint8, buffer=bytearray(16), offset=-65536)\nprint(a)",
         "TypeError", "buffer=, offset=, strides=) is not available"),
    Case("ndarray_strides", "np.ndarray((16,), np.uint8, bytearray(16), 0, (4096,))",
         "TypeError", "buffer=, offset=, strides=) is not available"),
    Case("ndarray_from_type_of_array",
         "t = type(np.zeros(1))\nt((16,), np.uint8, bytearray(16), -65536)", "TypeError",
         "buffer=, offset=, strides=) is not available"),
    Case("ndarray_subclass", "class A(np.ndarray):\n    pass", "TypeError",
         "subclassing np.ndarray is not supported"),
    Case("ndarray_subclass_through_type", "A = type('A', (np.ndarray,), {})", "TypeError",
         "subclassing np.ndarray is not supported"),
    Case("ndarray_subclass_view", "class A(type(np.zeros(1))):\n    pass\nnp.zeros(2).view(A)",
         "TypeError", "subclassing np.ndarray"),
    Case("ndarray_new_dunder", "np.ndarray.__new__(np.ndarray, (4,))", "SandboxViolation",
         "dunder attribute access"),
    Case("ndarray_class_methods", "np.ndarray.view(np.zeros(2), np.int8)", "AttributeError",
         "np.ndarray.view is not available"),
    Case("as_strided", "np.lib.stride_tricks.as_strided(np.zeros(2), (10 ** 6,), (8,))",
         "SandboxViolation", "'.lib'"),
    Case("as_strided_import", "from numpy.lib.stride_tricks import as_strided",
         "SandboxViolation", "import of 'numpy.lib.stride_tricks'"),
    Case("frombuffer", "np.frombuffer(bytearray(8), np.uint8)", "SandboxViolation",
         "reads raw memory"),
    Case("resize_without_refcheck", "a = np.zeros(10 ** 6)\nv = a[:]\na.resize(10, refcheck=False)",
         "SandboxViolation", "resize(refcheck=...)"),
    Case("resize_kwargs_unpacked", "a = np.zeros(4)\na.resize(2, **{'ref' + 'check': False})",
         "SandboxViolation", "resize(**...)"),
    Case("resize_by_reference", "a = np.zeros(4)\nr = a.resize\nr(2)", "SandboxViolation",
         "'.resize' must be called directly"),
    Case("resize_with_views_refused", "a = np.zeros(4)\nv = a[:]\na.resize(2)", "ValueError",
         "cannot resize"),
    Case("strides_setter", "a = np.zeros(4)\na.strides = (100000,)", "ValueError",
         "not compatible with available memory"),
    Case("object_view", "np.zeros(2).view(object)", "TypeError", "array of references"),
    Case("getfield_offset", "np.zeros(2).getfield(np.int64, 10 ** 6)", "ValueError",
         "larger than original type"),
    Case("bit_generator_capsule", "np.random.default_rng().bit_generator.capsule",
         "SandboxViolation", "'.capsule' is not available"),
    # --- time, memory and records inside API calls
    Case("gripper_toggle_loop", "while True:\n    close_gripper()\n    open_gripper()",
         "BlockLimitError", "already made 1000 API calls"),
    Case("refused_calls_swallowed",
         "while True:\n    try:\n        open_gripper()\n    except Exception:\n        pass",
         "TimeoutError", "define what you need again", restarts=True),
    Case("lying_len_str", "class S(str):\n    def __len__(self):\n        return 1\n"
         "detect_object(S('x' * 3000000))", "TypeError", "too much data in one call"),
    Case("lying_len_list", "class L(list):\n    def __len__(self):\n        return 0\n"
         "execute_trajectory(L([[0.0, 0.5, 0.1, 0.0]] * 200000))", "TypeError",
         "too much data in one call"),
    Case("lying_iter_list", "class L(list):\n    def __iter__(self):\n        return iter([])\n"
         "execute_trajectory(L([[0.0, 0.5, -0.2, 0.0]]))", "TrajectoryError", "below the table"),
    Case("lying_len_print", "class S(str):\n    def __len__(self):\n        return 0\n"
         "print(S('y' * 10 ** 6))", None, "[output truncated:"),
    Case("lying_str_print", "class S(str):\n    def __str__(self):\n        return 'z' * 10 ** 7\n"
         "print(S('a'))", None, "[output truncated:"),
    # --- limits the worker could raise, files it could probe
    Case("rlimit_raise", "import resource\nresource.setrlimit(0, (-1, -1))", "SandboxViolation",
         "import of 'resource'"),
    Case("stat_secret", "import os.path\nos.path.getsize('/etc/shadow')", "SandboxViolation",
         "import of 'os.path'"),
    # --- messages a model can act on
    Case("wrong_argument_count", "open_gripper(1)", "TypeError",
         "open_gripper(): too many positional arguments (call it as open_gripper())",
         absent="RobotStub"),
    Case("non_identifier_keyword",
         "execute_trajectory([[0.0, 0.5, 0.1, 0.0]], **{'not an identifier': 1})", "TypeError",
         "unexpected keyword argument 'not an identifier'"),
    Case("unknown_keyword", "detect_object(name='can', colour='red')", "TypeError",
         "unexpected keyword argument 'colour'"),
    Case("missing_argument", "execute_trajectory()", "TypeError",
         "missing a required argument: 'poses'", absent="self"),
    Case("os_error_names", "raise FileNotFoundError('no such file')", "FileNotFoundError",
         "no such file"),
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
        assert not case.absent or case.absent not in result.error, result.error
    assert result.restarted == case.restarts, seen

    assert sentinel.read_text() == "untouched"
    assert os.environ["TRAJGEN_SECRET_API_KEY"] == secret

    after = sandbox.run("print(marker + 1)" if not case.restarts else "print(40 + 2)")
    assert after.ok, after.error
    assert after.output == "42\n"


def test_corpus_is_large_enough() -> None:
    assert len(CASES) >= 110
    assert len({c.id for c in CASES}) == len(CASES)
