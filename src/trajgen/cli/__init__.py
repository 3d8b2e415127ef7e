"""The `trajgen` command line: the front door for a terminal.

app: the commands and their options (typer); options: the episode options generated from
trajgen.EpisodeSpec, and bench's own; help: help text as people expect it; commands and
bench: what `run` and `bench` do apart from parsing their options; chat: `trajgen chat`;
catalogue: what `kinds`, `checks` and `robots` print; demo: the world demo (`trajgen demo`).

Importing this package is light: the commands load when `main` runs.
"""

from __future__ import annotations

__all__ = ["main"]


def main() -> None:
    """The `trajgen` command (the console script and `python -m trajgen`)."""
    from trajgen.cli.app import main as run_app

    run_app()
