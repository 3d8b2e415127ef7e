"""A sweep's totals never pool a language model's episodes with the scripted reference's
or the controls', and an episode that never reached the model is not run, not a failure."""

from __future__ import annotations

import json
from pathlib import Path

from typer.testing import CliRunner

from fakes import FakeLLMServer
from fakes.reference_model import reference_replies
from trajgen.bench import Experiment, Variant, run_experiment
from trajgen.bench.progress import headline
from trajgen.bench.runner import RunSettings
from trajgen.cli.app import app
from trajgen.llm import CallSettings

TASK = "pick_rightmost_can"


def test_model_and_scripted_rows_have_their_own_totals(tmp_path: Path) -> None:
    db = tmp_path / "b.db"
    with FakeLLMServer(default=reference_replies, api_key=None, models=("stand-in",)) as srv:
        args = ["bench", "--tasks", TASK, "--trials", "1", "--llm",
                "reference,near-miss,vllm:stand-in", "--base-url", srv.openai_base_url,
                "--workers", "1", "--db", str(db), "--video", "none"]  # fmt: skip
        shown = CliRunner().invoke(app, args)
        as_json = CliRunner().invoke(app, [*args, "--json"])
    assert shown.exit_code == 0, shown.output
    summary = json.loads(as_json.stdout.strip().splitlines()[-1])
    # the model (replaying the reference's replies) succeeds; of the scripted two, the
    # near-miss control fails: pooled, that would read 2/3
    assert (summary["model_episodes"], summary["scripted_episodes"]) == (1, 2)
    assert summary["success_rate"] == 1.0 and summary["scripted_success_rate"] == 0.5
    text = " ".join(shown.output.split())
    assert "language model: success 100% over 1 episodes" in text
    assert "scripted reference and controls (not a model): success 50% over 2" in text
    assert "67%" not in text
    assert "not comparable" in summary["failure_categories_by"]
    assert "not comparable" in text  # the failure line says how categories were assigned


def test_an_episode_that_never_reached_the_model_is_not_run(tmp_path: Path) -> None:
    exp = Experiment("down", (TASK,), 1, (Variant(llm="vllm:stand-in", attempts=1),))
    with FakeLLMServer(api_key="another-key", models=("stand-in",)) as refusing:  # HTTP 401
        settings = RunSettings(
            base_url=refusing.openai_base_url, calls=CallSettings(max_retries=0, timeout_s=5.0)
        )
        summary = run_experiment(exp, tmp_path / "b.db", workers=1, settings=settings)
    assert (summary.episodes, summary.llm_errors, summary.not_run) == (1, 1, 1)
    assert summary.failed == 0 and summary.success_rate is None
    assert summary.per_variant == {exp.variants[0].name: None}
    assert summary.failure_categories == {}
    assert any(line.startswith("not run: 1 episode(s)") for line in headline(summary))
