"""In a sweep, a model that fails for good is an llm_error row with its record (never a
crashed worker); `trajgen bench` exits 3 and `--retry-errors` runs such episodes again."""

from __future__ import annotations

import json
from pathlib import Path

from typer.testing import CliRunner

from fakes import FakeFault, FakeLLMServer
from fakes.reference_model import reference_replies
from trajgen.agent import load_record
from trajgen.bench import Experiment, ResultStore, Variant, run_experiment
from trajgen.bench.runner import RunSettings
from trajgen.cli.app import app
from trajgen.llm import CallSettings

TASK = "pick_rightmost_can"


def test_a_cut_off_response_in_a_sweep_is_an_llm_error_row_with_its_record(
    tmp_path: Path,
) -> None:
    exp = Experiment("cut", (TASK,), 1, (Variant(llm="vllm:stand-in", attempts=1),))
    with FakeLLMServer(default=FakeFault("truncated"), api_key=None, models=("stand-in",)) as srv:
        settings = RunSettings(
            base_url=srv.openai_base_url, calls=CallSettings(max_retries=1, timeout_s=5.0)
        )
        summary = run_experiment(exp, tmp_path / "b.db", workers=1, settings=settings)
        assert srv.request_count == 2
    (row,) = ResultStore(tmp_path / "b.db").rows("cut")
    assert (summary.llm_errors, summary.errors) == (1, 0)
    assert row.end_reason == "llm_error" and row.error_class is None and row.llm_retries == 1
    assert row.record_path is not None
    assert load_record(tmp_path / row.record_path).end_reason == "llm_error"


def test_bench_exits_3_on_llm_error_rows_and_retry_errors_runs_them_again(tmp_path: Path) -> None:
    db = tmp_path / "b.db"

    def bench(url: str) -> tuple[int, dict[str, object]]:
        args = ["bench", "--tasks", TASK, "--trials", "1", "--llm", "vllm:stand-in", "--attempts",
                "1", "--workers", "1", "--db", str(db), "--base-url", url, "--json",
                "--retry-errors", "--video", "none"]  # fmt: skip
        result = CliRunner().invoke(app, args)
        return result.exit_code, json.loads(result.stdout.strip().splitlines()[-1])

    with FakeLLMServer(api_key="another-key", models=("stand-in",)) as refusing:  # HTTP 401
        code, summary = bench(refusing.openai_base_url)
    assert code == 3 and summary["llm_errors"] == 1 and summary["errors"] == 0
    with FakeLLMServer(default=reference_replies, api_key=None, models=("stand-in",)) as good:
        code, summary = bench(good.openai_base_url)
    assert code == 0 and (summary["llm_errors"], summary["ran"]) == (0, 1)
    (row,) = ResultStore(db).rows("sweep")
    assert row.end_reason == "model_judged_success"
