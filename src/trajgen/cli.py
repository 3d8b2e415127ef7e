"""The `trajgen` command."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Annotated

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


_DEMO_OUT = Path("out")


@app.command()
def demo(
    json_out: Annotated[
        bool, typer.Option("--json", help="Print one JSON line of results.")
    ] = False,
    out: Annotated[Path, typer.Option("--out", help="Directory for demo.mp4.")] = _DEMO_OUT,
) -> None:
    """A simulated Panda grasps a can among two distractors, lifts it 10 cm and holds it 1 s."""
    import json

    from trajgen.sim.demo import run_demo

    result = run_demo(out)
    if json_out:
        typer.echo(
            json.dumps(
                {
                    "lifted_m": round(result.lifted_m, 5),
                    "slip_m": round(result.slip_m, 5),
                    "video": str(result.video) if result.video else None,
                    "sim_time_s": round(result.sim_time_s, 3),
                    "wall_time_s": round(result.wall_time_s, 3),
                }
            )
        )
        return
    from rich.console import Console

    console = Console()
    for step in result.steps:
        console.print(f"[green]✓[/green] {step}")
    ok = result.lifted_m > 0.09
    verdict = "[bold green]lifted[/bold green]" if ok else "[bold red]not lifted[/bold red]"
    console.print(
        f"{verdict}: {result.lifted_m * 100:.2f} cm in {result.sim_time_s:.1f} s simulated, "
        f"{result.wall_time_s:.1f} s wall time"
    )


def main() -> None:
    app()
