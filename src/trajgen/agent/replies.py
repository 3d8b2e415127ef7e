"""Reading a model's reply: python code blocks, <trajectory> number blocks and the
numbers mode's action tags (<detect>name</detect>, <task_completed/>), in order.

A reply is untrusted text of any shape: every reader here runs in time linear in its
input (plain searches and scans, no backtracking regular expressions), and every input
has a cap (REPLY_LIMITS) whose message to the model names the limit.
"""

from __future__ import annotations

import ast
import re
from dataclasses import dataclass
from typing import Literal

from trajgen.errors import HarnessError, ModelCodeError
from trajgen.prompts import ActionTag
from trajgen.text import capped

__all__ = [
    "REPLY_LIMITS",
    "ReplyLimits",
    "ReplyPart",
    "TrajectoryParseError",
    "cap_reply",
    "parse_number_trajectory",
    "split_reply",
]


@dataclass(frozen=True)
class ReplyLimits:
    """The caps on what the host reads of a reply.

    reply_chars: chars of a reply that are read (the rest is cut with a marker the model
    sees in its own message). guess_chars: a bare ``` block longer than this is not
    parsed to guess whether it is Python (it is not run). poses: poses a <trajectory>
    block may list. digits: digits one number of a <trajectory> block may have.
    """

    reply_chars: int = 100_000
    guess_chars: int = 50_000
    poses: int = 5_000
    digits: int = 24


REPLY_LIMITS = ReplyLimits()

# Literal alternatives only: each search is linear in the text it passes over.
_OPENING = re.compile(r"```|<trajectory>|<detect>|<task_completed", re.IGNORECASE)
_TRAJ_END = re.compile(r"</trajectory>", re.IGNORECASE)
_DETECT_END = re.compile(r"</detect>", re.IGNORECASE)
_DONE_END = "</task_completed>"
_PYTHON_INFO = ("", "python", "py")

PartKind = Literal["code", "trajectory"] | ActionTag
"""A ```python block, a <trajectory> block, or an action tag (the tool with that tag)."""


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


class TrajectoryParseError(ModelCodeError, ValueError):
    """A <trajectory> block that is not a list of numeric poses; the message is for the model."""


def cap_reply(reply: str, limits: ReplyLimits = REPLY_LIMITS) -> str:
    """reply cut to limits.reply_chars, with a marker naming the limit where it was cut."""
    limit = limits.reply_chars
    return capped(reply, limit, f"a reply is read up to {limit} characters")[0]


class _Next:
    """The next match of a pattern at or after a position, searched again only once
    the position has passed the last match (so a scan never passes over the same text
    twice). -1: none left."""

    def __init__(self, text: str, find: re.Pattern[str] | str) -> None:
        self.text = text
        self.find = find
        self.at = -2  # not searched yet
        self.after = 0

    def __call__(self, pos: int) -> int:
        if self.at == -1 and pos >= self.after:
            return -1
        if self.at < pos:
            self.after = pos
            if isinstance(self.find, str):
                self.at = self.text.find(self.find, pos)
            else:
                m = self.find.search(self.text, pos)
                self.at = -1 if m is None else m.start()
        return self.at


def _ws_end(text: str, i: int) -> int:
    n = len(text)
    while i < n and text[i].isspace():
        i += 1
    return i


def split_reply(
    reply: str, *, code: bool = True, trajectories: bool = False, actions: bool = False
) -> list[ReplyPart]:
    """The executable parts of a reply in the order they appear.

    code: collect ```python blocks (a bare ``` block counts as python only when it
    parses as Python; a block fenced as another language is skipped whole).
    trajectories: collect <trajectory> blocks. actions: collect <detect>...</detect>
    and <task_completed/> tags. A construct inside another (a tag in a code block, a
    fence inside a <trajectory> block) is part of the outer one. Linear in len(reply).
    """
    scan = _Scan(reply, code=code, trajectories=trajectories, actions=actions)
    pos = 0
    while (m := _OPENING.search(reply, pos)) is not None:
        pos = scan.token(m.group(0).lower(), m.start(), m.end())
    return scan.parts


class _Scan:
    """One pass over a reply: each opening token read by its own method, which returns
    where the scan goes on (after the construct, or just after the token when it was
    not one), and adds the part it found."""

    def __init__(self, reply: str, *, code: bool, trajectories: bool, actions: bool) -> None:
        self.reply = reply
        self.code, self.trajectories, self.actions = code, trajectories, actions
        self.parts: list[ReplyPart] = []
        self.newline = _Next(reply, "\n")
        self.fence = _Next(reply, "```")
        self.traj_end = _Next(reply, _TRAJ_END)
        self.detect_end = _Next(reply, _DETECT_END)

    def token(self, token: str, start: int, pos: int) -> int:
        if token == "```":
            return self.fenced(start, pos)
        if token == "<trajectory>":
            return self.trajectory(start, pos) if self.trajectories else pos
        if not self.actions:
            return pos
        if token == "<detect>":
            return self.detect(start, pos)
        return self.completed(start, pos)

    def fenced(self, start: int, pos: int) -> int:
        reply = self.reply
        nl = self.newline(pos)
        if nl == -1:
            return pos
        info = _fence_info(reply, pos, nl)
        if info is None:
            return pos  # backticks in prose, not a fence
        close = self.fence(nl + 1)
        end = len(reply) if close == -1 else close
        body = reply[nl + 1 : end].strip("\n")
        wanted = info in _PYTHON_INFO and self.code and body.strip()
        if wanted and (info or _is_python(body)):
            self.parts.append(ReplyPart("code", body, start))
        return end if close == -1 else close + 3

    def trajectory(self, start: int, pos: int) -> int:
        close = self.traj_end(pos)
        end = len(self.reply) if close == -1 else close
        body = _strip_inner_fence(self.reply[pos:end].strip())
        self.parts.append(ReplyPart("trajectory", body, start))
        return end if close == -1 else close + len("</trajectory>")

    def detect(self, start: int, pos: int) -> int:
        """<detect>query</detect>, or the query up to the end of its line."""
        nl, close = self.newline(pos), self.detect_end(pos)
        if close != -1 and (nl == -1 or close < nl):
            end, after = close, close + len("</detect>")
        elif nl != -1:
            end, after = nl, nl + 1
        else:
            end = after = len(self.reply)
        query = self.reply[pos:end].strip().strip("'\"` ")
        self.parts.append(ReplyPart("detect", query, start))
        return after

    def completed(self, start: int, pos: int) -> int:
        """<task_completed/> (or <task_completed>, with an optional </task_completed>)."""
        reply = self.reply
        i = _ws_end(reply, pos)
        if reply.startswith("/>", i):
            i += 2
        elif reply.startswith(">", i):
            i += 1
        else:
            return pos  # "<task_completed" without its ">": text
        j = _ws_end(reply, i)
        if reply[j : j + len(_DONE_END)].lower() == _DONE_END:
            i = j + len(_DONE_END)
        self.parts.append(ReplyPart("task_completed", "", start))
        return i


def _fence_info(reply: str, i: int, nl: int) -> str | None:
    """The language word of a fence line reply[i:nl] ("" for a bare fence), lowercased;
    None when the line is not a fence (backticks in prose). Scans only up to the first
    character that cannot be part of a fence line."""
    while i < nl and reply[i] in " \t":
        i += 1
    j = i
    while j < nl and j - i <= 32 and (reply[j].isalnum() or reply[j] in "_-+.#"):
        j += 1
    word = reply[i:j]
    while j < nl and reply[j] in " \t":
        j += 1
    return word.lower() if j == nl else None


def _strip_inner_fence(body: str) -> str:
    """A <trajectory> block's numbers without a ```fence the model put around them."""
    if body.startswith("```"):
        i = 3
        while i < len(body) and body[i].isascii() and body[i].isalpha():
            i += 1
        while i < len(body) and body[i] in " \t":
            i += 1
        if i < len(body) and body[i] == "\n":
            i += 1
        body = body[i:]
    if body.endswith("```"):
        body = body[:-3].removesuffix("\n")
    return body.strip()


def _is_python(text: str, limits: ReplyLimits = REPLY_LIMITS) -> bool:
    """Whether a bare block parses as Python (one longer than limits.guess_chars: no)."""
    if len(text) > limits.guess_chars:
        return False
    try:
        ast.parse(text)
    except (SyntaxError, ValueError, MemoryError, RecursionError, OverflowError):
        return False
    return True


# ---- the numbers of a <trajectory> block ------------------------------------------------

_TOKEN = re.compile(r"[\[\](),]|[^\s\[\](),]+")
_NUMBER = re.compile(r"[-+]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][-+]?[0-9]+)?")
_OPEN = {"[": "]", "(": ")"}


class _NotNumber:
    """An atom of a block that is not a number (a name, a string, True)."""

    def __init__(self, text: str) -> None:
        self.text = text

    def __repr__(self) -> str:
        return self.text if len(self.text) <= 40 else self.text[:40] + "..."


_Value = float | _NotNumber | list["_Value"]


class _UnreadableError(HarnessError):
    pass


def _sequence(text: str, limits: ReplyLimits) -> _Value:
    """text read as a Python literal would be: one item, or comma-separated items as a
    list. Items: numbers, other atoms, and [...] / (...) groups of items."""
    stack: list[list[_Value]] = [[]]
    closers: list[str] = []
    expect_item = True  # after an opening bracket or a comma
    count = 0
    for m in _TOKEN.finditer(text):
        tok = m.group(0)
        if tok in _OPEN:
            if not expect_item or len(stack) > 3:
                raise _UnreadableError
            stack.append([])
            closers.append(_OPEN[tok])
            continue
        if tok in ")]":
            if not closers or closers.pop() != tok:
                raise _UnreadableError
            group = stack.pop()
            stack[-1].append(group)
            count += len(stack) == 2
            if count > limits.poses:
                raise TrajectoryParseError(
                    f"the <trajectory> block lists more than {limits.poses} poses; at most "
                    f"{limits.poses} are read"
                )
            expect_item = False
            continue
        if tok == ",":
            if expect_item:
                raise _UnreadableError
            expect_item = True
            continue
        if not expect_item:
            raise _UnreadableError
        stack[-1].append(_atom(tok, limits))
        expect_item = False
    if closers or len(stack) != 1 or not stack[0]:
        raise _UnreadableError
    items = stack[0]
    trailing_comma = expect_item
    return items[0] if len(items) == 1 and not trailing_comma else list(items)


def _atom(tok: str, limits: ReplyLimits) -> float | _NotNumber:
    if _NUMBER.fullmatch(tok) is None:
        return _NotNumber(tok)
    digits = sum(c.isdigit() for c in tok)
    if digits > limits.digits:
        raise TrajectoryParseError(
            f"a number of the <trajectory> block has {digits} digits; at most "
            f"{limits.digits} are read"
        )
    return float(tok)


def parse_number_trajectory(
    text: str, width: int = 4, limits: ReplyLimits = REPLY_LIMITS
) -> list[list[float]]:
    """Parse the numbers of a <trajectory> block: a list of [x, y, z, yaw(, gripper)] poses.

    Accepts a Python/JSON list literal of lists, or one pose per line; at most
    limits.poses poses and limits.digits digits per number. Raises TrajectoryParseError
    with a message that says what the format must be. Linear in len(text).
    """
    fmt = (
        f"a list of poses, each [x, y, z, yaw{', gripper' if width == 5 else ''}] in metres "
        "and radians, e.g. [[0.1, 0.4, 0.2, 0.0], [0.1, 0.4, 0.15, 0.0]], with no code or "
        "variable names"
    )
    body = text.strip()
    if not body:
        raise TrajectoryParseError(f"the <trajectory> block is empty; it must hold {fmt}")
    value: _Value
    try:
        value = _sequence(body, limits)
    except _UnreadableError:
        lines = [ln.strip().rstrip(",") for ln in body.splitlines() if ln.strip()]
        try:
            value = [_sequence(ln, limits) for ln in lines]
        except _UnreadableError:
            raise TrajectoryParseError(
                f"could not read the <trajectory> block as numbers; it must hold {fmt}"
            ) from None
    if not isinstance(value, list) or not value:
        raise TrajectoryParseError(f"the <trajectory> block must hold {fmt}")
    if len(value) > limits.poses:
        raise TrajectoryParseError(
            f"the <trajectory> block lists {len(value)} poses; at most {limits.poses} are read"
        )
    poses: list[list[float]] = []
    for i, pose in enumerate(value):
        if not isinstance(pose, list) or len(pose) != width:
            raise TrajectoryParseError(f"pose {i} is {_short(pose)}; the block must hold {fmt}")
        numbers = [v for v in pose if isinstance(v, float)]
        if len(numbers) != width:
            raise TrajectoryParseError(f"pose {i} has a value that is not a number; {fmt}")
        poses.append(numbers)
    return poses


def _short(value: _Value) -> str:
    """value as the model wrote it, at most about 60 characters."""
    if not isinstance(value, list):
        return repr(value)
    shown = ", ".join(_short(v) for v in value[:6])
    more = ", ..." if len(value) > 6 else ""
    text = f"[{shown}{more}]"
    return text if len(text) <= 60 else text[:60] + "...]"
