"""Help text as people expect it: plain metavars (INT, TEXT, PATH), none for switches.

Typer labels every option with its Python type (`<bool>`, `<list[str]>`,
`<int range>`); tidy_command gives each option that has no metavar of its own the
plain upper-case word click itself would use, and switches none.
"""

from __future__ import annotations

from typing import Any

__all__ = ["tidy_command"]

_WORDS = {"int": "INT", "float": "FLOAT", "str": "TEXT", "path": "PATH", "bool": "BOOL"}


def _tidy_param(param: Any) -> None:
    if getattr(param, "param_type_name", "") != "option" or param.metavar:
        return
    if param.is_flag:
        param.metavar = " "
        return
    name = str(param.bare_type()).lower()
    inner = name.removeprefix("list[").removesuffix("]")
    param.metavar = _WORDS.get(inner, "VALUE")


def tidy_command(command: Any) -> Any:
    """command (a click command as typer builds it) with every option's metavar tidied,
    sub-commands too; returns it."""
    for param in command.params:
        _tidy_param(param)
    for sub in getattr(command, "commands", {}).values():
        tidy_command(sub)
    return command
