"""What `trajgen kinds` and `trajgen checks` print."""

from __future__ import annotations

import dataclasses
import json

import typer
from rich.console import Console
from rich.table import Table

from trajgen.tasks.catalogue import PALETTE, check_infos, kind_summaries

__all__ = ["checks_command", "kinds_command"]


def kinds_command(*, json_out: bool) -> None:
    """Every object kind: names, size, parts, default colour, what moves, placement."""
    rows = kind_summaries()
    if json_out:
        for k in rows:
            typer.echo(json.dumps(dataclasses.asdict(k)))
        return
    table = Table(title=f"{len(rows)} object kinds (sizes in m: x, y extent and height)")
    table.add_column("kind", no_wrap=True)
    table.add_column("names in a scene")
    table.add_column("size", no_wrap=True)
    for column in ("parts", "colour", "moves", "placed"):
        table.add_column(column)
    for k in rows:
        x, y, h = k.size_m
        parts = ", ".join(k.parts) + (" (container)" if k.container else "")
        table.add_row(
            k.kind, ", ".join(k.names), f"{x:.2f} x {y:.2f} x {h:.2f}", parts.strip(),
            k.colour, "; ".join(k.moves) or "rigid", k.placement,
        )  # fmt: skip
    console = Console(highlight=False)
    console.print(table)
    console.print(
        f"Any kind takes a colour word in a scene ({', '.join(PALETTE)}), e.g. --scene "
        '"red apple, bowl, blue can"; a position as kind@x,y in m, e.g. "apple@0.1,0.5; bowl".'
    )


def checks_command(*, json_out: bool) -> None:
    """Every ready-made success check of trajgen.tasks.judge, with its criterion."""
    rows = check_infos()
    if json_out:
        for c in rows:
            typer.echo(json.dumps(dataclasses.asdict(c)))
        return
    console = Console(highlight=False)
    console.print(
        "Ready-made checks: from trajgen.tasks.judge import " + ", ".join(c.name for c in rows)
    )
    for c in rows:
        console.print(f"\n[bold]{c.signature}[/bold]\n  {c.criterion}")
