"""Help text as people expect it: plain metavars (INT, TEXT, PATH), none for switches,
docstrings as paragraphs, and a layout that reads at the terminal's width.

Typer labels every option with its Python type (`<bool>`, `<list[str]>`,
`<int range>`); tidy_command gives each option that has no metavar of its own the
plain upper-case word click itself would use, and switches none. Typer's panels put an
option's names, its short name, its `--no-` twin, its type and its help in columns that
share the width: at 80 columns the episode options' help gets about 18 characters. Below
RICH_HELP_MIN_COLUMNS the help is written plain instead: names, then the help in a
column of its own (on the next line when the names are long), the panels as sections.
"""

from __future__ import annotations

import inspect
import textwrap
from collections.abc import Iterator
from typing import Any

import typer

__all__ = [
    "HELP_MIN_WIDTH",
    "NAME_COLUMN",
    "RICH_HELP_MIN_COLUMNS",
    "paragraphs",
    "tidy_command",
    "write_plain_help",
]

_WORDS = {"int": "INT", "float": "FLOAT", "str": "TEXT", "path": "PATH", "bool": "BOOL"}

RICH_HELP_MIN_COLUMNS = 120
"""Characters: a terminal at least this wide gets typer's panels (at 120 columns they
leave the help of `run`, `chat` and `bench` about 46 characters; at 100, 27); a
narrower one, and any output without rich, the plain layout."""

NAME_COLUMN = 30
"""Characters: the widest option names that have their help beside them (click's
limit); longer names have their help on the next line."""

HELP_MIN_WIDTH = 40
"""Characters the plain layout keeps for the help column, narrowing the names column
below NAME_COLUMN on a narrow terminal."""

_INDENT = 2
_GAP = 2


def paragraphs(text: str) -> list[str]:
    """text's paragraphs (separated by blank lines), each on one line."""
    return [" ".join(p.split()) for p in inspect.cleandoc(text).split("\n\n") if p.strip()]


def _tidy_param(param: Any) -> None:
    kind = getattr(param, "param_type_name", "")
    if param.metavar or kind not in ("option", "argument"):
        return
    if kind == "argument":  # typer shows an argument's type whatever its metavar
        word = _word(param)
        param.display_type_rich = lambda ctx: word
        return
    if param.is_flag:
        param.metavar = " "
        return
    param.metavar = _word(param)


def _word(param: Any) -> str:
    name = str(param.bare_type()).lower()
    return _WORDS.get(name.removeprefix("list[").removesuffix("]"), "VALUE")


def _rich_fits() -> bool:
    """Whether typer writes rich help here and the terminal is wide enough for it."""
    from typer import core, rich_utils

    if not core.HAS_RICH:
        return False
    from rich.console import Console

    return Console(width=rich_utils.MAX_WIDTH).width >= RICH_HELP_MIN_COLUMNS


def _wrap(text: str, width: int) -> list[str]:
    """text in lines of at most width characters, broken only between words (a word
    longer than width stays whole)."""
    return textwrap.wrap(text, width, break_long_words=False, break_on_hyphens=False) or [""]


def _write_rows(formatter: Any, rows: list[tuple[str, str]]) -> None:
    """(names, help) rows: the names, then the help wrapped in a column of its own,
    beside the names when they fit in the names column, else from the next line."""
    widest = max(len(names) for names, _ in rows)
    room = formatter.width - _INDENT - _GAP - HELP_MIN_WIDTH
    column = max(min(widest, NAME_COLUMN, room), 8)
    width = max(formatter.width - _INDENT - column - _GAP, HELP_MIN_WIDTH)
    pad = " " * (_INDENT + column + _GAP)
    for names, help_text in rows:
        lines = _wrap(help_text, width)
        if len(names) > column:
            formatter.write(f"{'':{_INDENT}}{names}\n")
        else:
            first = lines.pop(0)
            formatter.write(f"{'':{_INDENT}}{names:{column}}{'':{_GAP}}{first}".rstrip() + "\n")
        for line in lines:
            formatter.write(f"{pad}{line}\n")


def _sections(command: Any, ctx: typer.Context) -> Iterator[tuple[str, list[tuple[str, str]]]]:
    """(title, rows) of the command's arguments and options, grouped by their help panel
    in typer's order: arguments first, each kind's default panel first."""
    panels: dict[tuple[int, str], list[tuple[str, str]]] = {}
    for param in command.get_params(ctx):
        record = param.get_help_record(ctx)
        if record is None:
            continue
        is_argument = param.param_type_name == "argument"
        default = "Arguments" if is_argument else "Options"
        title = getattr(param, "rich_help_panel", None) or default
        panels.setdefault((0 if is_argument else 1, title), []).append(record)
    for kind, default in ((0, "Arguments"), (1, "Options")):
        if (kind, default) in panels:
            yield default, panels[(kind, default)]
        for (k, title), rows in panels.items():
            if k == kind and title != default:
                yield title, rows


def _command_rows(group: Any, ctx: typer.Context) -> list[tuple[str, str]]:
    rows = []
    for name in group.list_commands(ctx):
        sub = group.get_command(ctx, name)
        if sub is None or sub.hidden:
            continue
        first = paragraphs(sub.short_help or sub.help or "")
        rows.append((name, first[0] if first else ""))
    return rows


def write_plain_help(command: Any, ctx: typer.Context, formatter: Any) -> None:
    """The command's help in the plain layout: usage, its docstring's paragraphs, then a
    section per help panel (and the commands of a group)."""
    if isinstance(ctx.obj, dict) or ctx.obj is None:
        from typer.core import MARKUP_MODE_KEY

        ctx.ensure_object(dict)[MARKUP_MODE_KEY] = None  # help records as plain text
    command.format_usage(ctx, formatter)
    for paragraph in paragraphs(command.help or ""):
        formatter.write_paragraph()
        for line in _wrap(paragraph, formatter.width - _INDENT):
            formatter.write(f"{'':{_INDENT}}{line}\n")
    sections = list(_sections(command, ctx))
    if hasattr(command, "list_commands") and (rows := _command_rows(command, ctx)):
        sections.append(("Commands", rows))
    for title, rows in sections:
        formatter.write_paragraph()
        formatter.write_heading(title)
        _write_rows(formatter, rows)
    command.format_epilog(ctx, formatter)


def tidy_command(command: Any) -> Any:
    """command (a click command as typer builds it) with every option's metavar tidied,
    its help text as paragraphs and its help written plain below RICH_HELP_MIN_COLUMNS,
    sub-commands too; returns it."""
    for param in command.params:
        _tidy_param(param)
    if command.help:
        command.help = "\n\n".join(paragraphs(command.help))
    make_help = command.get_help_option
    rich_help = command.format_help

    def help_option(ctx: Any) -> Any:
        option = make_help(ctx)
        if option is not None:
            _tidy_param(option)
        return option

    def format_help(ctx: typer.Context, formatter: Any) -> None:
        if _rich_fits():
            rich_help(ctx, formatter)
        else:
            write_plain_help(command, ctx, formatter)

    command.get_help_option = help_option
    command.format_help = format_help
    for sub in getattr(command, "commands", {}).values():
        tidy_command(sub)
    return command
