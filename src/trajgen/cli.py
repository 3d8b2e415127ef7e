"""The `trajgen` command."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("PYOPENGL_PLATFORM", "egl")

import typer

from trajgen import __version__

app = typer.Typer(
    help="Language models as zero-shot trajectory generators, in simulation.",
    no_args_is_help=True,
    add_completion=False,
)


@app.callback()
def _root() -> None:
    """Language models as zero-shot trajectory generators, in simulation."""


@app.command()
def version() -> None:
    """Print the trajgen version."""
    typer.echo(__version__)


def main() -> None:
    app()
