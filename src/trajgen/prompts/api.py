"""The functions the model may call, one Tool each.

A Tool is the one home of a function: the name the model calls it by, its documented
parameters and docstring (the prompt's API section is rendered from them, and a call's
arguments are bound against them), the method of an implementation that runs it, and
the action tag that calls it in the numbers output mode. What implements the main
prompt's tools (an environment) is a RobotApi: one method per tool, no table of names.
The main prompt's docstrings carry the paper's F2 (what each function does) and nothing
more.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import Any, Generic, Literal, Protocol, TypeVar

__all__ = [
    "CLOSE_GRIPPER",
    "DETECT_OBJECT",
    "DETECT_WHOLE_OBJECT",
    "EXECUTE_TRAJECTORY",
    "JUDGE_COMPLETED",
    "JUDGE_FAILED",
    "MAIN_TOOLS",
    "OPEN_GRIPPER",
    "SUCCESS_TOOLS",
    "TASK_COMPLETED",
    "ActionTag",
    "Param",
    "RobotApi",
    "Tool",
    "VerdictApi",
    "bind",
    "render_api",
]

ActionTag = Literal["detect", "task_completed"]
"""The numbers output mode's action tags (<detect>name</detect>, <task_completed/>)."""

Impl = TypeVar("Impl")
"""What implements a tool (RobotApi, VerdictApi, a baseline's primitives)."""


class RobotApi(Protocol):
    """What runs the main prompt's tools: one method per tool (the environments). Each
    receives the model's plain-data arguments as its tool documents them; what it raises
    is shown to the model; a detect_object's result may be a sandbox Reply (its text is
    printed)."""

    def detect_object(self, object_name: object) -> object: ...

    def execute_trajectory(self, trajectory: object) -> object: ...

    def open_gripper(self) -> object: ...

    def close_gripper(self) -> object: ...

    def task_completed(self) -> object: ...


class VerdictApi(Protocol):
    """What runs the success-detection prompt's two answers."""

    def task_completed(self) -> object: ...

    def task_failed(self) -> object: ...


@dataclass(frozen=True)
class Param:
    """One documented parameter: its name and its type as the prompt writes it."""

    name: str
    type: str


@dataclass(frozen=True)
class Tool(Generic[Impl]):
    """One function the model may call.

    name: what the model calls. doc: what it does, as the prompt's API section says it
    (line breaks kept). handler: the method of an implementation (an Impl) that runs it.
    params: its documented parameters, in order. returns: its return type as written.
    tag: the action tag that calls it in the numbers output mode (None: no tag).
    """

    name: str
    doc: str
    handler: Callable[[Impl], Callable[..., Any]]
    params: tuple[Param, ...] = ()
    returns: str = "None"
    tag: ActionTag | None = None

    def __post_init__(self) -> None:
        if not self.name.isidentifier():
            raise ValueError(f"a tool's name must be a Python identifier; got {self.name!r}")
        if not self.doc.strip():
            raise ValueError(f"tool {self.name} has no documentation; the prompt describes it")

    @property
    def signature(self) -> str:
        """name(params) -> returns, as the prompt lists it."""
        params = ", ".join(f"{p.name}: {p.type}" for p in self.params)
        return f"{self.name}({params}) -> {self.returns}"

    def describe(self, number: int) -> str:
        """The tool's numbered entry of an API section: the signature, then the doc."""
        doc = inspect.cleandoc(self.doc)
        body = "\n".join(f"   {line}" for line in doc.splitlines() if line.strip())
        return f"{number}. {self.signature}\n{body}"

    def bind(self, impl: Impl) -> Callable[..., Any]:
        """impl's handler of this tool, taking the documented arguments (by position or by
        their names) and passing them on by position; other arguments are a TypeError
        naming the documented form."""
        handler = self.handler(impl)
        documented = inspect.Signature(
            [
                inspect.Parameter(p.name, inspect.Parameter.POSITIONAL_OR_KEYWORD)
                for p in self.params
            ]
        )

        def call(*args: Any, **kwargs: Any) -> Any:
            try:
                bound = documented.bind(*args, **kwargs)
            except TypeError as exc:
                raise TypeError(f"{self.signature}: {exc}") from None
            return handler(*bound.args)

        return call


def bind(tools: Iterable[Tool[Impl]], impl: Impl) -> dict[str, Callable[..., Any]]:
    """impl's handlers of tools by the names the model calls (what a sandbox proxies),
    each taking the arguments its tool documents."""
    return {tool.name: tool.bind(impl) for tool in tools}


def render_api(tools: Sequence[Tool[Any]]) -> str:
    """The API section body for tools, numbered from 1."""
    return "\n".join(tool.describe(i) for i, tool in enumerate(tools, 1))


DETECT_OBJECT: Tool[RobotApi] = Tool(
    name="detect_object",
    params=(Param("object_or_object_part", "str"),),
    doc="""
    Print the position, orientation and dimensions of every instance of an object or
    of an object part found in the scene, in metres and radians. When several objects
    or parts are needed, call it once for each of them, all before executing any
    trajectory. Returns nothing.
    """,
    handler=lambda api: api.detect_object,
    tag="detect",
)
DETECT_WHOLE_OBJECT: Tool[RobotApi] = Tool(
    name=DETECT_OBJECT.name,
    params=(Param("object", "str"),),
    doc="""
    Print the position, orientation and dimensions of every instance of an object
    found in the scene, in metres and radians. When several objects are needed, call
    it once for each of them, all before executing any trajectory. Returns nothing.
    """,
    handler=DETECT_OBJECT.handler,
    tag=DETECT_OBJECT.tag,
)
"""detect_object as a prompt without object parts (spec ID P1 removed) documents it."""
EXECUTE_TRAJECTORY: Tool[RobotApi] = Tool(
    name="execute_trajectory",
    params=(Param("trajectory", "list[list[float]]"),),
    doc="Move the end effector through the poses of trajectory, in order. Returns nothing.",
    handler=lambda api: api.execute_trajectory,
)
OPEN_GRIPPER: Tool[RobotApi] = Tool(
    name="open_gripper",
    doc="Open the gripper. Returns nothing.",
    handler=lambda api: api.open_gripper,
)
CLOSE_GRIPPER: Tool[RobotApi] = Tool(
    name="close_gripper",
    doc="Close the gripper. Returns nothing.",
    handler=lambda api: api.close_gripper,
)
TASK_COMPLETED: Tool[RobotApi] = Tool(
    name="task_completed",
    doc="""
    Say that the task is done; call it only once the task has been carried out.
    Returns nothing.
    """,
    handler=lambda api: api.task_completed,
    tag="task_completed",
)

MAIN_TOOLS: tuple[Tool[RobotApi], ...] = (
    DETECT_OBJECT,
    EXECUTE_TRAJECTORY,
    OPEN_GRIPPER,
    CLOSE_GRIPPER,
    TASK_COMPLETED,
)
"""The tools of the main prompt, in the order the prompt lists them."""

JUDGE_COMPLETED: Tool[VerdictApi] = Tool(
    name="task_completed",
    doc="""
    Declare the task finished once every planned step has run; the result is then
    checked. When judging an attempt, call it to say the task succeeded. Returns nothing.
    """,
    handler=lambda api: api.task_completed,
)
JUDGE_FAILED: Tool[VerdictApi] = Tool(
    name="task_failed",
    doc="When judging an attempt, call it to say the task was not achieved. Returns nothing.",
    handler=lambda api: api.task_failed,
)
SUCCESS_TOOLS: tuple[Tool[VerdictApi], ...] = (JUDGE_COMPLETED, JUDGE_FAILED)
"""The two answers of the success-detection prompt."""
