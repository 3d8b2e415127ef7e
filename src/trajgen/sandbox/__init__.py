"""Safe execution of model-written code: one confined worker process per episode.

The model's code is untrusted input. `Sandbox(api, limits)` starts a separate
Python process (never forked from the host, so it never held an API key, the
simulator or the success check: it is forked from the host's template process,
itself a fresh interpreter started as a cold worker is, or it is a fresh
interpreter of its own) and runs each code block
there in one namespace that persists across the episode's blocks. The API
functions are proxies that send (name, args, kwargs) over a pipe; the host
runs the real handler and returns its result or its exception. Each block
gives back a frozen BlockResult: bounded output, an error whose traceback
points at the model's lines, the calls made, the time taken.

Layers, outermost first:

1. Process isolation: `python -I -S` with an empty environment (no API keys),
   an empty temporary working directory, stdin/stdout closed, its own session,
   only two pipes inherited; JSON (never pickle) on the pipes; every argument
   bounded and converted to plain data before the host sees it. One template
   process per host (template.py, forking.py) is started that way, imports numpy
   and the worker's modules, and then only forks: each child closes every
   descriptor but its two pipes and its stderr, starts its own session and goes on
   as a cold worker does after its imports, so it ends exactly as confined; the
   template runs no model code, never confines itself and dies with the host, and
   the children with it. A template that cannot fork means a cold start (and a new
   template on the next need); TRAJGEN_SANDBOX_TEMPLATE=off in the host's
   environment, or Sandbox(worker_command=...), starts every worker cold.
   A Sandbox that closes pre-starts one worker for its thread (imports done,
   no settings, no code run, not yet confined); the next Sandbox of that thread
   takes it, once, and confines it exactly as a worker started cold. A running
   Sandbox holds no spare, so episodes in flight cost one worker each
   (Sandbox(prestart=False) pre-starts none; discard_spare() kills it).
2. Static check (check.py): imports only from policy.ALLOWED_MODULES; no
   dunder or private attribute access (reading __name__ is allowed); no
   exec/eval/compile/open/input/globals/locals/vars/breakpoint/getattr/
   setattr; no frame, code, cell or traceback attributes; str.format and
   format_map only on literal templates without attribute or index fields;
   no ndarray.resize that skips its reference check.
3. Restricted namespace (namespace.py, guards.py): builtins from an
   allowlist, a restricted __import__ that hands out stand-in modules carrying
   only the allowed public names (numpy through explicit allowlists: no file
   I/O, ctypeslib, pickle, load, memmap, frombuffer, stride tricks or
   RandomState, whose set_state takes unchecked positions; functools without
   the wrappers that copy attributes by name) and never a real module (a
   stand-in has no __name__ for `from m import x` to fall back on); `type`,
   `np.ndarray` and `functools.cached_property` replaced by stand-ins that
   refuse class namespaces with hooks, arrays over raw buffers and cache names
   that are dunders. One rule holds across them: no code path sets a dunder
   attribute or key, and names and keys are exact `str` (`type(k) is str`, so
   a subclass's lying `__hash__`/`__eq__` cannot pass for a dunder). API
   proxies' globals hold nothing.
4. Resource limits: RLIMIT_AS (memory), RLIMIT_CPU over the worker's life,
   RLIMIT_FSIZE 0, RLIMIT_NPROC 0, RLIMIT_NOFILE, RLIMIT_CORE 0, every hard
   limit equal to its soft one; per block, CPU time (measured and enforced by
   the parent) and the block's own wall time, timeout_s, which leaves out the
   time inside API calls and the time the worker or the parent waited for a
   busy CPU: a slow simulator or a loaded machine never changes how a block
   ends (the simulator bounds its own work by poses and simulated seconds,
   budget.py). A worker past a limit is killed, a fresh one continuing the
   episode, the model being told its namespace is gone. Calls per block and
   the argument data kept in their records are bounded. The parent validates
   every frame a worker sends (a bad one counts as a crash) and captures what
   each handler prints per call and thread.
5. OS confinement (confine.py): when started as root the worker becomes
   nobody, and it gives up every capability; it gets SIGKILL when its parent
   (the host, or the template, which gets it when the host dies) dies
   (PR_SET_PDEATHSIG, and it exits on end-of-file from the parent's pipe);
   its start directory is removed once it is ready (stale ones are cleaned
   when a Sandbox starts);
   argv and environment name no host path (the module search path is the
   first frame on the pipe); Landlock (when the kernel has it) removes all
   file system access, TCP, and signals or abstract sockets outside the
   worker; seccomp (pyseccomp over the system libseccomp) is an allowlist of
   what CPython, numpy and the pipe protocol need (confine.ALLOWED_SYSCALLS:
   memory that is never executable, clocks, in-process locks, entropy, its own
   signals, exit; read and write on its own pipes only; fcntl that only reads
   flags), every other call failing with EPERM, and is enough without the
   other layers. The parent switches Landlock off for workers it starts when
   its environment has TRAJGEN_SANDBOX_LANDLOCK=off (tests prove the other
   layers alone that way; nothing else reads the variable).

Defends against: reading or writing files, the network, starting programs or
processes, reading the host's environment or memory, reaching the simulator's
ground truth or the success check (they are not in the process), hanging or
exhausting the machine (time, CPU, memory, output), killing the host, and
breaking the episode (a crash costs the namespace, not the run).

Does not defend against: a kernel exploit; CPU and memory bandwidth used
within the limits (2 cores are shared); side channels such as timing; code
inside the worker escaping the Python-level layers and reading the worker's
own memory (it holds nothing secret, nor did the template it may be forked from:
workers forked from one template share its state, such as str hash seeds, though
each seeds numpy's and random's generators afresh); the model misusing the API it is given
(that is what trajectory validation is for); information in handler results.
numpy's C code imports its own already-loaded helpers through the restricted
__import__, so numpy.* internals are handed out to such calls (model code
cannot name them). Landlock is absent on older kernels
(Confinement.landlock_abi says what is in force).
"""

from trajgen.sandbox.budget import BlockLimitError, CallBudget, budget_scope, current_budget
from trajgen.sandbox.sandbox import (
    DEFAULT_SANDBOX_LIMITS,
    Sandbox,
    clean_stale_dirs,
    discard_spare,
    worker_environment,
)
from trajgen.sandbox.screen import ScreenResult, screen_code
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
    "BlockCall",
    "BlockLimitError",
    "BlockResult",
    "CallBudget",
    "Confinement",
    "Reply",
    "Sandbox",
    "SandboxError",
    "SandboxLimits",
    "ScreenResult",
    "budget_scope",
    "clean_stale_dirs",
    "current_budget",
    "discard_spare",
    "screen_code",
    "worker_environment",
]
