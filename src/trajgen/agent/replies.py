"""Reading a model's reply: python code blocks, <trajectory> number blocks and the
numbers mode's action tags (<detect>name</detect>, <task_completed/>), in order."""

from __future__ import annotations

import ast
import re
from dataclasses import dataclass
from typing import Literal

__all__ = [
    "ACTION_FUNCTIONS",
    "ReplyPart",
    "TrajectoryParseError",
    "parse_number_trajectory",
    "split_reply",
]

_FENCE = re.compile(r"```[ \t]*(python|py)?[ \t]*\n(.*?)(?:```|\Z)", re.DOTALL | re.IGNORECASE)
_TRAJ = re.compile(r"<trajectory>(.*?)(?:</trajectory>|\Z)", re.DOTALL | re.IGNORECASE)
_DETECT = re.compile(r"<detect>(.*?)(?:</detect>|\n|\Z)", re.IGNORECASE)
_DONE = re.compile(r"<task_completed\s*/?>(?:\s*</task_completed>)?", re.IGNORECASE)
_OPENING = re.compile(r"```|<trajectory>|<detect>|<task_completed\s*/?>", re.IGNORECASE)
_INNER_FENCE = re.compile(r"^```[a-z]*[ \t]*\n?|\n?```$", re.IGNORECASE)

PartKind = Literal["code", "trajectory", "detect", "task_completed"]

ACTION_FUNCTIONS: dict[PartKind, str] = {
    "detect": "detect_object",
    "task_completed": "task_completed",
}
"""The function each action tag calls."""


@dataclass(frozen=True)
class ReplyPart:
    """One executable piece of a reply.

    kind: "code" for a ```python block, "trajectory" for a <trajectory> block, "detect"
    or "task_completed" for an action tag. text: the block's contents (the detect
    tag's query, "" for task_completed). start: character offset in the reply.
    """

    kind: PartKind
    text: str
    start: int


class TrajectoryParseError(ValueError):
    """A <trajectory> block that is not a list of numeric poses; the message is for the model."""


def split_reply(
    reply: str, *, code: bool = True, trajectories: bool = False, actions: bool = False
) -> list[ReplyPart]:
    """The executable parts of a reply in the order they appear.

    code: collect ```python blocks (a bare ``` block counts as python only when it
    parses as Python). trajectories: collect <trajectory> blocks. actions: collect
    <detect>...</detect> and <task_completed/> tags. A construct inside another (a tag
    in a code block, a fence inside a <trajectory> block) is part of the outer one.
    """
    parts: list[ReplyPart] = []
    pos = 0
    while (m := _OPENING.search(reply, pos)) is not None:
        token = m.group(0).lower()
        start = m.start()
        pos = m.end()
        if token == "```":
            fence = _FENCE.match(reply, start)
            if fence is None:
                continue
            pos = fence.end()
            body = fence.group(2).strip("\n")
            if code and body.strip() and (fence.group(1) is not None or _is_python(body)):
                parts.append(ReplyPart("code", body, start))
        elif token == "<trajectory>":
            if not trajectories:
                continue
            block = _TRAJ.match(reply, start)
            assert block is not None
            pos = block.end()
            body = _INNER_FENCE.sub("", block.group(1).strip()).strip()
            parts.append(ReplyPart("trajectory", body, start))
        elif not actions:
            continue
        elif token == "<detect>":
            tag = _DETECT.match(reply, start)
            assert tag is not None
            pos = tag.end()
            parts.append(ReplyPart("detect", tag.group(1).strip().strip("'\"` "), start))
        else:
            tag = _DONE.match(reply, start)
            assert tag is not None
            pos = tag.end()
            parts.append(ReplyPart("task_completed", "", start))
    return parts


def _is_python(text: str) -> bool:
    try:
        ast.parse(text)
    except SyntaxError:
        return False
    return True


def parse_number_trajectory(text: str, width: int = 4) -> list[list[float]]:
    """Parse the numbers of a <trajectory> block: a list of [x, y, z, yaw(, gripper)] poses.

    Accepts a Python/JSON list literal of lists, or one pose per line. Raises
    TrajectoryParseError with a message that says what the format must be.
    """
    fmt = (
        f"a list of poses, each [x, y, z, yaw{', gripper' if width == 5 else ''}] in metres "
        "and radians, e.g. [[0.1, 0.4, 0.2, 0.0], [0.1, 0.4, 0.15, 0.0]], with no code or "
        "variable names"
    )
    body = text.strip()
    if not body:
        raise TrajectoryParseError(f"the <trajectory> block is empty; it must hold {fmt}")
    try:
        value = ast.literal_eval(body)
    except (ValueError, SyntaxError, MemoryError, RecursionError):
        lines = [ln.strip().rstrip(",") for ln in body.splitlines() if ln.strip()]
        try:
            value = [ast.literal_eval(ln) for ln in lines]
        except (ValueError, SyntaxError, MemoryError, RecursionError):
            raise TrajectoryParseError(
                f"could not read the <trajectory> block as numbers; it must hold {fmt}"
            ) from None
    if isinstance(value, tuple):
        value = list(value)
    if not isinstance(value, list) or not value:
        raise TrajectoryParseError(f"the <trajectory> block must hold {fmt}")
    poses: list[list[float]] = []
    for i, pose in enumerate(value):
        if not isinstance(pose, list | tuple) or len(pose) != width:
            raise TrajectoryParseError(f"pose {i} is {pose!r}; the block must hold {fmt}")
        if not all(isinstance(v, int | float) and not isinstance(v, bool) for v in pose):
            raise TrajectoryParseError(f"pose {i} has a value that is not a number; {fmt}")
        poses.append([float(v) for v in pose])
    return poses
