"""The functions the model may call, as documented stubs.

Their signatures and docstrings are the single source of the prompt's API section and
of the sandbox proxies' names and documentation: the runtime binds real
implementations under the same names; these stubs only describe them and raise if
called directly.
"""

import inspect
from collections.abc import Callable, Sequence

__all__ = [
    "MAIN_API",
    "SUCCESS_API",
    "close_gripper",
    "describe_function",
    "detect_object",
    "execute_trajectory",
    "function_signature",
    "open_gripper",
    "render_api",
    "task_completed",
    "task_failed",
]


def _unbound(name: str) -> RuntimeError:
    return RuntimeError(
        f"{name}() is provided by the robot runtime when model code runs; this stub only "
        "documents it"
    )


def detect_object(object_name: str) -> None:
    """Look for an object, or a part of an object, in the scene and print what was found.

    For every instance that matches object_name, prints its position (the centre of its
    3-D bounding box), its orientation (the direction of its sides as yaw angles) and
    its dimensions (width, length, height), in metres and radians. Nothing is returned:
    read the printed values before planning. Call it once for each object or part you
    need.
    """
    raise _unbound("detect_object")


def execute_trajectory(trajectory: list[list[float]]) -> None:
    """Move the gripper through the poses of trajectory, in order, at a fixed rate.

    Each pose has the format stated at the top of these instructions. The trajectory is checked
    before anything moves: a pose outside the workspace, below the table or too far from
    the previous one is refused with an error naming it, and the robot stays still.
    Returns nothing.
    """
    raise _unbound("execute_trajectory")


def open_gripper() -> None:
    """Open the two fingers fully. Returns nothing."""
    raise _unbound("open_gripper")


def close_gripper() -> None:
    """Close the two fingers until they hold whatever is between them. Returns nothing."""
    raise _unbound("close_gripper")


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
    task_completed,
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
