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


def tidy_command(command: Any) -> Any:
    """command (a click command as typer builds it) with every option's metavar tidied,
    sub-commands too; returns it."""
    for param in command.params:
        _tidy_param(param)
    make_help = command.get_help_option

    def help_option(ctx: Any) -> Any:
        option = make_help(ctx)
        if option is not None:
            _tidy_param(option)
        return option

    command.get_help_option = help_option
    for sub in getattr(command, "commands", {}).values():
        tidy_command(sub)
    return command
