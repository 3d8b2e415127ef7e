"""The rows of several packs (or results databases), for one leaderboard."""

from __future__ import annotations

import tempfile
from collections.abc import Sequence
from pathlib import Path

from trajgen.bench.store import read_rows
from trajgen.packs.make import PACK_SUFFIX
from trajgen.packs.verify import open_pack
from trajgen.report.leaderboard import Board, Sourced, boards

__all__ = ["pack_boards", "source_name"]


def source_name(path: Path) -> str:
    """A pack's (or database's) name as a leaderboard shows it: its file name without
    the suffix."""
    return path.name.removesuffix(PACK_SUFFIX).removesuffix(".db")


def pack_boards(paths: Sequence[Path]) -> tuple[Board, ...]:
    """The leaderboards of the packs at paths, each unpacked safely and checked against
    its manifest (a results database is read as it is). PackError for a pack that is
    unsafe or damaged."""
    rows: list[Sourced] = []
    named: dict[str, int] = {}
    for path in paths:
        name = source_name(path)
        named[name] = named.get(name, 0) + 1
        if named[name] > 1:  # two files of one name stay two sources
            name = f"{name} ({named[name]})"
        if path.suffix == ".db":
            rows += [Sourced(name, r) for r in read_rows(path)]
            continue
        with tempfile.TemporaryDirectory(prefix="trajgen-leaderboard-") as tmp:
            manifest = open_pack(path, Path(tmp))
            rows += [Sourced(name, r) for r in read_rows(Path(tmp) / manifest.database)]
    return boards(rows)
