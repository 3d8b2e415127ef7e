"""Leaderboard figures from their definitions: the exact McNemar p-value against counting
every sign assignment of the discordant pairs and textbook values, the pairing of two
models on shared (task, trial, seed), stand-ins left out, the paper's row, and names from
other people's packs shown as data (escaped in text and HTML)."""

from __future__ import annotations

import itertools
from dataclasses import replace
from pathlib import Path

import pytest

from trajgen.bench.rows import EpisodeRow
from trajgen.report import mcnemar_exact
from trajgen.report.leaderboard import Sourced, boards, boards_text, write_leaderboard_html


def _by_enumeration(b: int, c: int) -> float:
    """Two-sided p from the definition: the share of the 2^n equally likely ways the n
    discordant pairs could have fallen whose smaller side is at most min(b, c), doubled."""
    n = b + c
    ways = list(itertools.product((0, 1), repeat=n))
    extreme = sum(1 for w in ways if sum(w) <= min(b, c))
    return min(1.0, 2 * extreme / len(ways)) if n else 1.0


@pytest.mark.parametrize(("b", "c"), [(0, 0), (1, 0), (3, 1), (1, 6), (5, 5), (0, 9), (7, 2)])
def test_mcnemar_exact_is_the_doubled_binomial_tail(b: int, c: int) -> None:
    assert mcnemar_exact(b, c) == pytest.approx(_by_enumeration(b, c), abs=1e-12)


def test_mcnemar_exact_textbook_values() -> None:
    assert mcnemar_exact(1, 6) == pytest.approx(0.125)  # 2 * 8 / 128
    assert mcnemar_exact(0, 10) == pytest.approx(2 / 1024)
    assert mcnemar_exact(2, 2) == 1.0


ROW = EpisodeRow(
    "cap-seen",
    "m:a|main|zero_shot|noreplan|ground-truth",
    "t0",
    0,
    0,
    "m:a",
    False,
    "zero_shot",
    "main",
    False,
    True,
    True,
    True,
    None,
    "model_judged_success",
    1,
    2,
    0,
    0,
    0,
    None,
    1.0,
    None,
    None,
    None,
    "r.json",
    None,
)


def _rows(llm: str, wins: list[bool], source: str = "p") -> list[Sourced]:
    return [
        Sourced(
            source,
            replace(ROW, llm=llm, variant=f"{llm}|main", task_id=f"t{i}", success_ground_truth=w),
        )
        for i, w in enumerate(wins)
    ]


def test_two_models_paired_on_shared_episodes_with_the_papers_row() -> None:
    a = _rows("m:a", [True, True, True, True, True, True, True, False])
    b = _rows("m:b", [False, False, False, False, False, False, True, True, True])  # t8 alone
    ref = [
        Sourced(
            "p", replace(ROW, llm="reference:t0", variant="reference|main", scripted_reference=True)
        )
    ]
    (board,) = boards([*a, *b, *ref])
    assert [e.llm for e in board.entrants] == ["m:a", "m:b"]
    assert (board.entrants[0].success.k, board.entrants[0].success.n) == (7, 8)
    (pair,) = board.pairings
    assert (pair.n, pair.both, pair.only_a, pair.only_b) == (8, 1, 6, 1)
    assert pair.p == pytest.approx(0.125)
    assert board.stand_ins == 1 and board.paper == "22.0% (CaP) vs 57.3% (zero-shot)"
    text = boards_text([board])
    assert "the paper (reported)" in text and "22.0% (CaP) vs 57.3% (zero-shot)" in text
    assert "1 scripted-reference or control episodes are not counted" in text
    assert "reference" not in text.split("paired comparisons")[1]


def test_names_from_packs_are_data(tmp_path: Path) -> None:
    rows = _rows("m:<script>alert(1)</script>", [True], source="\x1b[2Jevil")
    text = boards_text(boards(rows))
    assert "\x1b" not in text and "\\x1b[2Jevil" in text
    page = write_leaderboard_html(boards(rows), tmp_path / "b.html").read_text()
    assert "<script>alert" not in page and "&lt;script&gt;alert(1)&lt;/script&gt;" in page
