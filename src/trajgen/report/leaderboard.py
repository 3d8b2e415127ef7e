"""Leaderboards: per experiment, each model's success rate (95% Wilson interval) and
exact McNemar tests between any two of them on the episodes they share (same task,
trial and seed), with what the paper reports for that experiment as a reference row.

A scripted reference or control never counts as a model: its episodes are counted apart.
Names come from others' databases: they are data (escaped in HTML, control characters
shown as escapes in text).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from itertools import combinations
from pathlib import Path

from trajgen.bench.presets import BENCH_PRESETS
from trajgen.bench.rows import EpisodeRow, not_run
from trajgen.report.labels import readable_variant
from trajgen.report.stats import Rate, mcnemar_exact, rate
from trajgen.report.tables import Cell, Table
from trajgen.report.templating import render
from trajgen.text import shown

__all__ = [
    "Board",
    "Entrant",
    "Pairing",
    "Sourced",
    "boards",
    "boards_text",
    "write_leaderboard_html",
]


@dataclass(frozen=True)
class Sourced:
    """An episode row and the name of the pack (or database) it came from."""

    source: str
    row: EpisodeRow


@dataclass(frozen=True)
class Entrant:
    """One model's variant in an experiment. label: its variant as people read it (with
    its source when two sources hold the same variant). success: ground-truth successes
    of the episodes that ran (bench.rows.not_run ones are left out). outcomes: (task,
    trial, seed) -> succeeded."""

    label: str
    llm: str
    success: Rate
    outcomes: dict[tuple[str, int, int], bool]


@dataclass(frozen=True)
class Pairing:
    """Two entrants on their shared episodes: n pairs; only_a, only_b: pairs only the
    first (only the second) succeeded in; p: the exact McNemar two-sided p-value."""

    a: str
    b: str
    n: int
    both: int
    only_a: int
    only_b: int
    p: float


@dataclass(frozen=True)
class Board:
    """One experiment's leaderboard. paper: what the paper reports for it (its preset's
    figure), None for an experiment that is no preset. stand_ins: scripted-reference and
    control episodes left out."""

    experiment: str
    entrants: tuple[Entrant, ...]
    pairings: tuple[Pairing, ...]
    paper: str | None
    stand_ins: int
    sources: tuple[str, ...]


def _one_line(text: str) -> str:
    return shown(text).replace("\n", "\\n")


def _entrants(rows: Sequence[Sourced]) -> tuple[Entrant, ...]:
    by_variant: dict[str, set[str]] = {}
    for s in rows:
        by_variant.setdefault(s.row.variant, set()).add(s.source)
    groups: dict[str, list[Sourced]] = {}
    for s in rows:
        label = readable_variant(s.row.variant)
        if len(by_variant[s.row.variant]) > 1:
            label = f"{label} [{s.source}]"
        groups.setdefault(label, []).append(s)
    made = []
    for label, members in groups.items():
        ran = [m.row for m in members if not not_run(m.row)]
        outcomes = {(r.task_id, r.trial, r.seed): r.success_ground_truth is True for r in ran}
        k = sum(outcomes.values())
        made.append(Entrant(label, members[0].row.llm, rate(k, len(outcomes)), outcomes))
    return tuple(sorted(made, key=lambda e: (-(e.success.value or 0.0), e.label)))


def _pairing(a: Entrant, b: Entrant) -> Pairing | None:
    shared = sorted(set(a.outcomes) & set(b.outcomes))
    if not shared:
        return None
    both = sum(a.outcomes[k] and b.outcomes[k] for k in shared)
    only_a = sum(a.outcomes[k] and not b.outcomes[k] for k in shared)
    only_b = sum(b.outcomes[k] and not a.outcomes[k] for k in shared)
    return Pairing(
        a.label, b.label, len(shared), both, only_a, only_b, mcnemar_exact(only_a, only_b)
    )


def boards(rows: Sequence[Sourced]) -> tuple[Board, ...]:
    """One Board per experiment of rows (in first-seen order)."""
    made = []
    for experiment in dict.fromkeys(s.row.experiment for s in rows):
        mine = [s for s in rows if s.row.experiment == experiment]
        models = [s for s in mine if not s.row.scripted_reference]
        entrants = _entrants(models)
        pairs = (_pairing(a, b) for a, b in combinations(entrants, 2))
        preset = BENCH_PRESETS.get(experiment)
        made.append(
            Board(
                experiment=experiment,
                entrants=entrants,
                pairings=tuple(p for p in pairs if p is not None),
                paper=preset.paper if preset is not None and preset.paper else None,
                stand_ins=len(mine) - len(models),
                sources=tuple(dict.fromkeys(s.source for s in mine)),
            )
        )
    return tuple(made)


def _p_text(p: float) -> str:
    return "1" if p == 1.0 else f"{p:.3g}"


def success_table(board: Board) -> Table:
    """The board's entrants, best first, and the paper's row."""
    rows = [(Cell(e.label), Cell(e.llm), Cell(e.success.text())) for e in board.entrants]
    if board.paper is not None:
        rows.append((Cell("the paper (reported)"), Cell("-"), Cell(board.paper)))
    note = "k/n ground-truth successes, [95% Wilson interval] in %, over the episodes that ran." + (
        f" {board.stand_ins} scripted-reference or control episodes are not counted."
        if board.stand_ins
        else ""
    )
    return Table(
        f"leaderboard-{board.experiment}",
        f"Experiment {board.experiment}: success",
        ("variant", "model", "success"),
        tuple(rows),
        note,
    )


def pairs_table(board: Board) -> Table | None:
    """Exact McNemar tests between any two entrants on their shared episodes."""
    if not board.pairings:
        return None
    rows = tuple(
        (
            Cell(p.a),
            Cell(p.b),
            Cell(str(p.n)),
            Cell(str(p.both)),
            Cell(str(p.only_a)),
            Cell(str(p.only_b)),
            Cell(_p_text(p.p)),
        )
        for p in board.pairings
    )
    return Table(
        f"mcnemar-{board.experiment}",
        f"Experiment {board.experiment}: paired comparisons",
        ("A", "B", "pairs", "both", "only A", "only B", "p (exact McNemar)"),
        rows,
        "Pairs: episodes both ran on the same task, trial and seed. p: two-sided exact "
        "McNemar test of the pairs only one of them succeeded in.",
    )


def _table_text(table: Table) -> list[str]:
    cells = [list(table.columns), *([c.text for c in row] for row in table.rows)]
    cells = [[_one_line(c) for c in row] for row in cells]
    widths = [max(len(row[i]) for row in cells) for i in range(len(table.columns))]
    lines = [table.title]
    for n, row in enumerate(cells):
        lines.append("  ".join(c.ljust(w) for c, w in zip(row, widths, strict=True)).rstrip())
        if n == 0:
            lines.append("  ".join("-" * w for w in widths))
    lines.append(table.note)
    return lines


def boards_text(made: Sequence[Board]) -> str:
    """The boards as plain text tables (no markup; names shown with escapes)."""
    lines: list[str] = []
    for board in made:
        lines += [f"sources: {', '.join(_one_line(s) for s in board.sources)}"]
        lines += _table_text(success_table(board))
        pairs = pairs_table(board)
        lines += [""] + (_table_text(pairs) if pairs else ["(no two models share episodes)"])
        lines.append("")
    return "\n".join(lines)


def write_leaderboard_html(made: Sequence[Board], out: Path) -> Path:
    """The boards as one HTML page (out, a file), styled and escaped as the report is."""
    out.parent.mkdir(parents=True, exist_ok=True)
    tables = [(b, success_table(b), pairs_table(b)) for b in made]
    out.write_text(render("leaderboard.html.j2", boards=tables), encoding="utf-8")
    return out
