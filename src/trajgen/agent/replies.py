"""Reading a model's reply: python code blocks and <trajectory> number blocks, in order."""

from __future__ import annotations

import ast
import re
from dataclasses import dataclass
from typing import Literal

__all__ = ["ReplyPart", "TrajectoryParseError", "parse_number_trajectory", "split_reply"]

_FENCE = re.compile(r"```[ \t]*(python|py)?[ \t]*\n(.*?)(?:```|\Z)", re.DOTALL | re.IGNORECASE)
_TRAJ = re.compile(r"<trajectory>(.*?)(?:</trajectory>|\Z)", re.DOTALL | re.IGNORECASE)


@dataclass(frozen=True)
class ReplyPart:
    """One executable piece of a reply.

    kind: "code" for a ```python block, "trajectory" for a <trajectory> block.
    text: the block's contents. start: character offset in the reply.
    """

    kind: Literal["code", "trajectory"]
    text: str
    start: int


class TrajectoryParseError(ValueError):
    """A <trajectory> block that is not a list of numeric poses; the message is for the model."""


def split_reply(reply: str, *, code: bool = True, trajectories: bool = False) -> list[ReplyPart]:
    """The executable parts of a reply in the order they appear.

    code: collect ```python blocks (a bare ``` block counts as python only when
    it parses as Python). trajectories: collect <trajectory> blocks that are
    outside code blocks.
    """
    parts: list[ReplyPart] = []
    fenced: list[tuple[int, int]] = []
    for m in _FENCE.finditer(reply):
        fenced.append((m.start(), m.end()))
        body = m.group(2).strip("\n")
        if not code or not body.strip():
            continue
        if m.group(1) is None and not _is_python(body):
            continue
        parts.append(ReplyPart("code", body, m.start()))
    if trajectories:
        for m in _TRAJ.finditer(reply):
            if any(a <= m.start() < b for a, b in fenced):
                continue
            parts.append(ReplyPart("trajectory", m.group(1).strip(), m.start()))
    parts.sort(key=lambda p: p.start)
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
