"""The functions the model may call, as documented stubs.

Their signatures and docstrings are the single source of the prompt's API section and
of the names and keyword arguments the runtime accepts: the runtime binds real
implementations under the same names; these stubs only describe them and raise if
called directly. The main prompt's docstrings carry the paper's F2 (what each function
does) and nothing more.
"""

import inspect
from collections.abc import Callable, Sequence
from typing import TypeVar

__all__ = [
    "MAIN_API",
    "SUCCESS_API",
    "close_gripper",
    "describe_function",
    "detect_object",
    "detect_whole_object",
    "execute_trajectory",
    "finish_task",
    "function_signature",
    "open_gripper",
    "render_api",
    "task_completed",
    "task_failed",
]

_F = TypeVar("_F", bound=Callable[..., None])


def _unbound(name: str) -> RuntimeError:
    return RuntimeError(
        f"{name}() is provided by the robot runtime when model code runs; this stub only "
        "documents it"
    )


def _called(name: str) -> Callable[[_F], _F]:
    """Give a stub the name the model calls it by (two stubs may document one name)."""

    def rename(fn: _F) -> _F:
        fn.__name__ = fn.__qualname__ = name
        return fn

    return rename


def detect_object(object_or_object_part: str) -> None:
    """Print the position, orientation and dimensions of every instance of an object or
    of an object part found in the scene, in metres and radians. When several objects
    or parts are needed, call it once for each of them, all before executing any
    trajectory. Returns nothing.
    """
    raise _unbound("detect_object")


@_called("detect_object")
def detect_whole_object(object: str) -> None:
    """Print the position, orientation and dimensions of every instance of an object
    found in the scene, in metres and radians. When several objects are needed, call
    it once for each of them, all before executing any trajectory. Returns nothing.
    """
    raise _unbound("detect_object")


def execute_trajectory(trajectory: list[list[float]]) -> None:
    """Move the end effector through the poses of trajectory, in order. Returns nothing."""
    raise _unbound("execute_trajectory")


def open_gripper() -> None:
    """Open the gripper. Returns nothing."""
    raise _unbound("open_gripper")


def close_gripper() -> None:
    """Close the gripper. Returns nothing."""
    raise _unbound("close_gripper")


@_called("task_completed")
def finish_task() -> None:
    """Say that the task is done; call it only once the task has been carried out.
    Returns nothing.
    """
    raise _unbound("task_completed")


def task_completed() -> None:
    """Declare the task finished once every planned step has run; the result is then
    checked. When judging an attempt, call it to say the task succeeded. Returns nothing.
    """
    raise _unbound("task_completed")


def task_failed() -> None:
    """When judging an attempt, call it to say the task was not achieved. Returns nothing."""
    raise _unbound("task_failed")


MAIN_API: tuple[Callable[..., None], ...] = (
    detect_object,
    execute_trajectory,
    open_gripper,
    close_gripper,
    finish_task,
)
"""The functions of the main prompt, in the order the prompt lists them."""

SUCCESS_API: tuple[Callable[..., None], ...] = (task_completed, task_failed)
"""The two answers of the success-detection prompt."""


def function_signature(fn: Callable[..., object]) -> str:
    """name(params) -> return, exactly as Python reports the signature."""
    return f"{fn.__name__}{inspect.signature(fn, eval_str=True)}".replace("'", "")


def describe_function(fn: Callable[..., object], number: int) -> str:
    """One numbered entry of the API section: the signature, then the docstring."""
    doc = inspect.getdoc(fn)
    if not doc:
        raise ValueError(f"{fn.__name__} has no docstring; the prompt describes it from it")
    body = "\n".join(f"   {line}" for line in doc.splitlines() if line.strip())
    return f"{number}. {function_signature(fn)}\n{body}"


def render_api(functions: Sequence[Callable[..., object]]) -> str:
    """The API section body for functions, numbered from 1."""
    return "\n".join(describe_function(fn, i) for i, fn in enumerate(functions, 1))
