"""With re-planning, a sweep shows first-try success beside success within k attempts
(summary, `bench --json`, the report), from the ground truth of every attempt."""

from __future__ import annotations

import json
from pathlib import Path

from typer.testing import CliRunner

from fakes import FakeLLMServer
from fakes.llm_server import RecordedRequest
from fakes.reference_model import is_judge_request, reference_replies
from trajgen.bench import ResultStore
from trajgen.bench.rows import success_within
from trajgen.cli.app import app
from trajgen.report import write_report

TASK = "pick_rightmost_can"


class FailsFirst:
    """A stand-in model: its first attempt does nothing and judges itself failed; then it
    answers as the scripted reference."""

    def __init__(self) -> None:
        self.judged = 0

    def __call__(self, request: RecordedRequest) -> str:
        if is_judge_request(request):
            self.judged += 1
            if self.judged == 1:
                return "Nothing moved.\n```python\ntask_failed()\n```"
        if self.judged == 0:
            return "```python\ntask_completed()\n```"
        return reference_replies(request)


def test_first_try_and_success_within_k_attempts_side_by_side(tmp_path: Path) -> None:
    db = tmp_path / "b.db"
    with FakeLLMServer(default=FailsFirst(), api_key=None, models=("stand-in",)) as srv:
        args = ["bench", "--tasks", TASK, "--trials", "1", "--llm", "vllm:stand-in",
                "--attempts", "3", "--base-url", srv.openai_base_url, "--workers", "1",
                "--db", str(db), "--video", "none", "--json"]  # fmt: skip
        result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    summary = json.loads(result.stdout.strip().splitlines()[-1])
    (row,) = ResultStore(db).rows("sweep")
    assert (row.attempt_truths, row.max_attempts, row.attempts) == ("FT", 3, 2)
    assert [success_within(row, k) for k in (1, 2, 3)] == [False, True, True]
    assert summary["first_try_rate"] == 0.0 and summary["success_rate"] == 1.0
    assert summary["success_by_attempt"] == {row.variant: [0.0, 1.0, 1.0]}
    report = write_report(db, tmp_path / "report")
    text = report.markdown.read_text()
    assert "Success within k attempts" in text
    assert "| first try | within 2 | within 3 |" in text
    assert "| 0% (0/1)" in text and "| 100% (1/1)" in text
    first_try = next(
        line
        for line in text.splitlines()
        if line.startswith("| vllm:stand-in") and "within" not in line and "0% (0/1)" in line
    )
    assert "0\u2717" in first_try.split("|")[2] and "0\u2713" in first_try.split("|")[3]
    (page,) = report.episode_pages
    html = page.read_text()
    assert "F T" in html  # the ground truth of each attempt
    assert "trajgen / dense / scene-reset" in html  # bench without a preset: this project's


def test_rows_stored_before_attempt_truths_still_read() -> None:
    from trajgen.bench.rows import EpisodeRow

    old = EpisodeRow(
        "e", "m:x|main|zero_shot|replan3|camera", TASK, 0, 0, "m:x", False, "zero_shot",
        "main", True, True, True, True, None, "model_judged_success", 2, 4, 0, 0, 0, None,
        1.0, None, None, None, None, None,
    )  # fmt: skip
    assert success_within(old, 3) is True and success_within(old, 1) is None
    first = EpisodeRow(**{**old.__dict__, "attempts": 1})
    assert success_within(first, 1) is True
