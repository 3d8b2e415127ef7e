"""What `trajgen kinds`, `trajgen checks` and `trajgen robots` print."""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Sequence

import typer
from rich.console import Console
from rich.table import Table
from rich.text import Text

from trajgen.robots.catalog import ROBOTS
from trajgen.tasks.catalogue import PALETTE, check_infos, kind_summaries

__all__ = ["TABLE_MIN_COLUMNS", "checks_command", "kinds_command", "robots_command"]

TABLE_MIN_COLUMNS = 120
"""Characters: a terminal narrower than this gets each catalogue entry as lines of its
own (name, then "column: value") instead of a table squeezed into fragments."""


def _print_rows(
    console: Console, title: str, columns: Sequence[str], rows: Sequence[Sequence[str]]
) -> None:
    """rows (the first value of each names it) as a table on a wide terminal, else as one
    block of lines per row; every value is shown as text, never read as markup."""
    if console.width >= TABLE_MIN_COLUMNS:
        table = Table(title=title)
        for column in columns:
            table.add_column(column, no_wrap=column == columns[0])
        for row in rows:
            table.add_row(*(Text(v) for v in row))
        console.print(table)
        return
    console.print(Text(title, style="bold"))
    for name, *values in rows:
        console.print(Text(f"\n{name}", style="bold"))
        for column, value in zip(columns[1:], values, strict=True):
            console.print(Text(f"  {column}: {value}"))


def kinds_command(*, json_out: bool) -> None:
    """Every object kind: names, size, parts, default colour, what moves, placement."""
    rows = kind_summaries()
    if json_out:
        for k in rows:
            typer.echo(json.dumps(dataclasses.asdict(k)))
        return
    console = Console(highlight=False)
    table = []
    for k in rows:
        x, y, h = k.size_m
        parts = ", ".join(k.parts) + (" (container)" if k.container else "")
        table.append(
            (
                k.kind,
                ", ".join(k.names),
                f"{x:.2f} x {y:.2f} x {h:.2f}",
                parts.strip() or "-",
                k.colour,
                "; ".join(k.moves) or "rigid",
                k.placement,
            )
        )
    columns = ("kind", "names in a scene", "size", "parts", "colour", "moves", "placed")
    title = f"{len(rows)} object kinds (sizes in m: x, y extent and height)"
    _print_rows(console, title, columns, table)
    console.print(
        f"Any kind takes a colour word in a scene ({', '.join(PALETTE)}), e.g. --scene "
        '"red apple, bowl, blue can"; a position as kind@x,y in m, e.g. "apple@0.1,0.5; bowl".'
    )


def checks_command(*, json_out: bool) -> None:
    """Every ready-made success check of trajgen.tasks.criteria, with its criterion."""
    rows = check_infos()
    if json_out:
        for c in rows:
            typer.echo(json.dumps(dataclasses.asdict(c)))
        return
    console = Console(highlight=False)
    console.print(
        "Ready-made checks: from trajgen.tasks.criteria import " + ", ".join(c.name for c in rows)
    )
    for c in rows:
        console.print(Text(f"\n{c.signature}", style="bold"))
        console.print(Text(f"  {c.criterion}"))


def robots_command(*, json_out: bool) -> None:
    """Every catalogue robot: arm, gripper, opening, reach, where it runs, what it needs,
    and whether this installation can build it."""
    entries = sorted(ROBOTS.values(), key=lambda e: e.name)
    if json_out:
        for e in entries:
            row = {
                "name": e.name,
                "arm": e.arm,
                "gripper": e.gripper,
                "max_opening": e.max_opening,
                "reach": list(e.reach),
                "runs": e.runs,
                "needs": e.needs,
                "buildable": e.buildable,
            }
            typer.echo(json.dumps(row))
        return
    rows = []
    for e in entries:
        needs = e.needs or "-"
        if not e.buildable:
            needs += " (not buildable in this installation)"
        rows.append(
            (
                e.name,
                e.arm,
                e.gripper,
                f"{e.max_opening:.3f}",
                f"{e.reach[0]:.2f}-{e.reach[1]:.2f}",
                e.runs,
                needs,
            )
        )
    columns = ("name", "arm", "gripper", "opening", "reach", "runs", "needs")
    _print_rows(Console(highlight=False), f"{len(entries)} robots (--robot NAME; m)", columns, rows)
