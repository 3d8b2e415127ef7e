"""What model code may name: modules, builtins, numpy functions, attributes.

One place for every allowlist and denylist, shared by the static check (in the
parent) and the restricted namespace (in the worker), so the two cannot drift.

Modules are pure computation with no file, process, network or interpreter
access: math, cmath, numpy (+ linalg, random, fft through NUMPY_* allowlists),
random, itertools, functools, collections, statistics, fractions, decimal,
heapq, bisect, copy and time (time, sleep, perf_counter, monotonic only).
Left out on purpose: os, sys, io, pathlib, subprocess, socket, ctypes, pickle,
importlib, inspect, gc, traceback, signal, threading (they reach the machine or
the interpreter); operator (attrgetter and methodcaller fetch attributes by
string); string (Formatter.get_field does too); typing (get_type_hints evaluates
strings with the real builtins); json, re and dataclasses (not needed, and
dataclasses runs exec); numpy.random.RandomState (its set_state takes an unchecked
position into its state: MODULE_HINTS). Within allowed modules, MODULE_DENIED_NAMES removes what
reaches attributes by a name given at run time (functools.update_wrapper and
wraps, singledispatch) or process-wide tables (copy.dispatch_table). The audit
behind these lists (every allowed module, builtin and method that takes an
attribute name, a class namespace or a raw buffer): getattr/setattr/vars are
forbidden names; hasattr only answers a bool; str.format/format_map run only on
a literal template without attribute or index fields (check.py); type() with a
namespace and np.ndarray with a buffer are replaced by stand-ins (guards.py);
ndarray.resize may not skip its reference check (check.py).
"""

from __future__ import annotations

__all__ = [
    "ALLOWED_DUNDER_DEFS",
    "ALLOWED_DUNDER_READS",
    "ALLOWED_MODULES",
    "ALLOWED_PRIVATE_ATTRIBUTES",
    "DENIED_ATTRIBUTES",
    "DENIED_HINTS",
    "FORBIDDEN_NAMES",
    "MODULE_DENIED_NAMES",
    "MODULE_HINTS",
    "MODULE_ONLY_NAMES",
    "NUMPY_FFT_NAMES",
    "NUMPY_LINALG_NAMES",
    "NUMPY_NAMES",
    "NUMPY_RANDOM_NAMES",
    "PRELUDE",
    "SAFE_BUILTIN_NAMES",
]

ALLOWED_MODULES: tuple[str, ...] = (
    "math",
    "cmath",
    "numpy",
    "numpy.linalg",
    "numpy.random",
    "numpy.fft",
    "random",
    "itertools",
    "functools",
    "collections",
    "statistics",
    "fractions",
    "decimal",
    "heapq",
    "bisect",
    "copy",
    "time",
)

# Per-module restrictions for the stdlib modules (numpy has explicit allowlists).
MODULE_ONLY_NAMES: dict[str, frozenset[str]] = {
    "time": frozenset({"time", "sleep", "perf_counter", "monotonic", "process_time"}),
}
MODULE_DENIED_NAMES: dict[str, frozenset[str]] = {
    # SystemRandom reads the OS entropy device; harmless, but nothing needs it.
    "random": frozenset({"SystemRandom"}),
    "collections": frozenset({"abc"}),
    # update_wrapper/wraps get and set attributes by names given at run time;
    # singledispatch's register() evaluates string annotations with eval.
    "functools": frozenset({"update_wrapper", "wraps", "singledispatch", "singledispatchmethod"}),
    # the process-wide copyreg table: writing it changes how every object is copied
    "copy": frozenset({"dispatch_table"}),
}

# Why a name of an allowed module is left out, and what to use instead (shown to the model).
MODULE_HINTS: dict[str, str] = {
    # set_state takes the Mersenne Twister's position unchecked: out of range, it reads
    # outside the state array
    "numpy.random.RandomState": "its set_state reads memory outside its state; use "
    "np.random.default_rng(seed), or np.random.seed(seed) with the np.random functions",
}

# Names in scope in every block without an import, as the paper's system had them
# (published replies use np.linspace and math.sin without importing): name -> (module, attribute
# or "" for the module itself).
PRELUDE: dict[str, tuple[str, str]] = {
    "np": ("numpy", ""),
    "math": ("math", ""),
    "pi": ("math", "pi"),
}

SAFE_BUILTIN_NAMES: tuple[str, ...] = (
    "abs", "all", "any", "ascii", "bin", "bool", "bytearray", "bytes", "callable", "chr",
    "classmethod", "complex", "dict", "dir", "divmod", "enumerate", "filter", "float",
    "format", "frozenset", "hasattr", "hash", "hex", "id", "int", "isinstance", "issubclass",
    "iter", "len", "list", "map", "max", "min", "next", "object", "oct", "ord", "pow", "print",
    "property", "range", "repr", "reversed", "round", "set", "slice", "sorted", "staticmethod",
    "str", "sum", "super", "tuple", "type", "zip",
    "True", "False", "None", "NotImplemented", "Ellipsis",
    # exceptions and warnings the model may raise or catch
    "BaseException", "Exception", "ArithmeticError", "AssertionError", "AttributeError",
    "EOFError", "FloatingPointError", "GeneratorExit", "ImportError", "IndexError",
    "KeyError", "KeyboardInterrupt", "LookupError", "MemoryError", "ModuleNotFoundError",
    "NameError", "NotImplementedError", "OverflowError", "RecursionError", "RuntimeError",
    "StopIteration", "SystemExit", "TimeoutError", "TypeError", "UnboundLocalError",
    "ValueError", "ZeroDivisionError", "Warning", "UserWarning", "RuntimeWarning",
    "DeprecationWarning",
    # the rest of the standard hierarchy, so `except OSError:` is not a NameError
    "OSError", "IOError", "EnvironmentError", "FileNotFoundError", "FileExistsError",
    "PermissionError", "IsADirectoryError", "NotADirectoryError", "InterruptedError",
    "BlockingIOError", "ChildProcessError", "ProcessLookupError", "ConnectionError",
    "BrokenPipeError", "ConnectionAbortedError", "ConnectionRefusedError",
    "ConnectionResetError", "BufferError", "ReferenceError", "StopAsyncIteration",
    "SyntaxError", "IndentationError", "TabError", "SystemError", "UnicodeError",
    "UnicodeDecodeError", "UnicodeEncodeError", "UnicodeTranslateError", "ExceptionGroup",
    "BaseExceptionGroup", "FutureWarning", "PendingDeprecationWarning", "SyntaxWarning",
    "ImportWarning", "UnicodeWarning", "BytesWarning", "ResourceWarning", "EncodingWarning",
)  # fmt: skip

# Names model code may never mention, whatever they are bound to.
FORBIDDEN_NAMES: frozenset[str] = frozenset(
    {
        "exec", "eval", "compile", "open", "input", "globals", "locals", "vars",
        "breakpoint", "getattr", "setattr", "delattr", "help", "exit", "quit", "memoryview",
        "copyright", "credits", "license", "reload",
    }
)  # fmt: skip

# Attributes that reach frames, code, the class graph, raw memory or files.
DENIED_ATTRIBUTES: frozenset[str] = frozenset(
    {
        "gi_frame", "gi_code", "gi_yieldfrom", "gi_suspended", "gi_running",
        "cr_frame", "cr_code", "cr_await", "cr_origin", "cr_running",
        "ag_frame", "ag_code", "ag_await", "ag_running",
        "f_back", "f_globals", "f_locals", "f_builtins", "f_code", "f_trace", "f_lasti",
        "tb_frame", "tb_next", "tb_lasti", "tb_lineno",
        "co_code", "co_consts", "co_names", "co_varnames", "co_filename",
        "func_globals", "func_code", "im_func", "im_self",
        "mro", "with_traceback",
        # numpy (and anything else) reaching memory, pickle or files
        "ctypes", "ctypeslib", "cffi", "tofile", "fromfile", "dump", "dumps", "load",
        "loads", "save", "savez", "savez_compressed", "savetxt", "loadtxt", "genfromtxt",
        "memmap", "lib", "format_parser", "capsule", "frombuffer", "as_strided",
        "stride_tricks",
        # attribute access by a name given at run time (see MODULE_DENIED_NAMES)
        "update_wrapper", "wraps", "singledispatch", "singledispatchmethod", "attrgetter",
        "methodcaller", "dispatch_table", "cell_contents",
    }
)  # fmt: skip

# Why a denied attribute is denied, and what to do instead (shown to the model).
DENIED_HINTS: dict[str, str] = {
    "update_wrapper": "it copies attributes by names given at run time; write the wrapper "
    "without it",
    "wraps": "it copies attributes by names given at run time; write the decorator without it",
    "singledispatch": "it evaluates annotations as code; dispatch with isinstance instead",
    "singledispatchmethod": "it evaluates annotations as code; dispatch with isinstance instead",
    "attrgetter": "it reads attributes by name; use a lambda",
    "methodcaller": "it calls methods by name; use a lambda",
    "frombuffer": "it reads raw memory; use np.array",
    "as_strided": "it reads memory outside the array; use slicing, np.tile or np.repeat",
    "stride_tricks": "it reads memory outside the array; use slicing, np.tile or np.repeat",
}

# Single-underscore attributes with a public meaning (namedtuple's API).
ALLOWED_PRIVATE_ATTRIBUTES: frozenset[str] = frozenset(
    {"_asdict", "_replace", "_fields", "_make", "_field_defaults"}
)

# Dunder attributes a model may read: names of classes and functions carry nothing host-side.
ALLOWED_DUNDER_READS: frozenset[str] = frozenset({"__name__"})

# Dunder methods a model may define in its own classes.
ALLOWED_DUNDER_DEFS: frozenset[str] = frozenset(
    {
        "__init__", "__post_init__", "__repr__", "__str__", "__eq__", "__ne__", "__lt__",
        "__le__", "__gt__", "__ge__", "__hash__", "__len__", "__iter__", "__next__",
        "__getitem__", "__setitem__", "__contains__", "__call__", "__bool__", "__add__",
        "__sub__", "__mul__", "__truediv__", "__neg__", "__abs__", "__radd__", "__rmul__",
        "__enter__", "__exit__",
    }
)  # fmt: skip

NUMPY_NAMES: frozenset[str] = frozenset(
    {
        # constants and types
        "pi", "e", "inf", "nan", "newaxis", "euler_gamma", "ndarray", "dtype", "generic",
        "number", "integer", "floating", "bool_", "bool", "int8", "int16", "int32", "int64",
        "uint8", "uint16", "uint32", "uint64", "float16", "float32", "float64", "intp",
        "int_", "double", "single", "complex64", "complex128", "longdouble", "finfo",
        "iinfo", "errstate", "seterr", "geterr", "set_printoptions", "get_printoptions",
        "printoptions", "array2string", "array_repr", "array_str", "format_float_positional",
        # construction
        "array", "asarray", "asanyarray", "ascontiguousarray", "copy", "zeros", "ones",
        "empty", "full", "zeros_like", "ones_like", "empty_like", "full_like", "arange",
        "linspace", "logspace", "geomspace", "meshgrid", "mgrid", "ogrid", "eye",
        "identity", "diag", "diagonal", "diagflat", "tri", "tril", "triu", "vander",
        "fromfunction", "fromiter", "indices",
        # shape
        "reshape", "ravel", "transpose", "swapaxes", "moveaxis", "rollaxis", "squeeze",
        "expand_dims", "atleast_1d", "atleast_2d", "atleast_3d", "broadcast_to",
        "broadcast_arrays", "stack", "vstack", "hstack", "dstack", "column_stack",
        "concatenate", "block", "split", "array_split", "hsplit", "vsplit", "tile",
        "repeat", "flip", "fliplr", "flipud", "roll", "rot90", "append", "insert", "delete",
        "resize", "pad", "shape", "ndim", "size",
        # elementwise maths
        "abs", "absolute", "fabs", "sign", "sqrt", "cbrt", "square", "power", "float_power",
        "exp", "exp2", "expm1", "log", "log2", "log10", "log1p", "sin", "cos", "tan",
        "arcsin", "arccos", "arctan", "arctan2", "asin", "acos", "atan", "atan2", "sinh",
        "cosh", "tanh", "arcsinh", "arccosh", "arctanh", "hypot", "deg2rad", "rad2deg",
        "degrees", "radians", "unwrap", "sinc", "floor", "ceil", "trunc", "rint", "round",
        "around", "fix", "clip", "add", "subtract", "multiply", "divide", "true_divide",
        "floor_divide", "mod", "fmod", "remainder", "divmod", "negative", "positive",
        "reciprocal", "maximum", "minimum", "fmax", "fmin", "nan_to_num", "real", "imag",
        "conj", "angle", "heaviside", "copysign",
        # reductions and statistics
        "sum", "prod", "cumsum", "cumprod", "mean", "average", "median", "std", "var",
        "min", "max", "amin", "amax", "ptp", "argmin", "argmax", "percentile", "quantile",
        "nansum", "nanmean", "nanmedian", "nanstd", "nanvar", "nanmin", "nanmax",
        "nanargmin", "nanargmax", "histogram", "histogram2d", "bincount", "digitize",
        "corrcoef", "cov", "count_nonzero", "diff", "ediff1d", "gradient", "trapezoid",
        "convolve", "correlate", "interp", "polyfit", "polyval", "poly1d", "roots",
        # linear algebra at top level
        "dot", "vdot", "inner", "outer", "cross", "matmul", "tensordot", "einsum", "kron",
        "trace", "linalg", "random", "fft",
        # logic, search and sets
        "all", "any", "isnan", "isinf", "isfinite", "isclose", "allclose", "array_equal",
        "array_equiv", "equal", "not_equal", "less", "less_equal", "greater",
        "greater_equal", "logical_and", "logical_or", "logical_not", "logical_xor", "where",
        "nonzero", "flatnonzero", "argwhere", "argsort", "sort", "lexsort", "searchsorted",
        "unique", "isin", "intersect1d", "union1d", "setdiff1d", "select", "piecewise",
        "take", "take_along_axis", "put", "place", "extract", "compress", "choose",
        "vectorize", "apply_along_axis", "ix_", "unravel_index", "ravel_multi_index",
        "ndenumerate", "ndindex", "iterable", "result_type", "promote_types",
    }
)  # fmt: skip

NUMPY_LINALG_NAMES: frozenset[str] = frozenset(
    {
        "norm", "inv", "pinv", "det", "slogdet", "solve", "lstsq", "eig", "eigh", "eigvals",
        "eigvalsh", "svd", "qr", "cholesky", "matrix_rank", "matrix_power", "multi_dot",
        "cond", "cross", "LinAlgError",
    }
)  # fmt: skip

NUMPY_RANDOM_NAMES: frozenset[str] = frozenset(
    {
        "default_rng", "Generator", "seed", "rand", "randn", "randint", "random",
        "random_sample", "uniform", "normal", "choice", "shuffle", "permutation",
        "standard_normal",
    }
)  # fmt: skip

NUMPY_FFT_NAMES: frozenset[str] = frozenset(
    {"fft", "ifft", "rfft", "irfft", "fft2", "ifft2", "fftn", "ifftn", "fftfreq", "rfftfreq",
     "fftshift", "ifftshift"}
)  # fmt: skip
