"""The vision presets: their variants and scenes, a sweep through the stand-in endpoint, and
the report's success-detection tables separated by judge mode."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from fakes import FakeLLMServer
from fakes.reference_model import is_judge_request, reference_replies
from trajgen.bench import BenchEpisode, ResultStore, Variant
from trajgen.bench.presets import build_experiment
from trajgen.cli.app import app
from trajgen.report import Episode, confusion_table, verdict_matrix
from trajgen.tasks.paper import ABLATION_TASKS, ALL_TASKS

TASK = "pick_rightmost_can"


def test_vision_presets_compare_the_settings_on_the_same_scenes() -> None:
    planning = build_experiment("vision-planning")
    assert [v.vision for v in planning.variants] == ["none", "start", "every-detect"]
    assert {v.judge for v in planning.variants} == {"tracks"}
    assert len(planning.task_ids) == len(ABLATION_TASKS) and not planning.missing_tasks
    judging = build_experiment("vision-judging")
    assert [v.judge for v in judging.variants] == ["tracks", "frames", "both"]
    assert len(judging.task_ids) == len(ALL_TASKS) == 30
    for exp in (planning, judging):
        scenes = {}
        for spec in exp.episodes():
            scenes.setdefault(spec.variant.name, []).append((spec.task_id, spec.trial, spec.seed))
        assert len(scenes) == 3 and len({tuple(s) for s in scenes.values()}) == 1
        assert [
            BenchEpisode(exp.name, v, "push_can_right", 0, 0).spec().config.vision
            for v in exp.variants
        ] == [v.vision for v in exp.variants]
    # the settings rows stored before they existed ran with add nothing to a name
    assert Variant().name == "reference:policy|main|zero_shot|replan3|camera"
    assert planning.variants[0].name.startswith("reference:policy|main|zero_shot|noreplan|camera")
    assert "|vision=every-detect" in planning.variants[2].name


def test_presets_are_listed() -> None:
    out = CliRunner().invoke(app, ["bench", "--list-presets"]).stdout
    assert "vision-planning" in out and "vision-judging" in out


@pytest.mark.slow
def test_a_judging_sweep_through_the_stand_in_reports_agreement_per_judge(tmp_path: Path) -> None:
    db = tmp_path / "b.db"
    with FakeLLMServer(default=reference_replies, api_key=None, models=("stand-vl",)) as srv:
        args = ["bench", "--preset", "vision-judging", "--tasks", TASK, "--trials", "1",
                "--llm", "vllm:stand-vl", "--base-url", srv.openai_base_url, "--workers", "1",
                "--db", str(db), "--video", "none", "--json"]  # fmt: skip
        result = CliRunner().invoke(app, args)
        judge_requests = [r for r in srv.chat_requests if is_judge_request(r)]
        planning = [r for r in srv.chat_requests if not is_judge_request(r)]
    assert result.exit_code == 0, result.output
    assert json.loads(result.stdout.strip().splitlines()[-1])["ran"] == 3
    assert [sum(len(i) for i in r.images()) for r in judge_requests] == [0, 12, 12]
    assert planning and all(not i for r in planning for i in r.images())  # vision none
    rows = ResultStore(db).rows("vision-judging")
    assert sorted(r.judge for r in rows) == ["both", "frames", "tracks"]
    eps = [Episode(r, f"e/{i}.html") for i, r in enumerate(rows)]
    table = confusion_table(eps)
    pooled = {r[0].text: r for r in table.rows if r[0].text.startswith("all with judge")}
    assert set(pooled) == {"all with judge tracks", "all with judge frames", "all with judge both"}
    assert all(r[-1].text.startswith("100% (1/1)") for r in pooled.values())
    blocks = {r[0].text.split(",")[0] for r in verdict_matrix(eps).rows}
    assert blocks == {"judge tracks", "judge frames", "judge both"}
    bad = CliRunner().invoke(app, [*args[:-1], "--judge", "frames"])
    assert bad.exit_code == 2 and "sets its own image settings" in bad.output
