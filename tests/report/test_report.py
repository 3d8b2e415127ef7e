"""The whole report from a results database holding real episodes, and the command."""

from __future__ import annotations

from pathlib import Path

from typer.testing import CliRunner

from conftest import HOSTILE, synthetic, write_db
from trajgen.bench import EpisodeRow
from trajgen.cli.app import app
from trajgen.report import PLOTS, draw_plots, write_report
from trajgen.report.tables import Episode


def _studies(rows: list[EpisodeRow], tmp_path: Path) -> set[str]:
    eps = [Episode(r, "x.html") for r in rows]
    return {p.name for p in draw_plots(eps, tmp_path, "t")}


def test_each_study_is_drawn_only_when_the_rows_hold_it(tmp_path: Path) -> None:
    main = synthetic(3, 5)
    assert _studies(main, tmp_path) == {"per_task", "failures"}
    numbers = synthetic(1, 5, variant="numbers", prompt_variant="output_numbers")
    binary = synthetic(2, 5, variant="binary", prompt_variant="gripper_binary")
    ablated = synthetic(2, 5, variant="no_collision", prompt_variant="no_collision_section")
    other_llm = synthetic(5, 5, variant="claude", llm="anthropic:claude-x")
    no_replan = synthetic(2, 5, variant="off", replanning=True)
    cap = synthetic(1, 5, variant="cap_10", method="cap")
    assert "output_modes" in _studies(main + numbers, tmp_path)
    assert "output_modes" not in _studies(numbers, tmp_path)  # nothing to compare against
    assert "gripper_modes" in _studies(main + binary, tmp_path)
    assert "ablation" in _studies(main + ablated, tmp_path)
    assert "llms" in _studies(main + other_llm, tmp_path)
    assert "replanning" in _studies(main + no_replan, tmp_path)
    assert "methods" in _studies(main + cap, tmp_path)
    assert _studies(synthetic(5, 5), tmp_path) == {"per_task"}  # no failure, no pie
    assert set(PLOTS) >= {"per_task", "ablation", "output_modes", "gripper_modes", "llms",
                          "replanning", "methods", "failures"}  # fmt: skip


def test_report_of_real_episodes(recorded: tuple[Path, list[EpisodeRow]], tmp_path: Path) -> None:
    base, rows = recorded
    db = write_db(base / "results.db", [*rows, *synthetic(2, 3, variant="other")])
    report = write_report(db, tmp_path / "report")
    assert (report.model_rows, report.reference_rows) == (4, 1)
    md = report.markdown.read_text()
    assert "## Language-model results" in md and "## The scripted reference policy" in md
    assert "![Success per task](plots/model-demo-per_task.png)" in md
    assert all(p.stat().st_size > 5000 for p in report.plots)
    pages = {p.name: p.read_text() for p in report.episode_pages}
    model_page = pages["model-demo-main-pick_rightmost_can-t0-s0.html"]
    ref_page = pages["reference-demo-reference-pick_rightmost_can-t0-s0.html"]
    # The model's reply is shown, escaped; the only script is the page's own.
    assert HOSTILE not in model_page and "<img src=x" not in model_page
    assert "&lt;script&gt;document.title=&#34;pwned&#34;&lt;/script&gt;" in model_page
    assert model_page.count("<script") == 1
    assert "{{ 7*7 }} {% raw %}" in model_page  # shown as written, never read as a template
    assert "detect_object(&#34;can&#34;)" in model_page and "can 3: position" in model_page
    assert "Tracked objects (camera)" in model_page and "task_failed()" in model_page
    assert "failed" in model_page and "success" in model_page  # the two verdicts
    assert '<video controls muted preload="auto" src="../media/' in ref_page
    assert "<video" not in model_page  # recorded without video
    assert "no record was stored" in pages["model-demo-other-t-t0-s0.html"].lower()
    # the provenance of the numbers: each experiment's modes, and what the modes mean
    index = (tmp_path / "report" / "index.html").read_text()
    assert "<th>loop</th>" in index and "<th>track</th>" in index
    assert "paper = the authors&#39; loop" in index


def test_the_command(recorded: tuple[Path, list[EpisodeRow]], tmp_path: Path) -> None:
    _, rows = recorded
    db = write_db(tmp_path / "cli.db", [r for r in rows if r.scripted_reference])
    result = CliRunner().invoke(app, ["report", str(db), "--out", str(tmp_path / "r")])
    assert result.exit_code == 0, result.output
    assert "0 model and 1 scripted-reference episodes" in result.output
    assert (tmp_path / "r" / "index.html").is_file()
    missing = CliRunner().invoke(app, ["report", str(tmp_path / "nope.db")])
    assert missing.exit_code == 2 and "no results database" in missing.output
