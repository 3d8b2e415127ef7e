"""`trajgen bench --dry-run`: every preset's variants and the estimates, nothing run; bad
attempts refused saying why."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import pytest
from typer.testing import CliRunner

from trajgen.bench import BENCH_PRESETS, EpisodeRow, Experiment, ResultStore, build_experiment
from trajgen.bench.estimates import EpisodeFigures, estimate
from trajgen.cli.app import app
from trajgen.llm.tokens import estimate_tokens
from trajgen.wiring import first_messages

KEYS = {"variant", "llm", "method", "prompt", "attempts", "loop", "track", "perception",
        "robot", "tasks", "trials"}  # fmt: skip


def _dry(tmp_path: Path, *args: str) -> tuple[list[dict[str, object]], dict[str, object]]:
    db = tmp_path / "never.db"
    result = CliRunner().invoke(app, ["bench", *args, "--dry-run", "--json", "--db", str(db)])
    assert result.exit_code == 0, result.output
    assert not db.exists() and not any(tmp_path.iterdir()), "a dry run wrote something"
    lines = [json.loads(line) for line in result.stdout.strip().splitlines()]
    *variants, total = lines
    assert {v["kind"] for v in variants} == {"variant"} and total["kind"] == "total"
    return variants, total


@pytest.mark.parametrize("name", list(BENCH_PRESETS))
def test_every_preset_has_a_dry_run_with_one_object_per_variant(tmp_path: Path, name: str) -> None:
    variants, total = _dry(tmp_path, "--preset", name)
    exp = build_experiment(name)
    assert [v["variant"] for v in variants] == [v.name for v in exp.variants]
    for shown, v in zip(variants, exp.variants, strict=True):
        assert shown.keys() >= KEYS
        assert (shown["attempts"], shown["loop"], shown["track"], shown["robot"]) == (
            v.max_attempts, "paper", "paper", v.robot,
        )  # fmt: skip
        assert shown["tasks"] == len(exp.tasks_for(v)) and shown["trials"] == 5
    assert total["episodes"] == len(exp.episodes())


def test_the_paper_dry_run_estimates_requests_tokens_and_wall_time(tmp_path: Path) -> None:
    args = ("--preset", "paper", "--llm", "openai:gpt-4o", "--workers", "2", "--per-worker", "8")
    variants, total = _dry(tmp_path, *args)
    exp = build_experiment("paper", llms=["openai:gpt-4o"])
    assert total["episodes"] == len(exp.episodes()) < total["episodes_read_by_figures"]
    est = total["estimate"]
    assert isinstance(est, dict)
    (backend,) = est["backends"]
    assert backend["backend"] == "openai:gpt-4o" and backend["episodes"] == total["episodes"]
    # every episode re-sends at least its measured first messages once per request
    main = first_messages("main", "pick_rightmost_can", robot=variants[0]["robot"])  # type: ignore[arg-type]
    smallest = estimate_tokens(main.system) // 2
    assert backend["prompt_tokens"] > backend["requests"] * smallest
    assert est["concurrency"] == 16
    assert est["wall_h"] == max(est["bounds_h"].values())
    assert est["bounds_h"]["rate_limits"] > 0  # openai's default 30k tokens a minute


def test_the_estimate_grows_with_attempts_and_shrinks_with_concurrency() -> None:
    one = build_experiment("full", llms=["openai:gpt-4o"], tasks=["pick_rightmost_can"])
    three = build_experiment("full", llms=["openai:gpt-4o"], tasks=["pick_rightmost_can"],
                             attempts=3)  # fmt: skip
    a, b = estimate(one, concurrency=1), estimate(three, concurrency=1)
    assert b.backends[0].requests > 2 * a.backends[0].requests
    assert estimate(one, concurrency=5).waiting_h == pytest.approx(a.waiting_h / 5)
    slow = EpisodeFigures(turn_s=20.0)
    assert estimate(one, concurrency=1, figures=slow).waiting_h == pytest.approx(2 * a.waiting_h)
    assert estimate(build_experiment("full"), concurrency=1).backends == ()  # scripted only


@pytest.mark.parametrize(
    ("args", "why"),
    [
        (["--attempts", "0"], "'--max-attempts' / '--attempts': Input should be"),
        (["--preset", "replanning", "--attempts", "1"], "would make both arms the same"),
        (["--preset", "cap-seen", "--attempts", "3"], "can only be 1"),
        (["--preset", "full", "--loop", "trajgen"], "runs the paper's protocol"),
        (["--loop", "theirs"], "valid: trajgen, paper"),
    ],
)
def test_contradicting_options_are_refused_with_the_reason(
    tmp_path: Path, args: list[str], why: str
) -> None:
    result = CliRunner().invoke(app, ["bench", *args, "--dry-run", "--db", str(tmp_path / "d")])
    assert result.exit_code == 2
    assert why in " ".join(result.output.split())


def test_bench_without_a_preset_defaults_to_one_attempt(tmp_path: Path) -> None:
    (variant,), _ = _dry(tmp_path, "--tasks", "pick_rightmost_can")
    assert variant["attempts"] == 1 and variant["loop"] == "trajgen"
    (three,), _ = _dry(tmp_path, "--tasks", "pick_rightmost_can", "--attempts", "3",
                       "--loop", "paper")  # fmt: skip
    assert three["attempts"] == 3 and three["loop"] == "paper"


def test_the_cap_arm_is_estimated_without_a_judge_request() -> None:
    seen = build_experiment("cap-seen", llms=["openai:gpt-4o"], tasks=["pick_rightmost_can"],
                            trials=1)  # fmt: skip
    zero_shot, cap = (Experiment("e", seen.task_ids, 1, (v,)) for v in seen.variants)
    f = EpisodeFigures()
    per_zero_shot = estimate(zero_shot, concurrency=1).backends[0].requests
    per_cap = estimate(cap, concurrency=1).backends[0].requests
    assert per_zero_shot == f.turns_per_attempt + 1 and per_cap == f.turns_per_attempt


def test_the_estimate_uses_the_model_episodes_the_database_holds(tmp_path: Path) -> None:
    db = tmp_path / "earlier.db"
    base = EpisodeRow(
        "e", "v", "pick_rightmost_can", 0, 0, "openai:gpt-4o", False, "zero_shot", "main",
        False, True, True, True, None, "model_judged_success", 1, 6, 9000, 0, 1200, None, 30.0,
        None, None, None, None, None,
    )  # fmt: skip
    scripted = replace(base, trial=1, scripted_reference=True, turns=50, wall_s=1.0)
    unreachable = replace(base, trial=2, turns=0, end_reason="llm_error", wall_s=0.1)
    with ResultStore(db) as store:
        for row in (base, replace(base, trial=3, turns=2, attempts=2, completion_tokens=400,
                                  wall_s=10.0), scripted, unreachable):  # fmt: skip
            store.insert(row)
    result = CliRunner().invoke(app, ["bench", "--preset", "full", "--llm", "openai:gpt-4o",
                                      "--dry-run", "--json", "--db", str(db)])  # fmt: skip
    assert result.exit_code == 0, result.output
    assumed = json.loads(result.stdout.strip().splitlines()[-1])["estimate"]["assumed"]
    # the two model episodes that ran: 8 turns over 3 attempts, 40 s, 1,600 tokens
    assert assumed["measured_from_episodes"] == 2
    assert assumed["turns_per_attempt"] == round(8 / 3, 2) and assumed["s_per_turn"] == 5.0
    assert assumed["reply_tokens"] == 200
    shown = CliRunner().invoke(app, ["bench", "--preset", "full", "--dry-run", "--db", str(db)])
    assert "measured from 2 model episodes" in " ".join(shown.output.split())
