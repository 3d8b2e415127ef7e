"""The controls as backends: `--llm null` and `--llm near-miss` through `trajgen run`
and `trajgen bench`, labelled as controls and judged by the table-only judge."""

from __future__ import annotations

import json
import sqlite3
from pathlib import Path

import pytest
from typer.testing import CliRunner

from trajgen.cli.app import app
from trajgen.llm import LLMConfigError, make_llm, parse_spec
from trajgen.tasks.controls import control_policy, near_miss


def _run(tmp_path: Path, task: str, llm: str) -> dict[str, object]:
    out = CliRunner().invoke(
        app,
        ["run", "--task", task, "--llm", llm, "--json", "--no-video", "--attempts", "1",
         "--record", str(tmp_path)],
    )  # fmt: skip
    assert out.exit_code == 0, out.output
    return json.loads(out.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize(("llm", "task"), [("null", "push_can_right"),
                                           ("near-miss", "pick_rightmost_can")])  # fmt: skip
def test_a_control_runs_as_a_backend_and_is_labelled(tmp_path: Path, llm: str, task: str) -> None:
    line = _run(tmp_path, task, llm)
    assert line["control"] == llm and line["llm"] == f"control:{llm}/{task}"
    assert line["scripted_reference"] is True  # never a model's result
    assert line["success_ground_truth"] is False
    assert line["success_model"] is False  # the table-only judge saw it fail
    record = json.loads(Path(str(line["record"])).read_text())
    assert record["attempts"][0]["turns"][0]["reply"].startswith("[control policy")


def test_an_unknown_control_names_the_valid_ones(tmp_path: Path) -> None:
    out = CliRunner().invoke(
        app, ["run", "--task", "push_can_right", "--llm", "near-mis", "--json", "--no-video"]
    )
    assert out.exit_code != 0
    assert "the controls null, near-miss" in " ".join(out.output.replace("│", " ").split())
    with pytest.raises(ValueError, match="controls: null, near-miss"):
        control_policy("nearmiss", "push_can_right")
    with pytest.raises(KeyError, match="tasks with one"):
        near_miss("no_such_task")
    with pytest.raises(LLMConfigError, match="built per task"):
        make_llm("near-miss")
    assert parse_spec("null").provider == "control"


def test_bench_json_reports_verdict_agreement(tmp_path: Path) -> None:
    db = tmp_path / "bench.db"
    out = CliRunner().invoke(
        app,
        ["bench", "--tasks", "pick_rightmost_can", "--trials", "1", "--llm",
         "reference,near-miss", "--db", str(db), "--workers", "1", "--json", "--video", "none"],
    )  # fmt: skip
    assert out.exit_code == 0, out.output
    summary = json.loads(out.stdout.strip().splitlines()[-1])
    with sqlite3.connect(db) as conn:
        rows = conn.execute(
            "SELECT success_ground_truth, success_model, scripted_reference, llm FROM episodes"
        ).fetchall()
    assert len(rows) == 2 and all(r[2] == 1 for r in rows)
    both = [r for r in rows if r[0] is not None and r[1] is not None]
    agreement = round(sum(r[0] == r[1] for r in both) / len(both), 4)
    # scripted rows only: their agreement is the table-only judge's, never a model's
    assert summary["scripted_verdict_agreement"] == agreement
    assert summary["verdict_agreement"] is None and summary["success_rate"] is None
