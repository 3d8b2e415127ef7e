"""Tables from rows: confusion counts, success cells, failures, and the two populations."""

from __future__ import annotations

import csv
import io
from dataclasses import replace
from pathlib import Path

from conftest import synthetic
from trajgen.report import (
    Episode,
    build_report,
    confusion_counts,
    failure_table,
    split_populations,
    success_table,
    table_csv,
    table_markdown,
    tokens_table,
    verdict_matrix,
)


def _eps(rows: list) -> list[Episode]:  # type: ignore[type-arg]
    return [Episode(r, f"episodes/{i}.html") for i, r in enumerate(rows)]


def test_confusion_counts_every_combination() -> None:
    rows = synthetic(3, 5)  # 3 succeed, model says completed for all
    rows[0] = replace(rows[0], success_model=False)  # false failure
    rows[3] = replace(rows[3], success_model=False)  # true failure
    rows.append(replace(rows[1], trial=9, success_model=None))  # success, no verdict
    rows.append(replace(rows[1], trial=10, success_ground_truth=None, error_class="RuntimeError"))
    c = confusion_counts(rows)
    assert c["success", "completed"] == 2
    assert c["success", "failed"] == 1
    assert c["failure", "failed"] == 1
    assert c["failure", "completed"] == 1
    assert c["success", "no verdict"] == 1
    assert c["no ground truth", "completed"] == 1
    assert sum(c.values()) == len(rows)
    matrix = verdict_matrix(_eps(rows))
    cells = {r[0].text: [x.text for x in r[1:]] for r in matrix.rows}
    assert cells["ground truth: success"] == ["2", "1", "1"]
    assert cells["ground truth: failure"] == ["1", "1", "0"]
    assert len(matrix.rows[0][1].links) == 2  # each count links to its episodes


def test_success_table_cells_rates_and_links() -> None:
    rows = synthetic(3, 5, task_id="a") + synthetic(1, 4, task_id="b")
    rows += synthetic(5, 5, task_id="a", variant="other")
    table = success_table(_eps(rows))
    assert table.columns == ("task", "main", "other")
    by_task = {r[0].text: r for r in table.rows}
    assert by_task["a"][1].text == "60% (3/5) [23\u201388]"
    assert [lk.text for lk in by_task["a"][1].links] == ["0\u2713", "1\u2713", "2\u2713", "3\u2717",
                                                         "4\u2717"]  # fmt: skip
    assert by_task["b"][2].text == "-"  # no episode of "other" on b
    assert by_task["all tasks"][1].text.startswith("44% (4/9)")
    md = table_markdown(table)
    assert "| a | 60% (3/5) [23\u201388] [0\u2713](episodes/0.html)" in md
    parsed = list(csv.reader(io.StringIO(table_csv(table))))
    assert parsed[0] == ["task", "main", "other"] and parsed[1][0] == "a"


def test_failure_and_token_tables() -> None:
    rows = synthetic(1, 4) + [replace(r, trial=r.trial + 10, failure_category="detection")
                              for r in synthetic(0, 1)]  # fmt: skip
    table = failure_table(_eps(rows))
    cells = {r[0].text: r[1].text for r in table.rows}
    assert cells == {"gripper_pose": "3 (75%)", "detection": "1 (25%)", "failed episodes": "4"}
    # ours are assigned by rules, the paper's by people: said, and never set side by side
    assert "rule-based" in table.title and "not comparable" in table.note
    assert "48.3%" not in " ".join(c.text for r in table.rows for c in r)
    tokens = tokens_table(_eps(rows)).rows[0]
    assert [c.text for c in tokens[:5]] == ["main", "5", "5,000", "1,000", "1,500"]
    assert tokens[6].text == "$0.0500"


def test_reference_rows_never_enter_model_totals(tmp_path: Path) -> None:
    model = synthetic(1, 5, task_id="a")
    model[0] = replace(model[0], executable=False)  # so no model rate is 5/5
    free = {"cost_usd": None, "prompt_tokens": 0, "cached_tokens": 0, "completion_tokens": 0}
    reference = synthetic(5, 5, task_id="a", scripted_reference=True, llm="reference:a", **free)
    # Same experiment, variant and task: only the flag tells them apart.
    rows = [*model, *reference]
    assert split_populations(rows) == (model, reference)
    report = build_report(rows, tmp_path, tmp_path / "out", "mixed")
    assert (report.model_rows, report.reference_rows) == (5, 5)
    tables = tmp_path / "out" / "tables"

    def read(name: str) -> list[list[str]]:
        return list(csv.reader((tables / name).open()))

    assert read("model-demo-success.csv")[1] == ["a", "20% (1/5) [4\u201362]"]
    assert read("reference-demo-success.csv")[1] == ["a", "100% (5/5) [57\u2013100]"]
    assert read("model-demo-tokens.csv")[1][1:3] == ["5", "5,000"]
    html = report.index.read_text()
    model_part, ref_part = html.split('<h2 id="reference">')
    assert "scripted reference policy (not a language model)" in ref_part
    assert "100% (5/5)" not in model_part and "20% (1/5)" not in ref_part
    # Every model cell links to model episodes only.
    pages = {p.name: p.read_text() for p in report.episode_pages}
    model_links = {h.split("/")[-1] for h in _hrefs(model_part) if h.startswith("episodes/")}
    assert model_links and all("reference policy" not in pages[n] for n in model_links)


def _hrefs(html: str) -> list[str]:
    return [part.split('"', 1)[0] for part in html.split('href="')[1:]]


def test_an_episode_that_never_reached_the_model_is_not_run_not_a_failure() -> None:
    ran = synthetic(2, 4)
    unreachable = synthetic(0, 1, end_reason="llm_error", turns=0, success_model=None)
    rows = [*ran, replace(unreachable[0], trial=9, failure_category="unclassifiable")]
    table = success_table(_eps(rows))
    by_task = {r[0].text: r for r in table.rows}
    assert by_task["all tasks"][1].text.startswith("50% (2/4)")  # not 2/5
    assert by_task["not run"][1].text == "1" and by_task["not run"][1].links[0].text == "9!"
    assert "not run" not in {r[0].text for r in success_table(_eps(ran)).rows}
