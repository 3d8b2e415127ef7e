"""`trajgen run` exit codes: 0 ran, 2 bad usage, 3 the model failed (record written), 4 harness
error; and a cut-off model response ends an episode as llm_error with its record."""

from __future__ import annotations

import json
from pathlib import Path

from typer.testing import CliRunner

from fakes import FakeFault, FakeLLMServer
from trajgen.agent import EpisodeConfig, load_record
from trajgen.cli.app import app
from trajgen.llm import RetryPolicy, make_llm
from trajgen.tasks import TASKS
from trajgen.wiring import run_episode

TASK = "pick_rightmost_can"


def _run(*args: str) -> tuple[int, str]:
    result = CliRunner().invoke(app, ["run", "--task", TASK, "--no-video", "--json", *args])
    return result.exit_code, result.stdout


def test_an_episode_that_ran_exits_0(tmp_path: Path) -> None:
    code, out = _run("--llm", "reference", "--record", str(tmp_path))
    summary = json.loads(out.strip().splitlines()[-1])
    assert code == 0 and summary["end_reason"] == "model_judged_success"


def test_bad_usage_exits_2(tmp_path: Path) -> None:
    assert _run("--llm", "nosuchprovider:x", "--record", str(tmp_path))[0] == 2
    assert CliRunner().invoke(app, ["run", "--task", "no_such_task"]).exit_code == 2
    assert _run("--llm", "reference", "--timeout", "-1")[0] == 2


OFF_THE_TABLE = """
from dataclasses import replace
from trajgen.sim.types import ObjectSpec, SceneSpec
from trajgen.tasks.rigid.place_apple_in_bowl import TASK as T

def off_the_table(rng):
    return SceneSpec((ObjectSpec("apple", "apple", 2.0, 0.5),))

TASK = replace(T, id="apple_off_the_table", build_scene=off_the_table)
"""


def test_a_scene_the_simulator_cannot_build_is_bad_usage(tmp_path: Path) -> None:
    """The simulator's scene error is the scene error `run` reports as usage (exit 2),
    naming what is wrong, not a harness error."""
    task_file = tmp_path / "off_the_table.py"
    task_file.write_text(OFF_THE_TABLE)
    try:
        result = CliRunner().invoke(
            app,
            ["run", "--tasks-from", str(task_file), "--task", "apple_off_the_table",
             "--llm", "reference", "--no-video", "--record", str(tmp_path / "runs")],
        )  # fmt: skip
    finally:
        TASKS.pop("apple_off_the_table", None)
    text = " ".join(result.output.split())
    assert result.exit_code == 2, result.output
    assert "object 'apple' at (2.000, 0.500) is off the table" in text
    assert "harness error" not in text


def test_a_model_that_refuses_exits_3_with_its_record(tmp_path: Path) -> None:
    with FakeLLMServer(api_key="the-right-key") as srv:  # any other key: HTTP 401
        code, out = _run(
            "--llm", "vllm:test-model", "--base-url", srv.openai_base_url, "--record",
            str(tmp_path),
        )  # fmt: skip
    summary = json.loads(out.strip().splitlines()[-1])
    assert code == 3 and summary["end_reason"] == "llm_error" and summary["turns"] == 0
    assert load_record(Path(summary["record"])).end_reason == "llm_error"


def test_a_harness_error_exits_4_in_one_line(tmp_path: Path) -> None:
    blocked = tmp_path / "a-file"
    blocked.write_text("the record directory cannot be created here")
    result = CliRunner().invoke(
        app, ["run", "--task", TASK, "--no-video", "--llm", "reference", "--record", str(blocked)]
    )
    assert result.exit_code == 4
    assert "harness error, the episode could not run" in result.output


def test_help_lists_the_exit_codes() -> None:
    text = " ".join(CliRunner().invoke(app, ["run", "--help"]).output.split())
    assert "Exit codes: 0 ran" in text and "3 the model could not be" in text
    assert "4 harness" in text


def test_a_cut_off_response_is_retried_then_ends_as_llm_error_with_its_record(
    tmp_path: Path,
) -> None:
    with FakeLLMServer(default=FakeFault("truncated"), api_key=None) as srv:
        llm = make_llm(
            "vllm:test-model", base_url=srv.openai_base_url,
            retry=RetryPolicy(max_retries=2, base_delay_s=0.01),
        )  # fmt: skip
        record = run_episode(
            TASK, llm, config=EpisodeConfig(video=False, max_attempts=1), out_dir=tmp_path
        )
        assert srv.request_count == 3
    [path] = tmp_path.glob(f"{TASK}-trial0-seed0-panda-*.json")
    saved = load_record(path)
    assert saved.end_reason == record.end_reason == "llm_error"
    assert saved.llm_retries == 2 and saved.turns == 0
