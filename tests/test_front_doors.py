"""Every front door describes an episode as one EpisodeSpec: each spec field is reachable
from `run`, `chat`, `bench`, trajgen.run and trajgen.Session (or listed, with the reason,
as not applying there), and one spec gives the same record through `run --spec`,
trajgen.run and a one-variant bench."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
import typer
from typer.testing import CliRunner

import trajgen
from trajgen import api
from trajgen.agent.spec import ALIASES, EpisodeSpec, field_names
from trajgen.bench.cli import make_experiment, run_settings
from trajgen.bench.experiment import BenchEpisode
from trajgen.cli.app import _spec_of, app
from trajgen.cli.options import DOORS, NOT_APPLYING, OWN_OPTIONS, flags, spec_options

SAMPLE: dict[str, Any] = {
    "task": "push_can_right", "instruction": "wave", "scene": "red apple, bowl",
    "scene_from": "pick_up_bowl", "trial": 2, "seed": 7, "llm": "openai:gpt-4o",
    "base_url": "http://127.0.0.1:9/v1", "cache": Path("c"), "cache_mode": "replay",
    "timeout_s": 5.0, "max_concurrent": 2, "requests_per_minute": 30.0,
    "tokens_per_minute": 9000.0, "max_retries": 1, "max_attempts": 2, "max_turns": 5,
    "max_corrections": 1, "max_tokens": 1000, "max_model_s": 60.0,
    "prompt_variant": "main+hints", "method": "cap", "robot": "sawyer", "temperature": 0.5,
    "max_reply_tokens": 512, "video": "failures", "video_fps": 5.0, "overlays": ("path",),
    "track_hz": 2.0, "perception": "ground-truth", "vision": "start", "vision_front": True,
    "vision_size": 320, "vision_detail": "low", "judge": "both", "judge_frames": 3,
    "judge_size": 160, "loop": "paper", "track": "paper", "between_attempts": "arm-home",
    "detector": "owlv2", "weights": Path("w"), "robot_host": "arm.local",
    "camera": "recorded:d", "out_dir": Path("o"), "keep_files": False, "rerun": Path("e.rrd"),
}  # fmt: skip
"""A valid value other than the default for every field."""

# what each field's sample must be given beside, for the spec to be valid
_GOAL = {"task": {}, "instruction": {"scene": "apple"}, "scene": {}, "scene_from": {}}
_REAL = {"robot_host": {"robot": "franky"}, "camera": {"robot": "franky"}}
_WITH = {"between_attempts": {"loop": "paper"}}


def _needs(name: str) -> dict[str, Any]:
    if name in _GOAL:
        return _GOAL[name]
    return {"task": "push_can_right", **_REAL.get(name, {}), **_WITH.get(name, {})}


def _cli_value(value: Any) -> list[str]:
    if isinstance(value, tuple):
        return [",".join(value)]
    return [str(value)]


def _command(door: str) -> Any:
    group: Any = typer.main.get_command(app)
    return group.commands[door]


def _cli_args(door: str, name: str, value: Any) -> list[str]:
    option = next(o for o in _options() if o.field == name)
    if isinstance(value, bool):
        base = name.replace("_", "-")
        return [f"--{base}" if value else f"--no-{base}"]
    return [flags(option)[0], *_cli_value(value)]


def _options() -> Any:
    from trajgen.cli.options import OPTIONS

    return OPTIONS


def _parsed(door: str, args: list[str]) -> dict[str, Any]:
    """The spec fields door's options give for args (the command is not run)."""
    ctx = _command(door).make_context(door, args)
    captured: dict[str, Any] = {}

    @spec_options(door)
    def capture(fields: dict[str, Any]) -> None:
        captured.update(fields)

    skip = set(NOT_APPLYING[door]) | set(OWN_OPTIONS[door])
    capture(**{k: v for k, v in ctx.params.items() if k in field_names() and k not in skip})
    return captured


@pytest.mark.parametrize("door", DOORS)
def test_every_spec_field_is_an_option_of_each_command_or_said_why_not(door: str) -> None:
    command = _command(door)
    names = {n for p in command.params for n in [*p.opts, *p.secondary_opts]}
    for name in field_names():
        if name in NOT_APPLYING[door]:
            assert NOT_APPLYING[door][name], f"{door}: {name} has no reason"
            assert f"--{name.replace('_', '-')}" not in names, f"{door} offers {name} after all"
            continue
        if name in OWN_OPTIONS[door]:
            own = OWN_OPTIONS[door][name].split()[0]
            assert own in names, f"{door}: {name} is said to be set by {own}, which it lacks"
            continue
        value = SAMPLE[name]
        given = _parsed(door, _cli_args(door, name, value))
        assert given == {name: value}, (door, name, given)
        if door != "bench":  # bench's fields go into variants and settings, tested below
            spec = _spec_of({**_needs(name), **given})
            assert spec.fields()[name] == value, (door, name)


def test_the_short_names_stay_aliases_of_their_fields() -> None:
    for short, name in ALIASES.items():
        assert _parsed("run", [f"--{short}", *_cli_value(SAMPLE[name])]) == {name: SAMPLE[name]}
        spec = EpisodeSpec.from_names(**_needs(name), **{short: SAMPLE[name]})
        assert spec.fields()[name] == SAMPLE[name]


def test_every_field_reaches_the_spec_of_a_bench_episode() -> None:
    skip = set(NOT_APPLYING["bench"]) | set(OWN_OPTIONS["bench"])
    for name in set(field_names()) - skip:
        if name in ("robot_host", "camera"):
            continue  # bench refuses a real robot (tests/test_cli_surface.py)
        value = SAMPLE[name]
        given = {name: value}
        if name == "between_attempts":
            given["loop"] = "paper"
        exp = make_experiment(given, tasks="push_can_right", trials=1, llms=[], preset=None,
                              experiment=None)  # fmt: skip
        (v,) = exp.variants
        spec = run_settings(given).spec(exp.episodes()[0])
        assert spec.fields()[name] == value, name
    assert BenchEpisode("x", v, "push_can_right", 0, 0).spec().goal.task == "push_can_right"


@pytest.mark.parametrize("name", sorted(field_names()))
def test_every_field_is_a_keyword_of_run_and_session(name: str) -> None:
    value = SAMPLE[name]
    spec, _ = api._spec(None, None, "spec", None, {**_needs(name), name: value})
    assert spec.fields()[name] == value


def test_an_unknown_keyword_names_the_valid_ones() -> None:
    with pytest.raises(trajgen.agent.SpecError, match=r"unknown spec field.*colour; valid: task"):
        trajgen.run("push_can_right", colour="red")


# --- one spec, three front doors, one record ----------------------------------------------
_MEASURED = {"llm_latency_s", "duration_s", "wall_s", "timings"}
"""Wall-clock measurements: they differ between any two runs."""


def _content(path: Path) -> Any:
    def strip(value: Any) -> Any:
        if isinstance(value, dict):
            return {k: strip(v) for k, v in value.items() if k not in _MEASURED}
        if isinstance(value, list):
            return [strip(v) for v in value]
        return value

    return strip(json.loads(path.read_text(encoding="utf-8")))


def test_one_spec_gives_the_same_record_through_run_the_api_and_bench(tmp_path: Path) -> None:
    db = tmp_path / "results" / "bench.db"
    exp = make_experiment({"max_attempts": 1, "video": "none"}, tasks="push_can_right",
                          trials=1, llms=["reference"], preset=None, experiment=None)  # fmt: skip
    (episode,) = exp.episodes()
    bench_folder = db.parent / "bench-artifacts" / "sweep" / episode.variant.slug
    spec = EpisodeSpec.from_fields(
        task="push_can_right", llm="reference", max_attempts=1, video="none",
        out_dir=bench_folder,
    )  # fmt: skip
    spec_file = spec.save(tmp_path / "spec.toml")

    runner = CliRunner()
    ran = runner.invoke(app, ["run", "--spec", str(spec_file), "--json"])
    assert ran.exit_code == 0, ran.output
    by_run = Path(json.loads(ran.stdout.strip().splitlines()[-1])["record"])

    by_api = trajgen.run(**spec.fields()).record_path
    assert by_api is not None

    benched = runner.invoke(app, ["bench", "--spec", str(spec_file), "--trials", "1",
                                  "--workers", "1", "--db", str(db)])  # fmt: skip
    assert benched.exit_code == 0, benched.output
    by_bench = bench_folder / "push_can_right-trial0-seed0.json"

    records = [_content(p) for p in (by_run, by_api, by_bench)]
    assert len({p.parent for p in (by_run, by_api, by_bench)}) == 1
    for path, record in zip((by_run, by_api, by_bench), records, strict=True):
        folder = path.parent / record["stills"].pop("folder")  # named as the record is
        assert folder == path.with_suffix(".stills")
        assert sorted(f.name for f in folder.iterdir()) == sorted(
            f["file"] for f in record["stills"]["files"]
        )
    assert records[0]["spec"] == json.loads(spec.to_json())
    assert records[0]["success_ground_truth"] is True
    assert records[0] == records[1] == records[2]
    assert EpisodeSpec.parse(records[2]["spec"]) == spec  # runs again with `run --spec`


def test_run_reads_a_spec_or_a_record_and_the_options_beside_it_replace_fields(
    tmp_path: Path,
) -> None:
    spec = EpisodeSpec.from_fields(task="push_can_right", llm="reference", max_attempts=1,
                                   video="none", out_dir=tmp_path / "a")  # fmt: skip
    path = spec.save(tmp_path / "spec.json")
    assert _spec_of({}, path) == spec
    assert _spec_of({"instruction": "wave", "scene": "apple"}, path).goal.task is None
    ran = CliRunner().invoke(
        app, ["run", "--spec", str(path), "--json", "--out-dir", str(tmp_path / "b")]
    )
    assert ran.exit_code == 0, ran.output
    record = Path(json.loads(ran.stdout.strip().splitlines()[-1])["record"])
    assert record.parent == tmp_path / "b"
    again = _spec_of({}, record)  # a record's spec runs its episode again
    assert again == spec.with_fields(out_dir=tmp_path / "b")
    old = tmp_path / "old.json"
    old.write_text(json.dumps({**json.loads(record.read_text()), "spec": None}))
    with pytest.raises(typer.BadParameter, match="stores no spec"):
        _spec_of({}, old)
    bad = CliRunner().invoke(app, ["run", "--spec", str(tmp_path / "none.toml")])
    assert bad.exit_code == 2 and "cannot read the spec file" in bad.output


def test_bench_takes_a_spec_file_as_its_base(tmp_path: Path) -> None:
    spec = EpisodeSpec.from_fields(task="push_can_right", llm="null", max_turns=4, seed=3)
    path = spec.save(tmp_path / "base.toml")
    db = tmp_path / "never.db"
    args = ["bench", "--spec", str(path), "--dry-run", "--json", "--db", str(db)]
    out = CliRunner().invoke(app, [*args, "--max-turns", "5"])
    assert out.exit_code == 0, out.output
    (row,) = [json.loads(line) for line in out.stdout.splitlines()][:-1]
    shown = EpisodeSpec.parse(row["spec"])
    assert (shown.goal.task, shown.goal.seed, shown.model.llm) == ("push_can_right", 3, "null")
    assert shown.config.max_turns == 5  # the option beside the file wins
    free = spec.with_fields(task=None, instruction="wave", scene="apple").save(tmp_path / "f.json")
    out = CliRunner().invoke(app, ["bench", "--spec", str(free), "--dry-run", "--db", str(db)],
                             env={"COLUMNS": "400"})  # fmt: skip
    said = " ".join(out.output.split())
    assert out.exit_code == 2 and "the spec sets instruction, scene: bench scores" in said


def test_the_dry_run_prints_each_variants_spec(tmp_path: Path) -> None:
    db = tmp_path / "never.db"
    args = ["bench", "--preset", "prompt-ablations", "--max-turns", "6", "--timeout", "30",
            "--dry-run", "--json", "--db", str(db)]  # fmt: skip
    out = CliRunner().invoke(app, args)
    assert out.exit_code == 0, out.output
    *variants, _ = [json.loads(line) for line in out.stdout.strip().splitlines()]
    assert len(variants) > 1
    for row in variants:
        spec = EpisodeSpec.parse(row["spec"])
        assert spec.config.max_turns == 6 and spec.model.timeout_s == 30
        assert (spec.config.loop, spec.config.prompt_variant) == (row["loop"], row["prompt"])
        assert spec.model.llm == row["llm"] and spec.config.max_attempts == row["attempts"]
        assert "max_turns=6" in row["variant"]
    assert not db.exists()


def test_bench_without_llm_takes_the_environments_choice_only_when_it_is_the_reference(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    args = ["bench", "--tasks", "push_can_right", "--dry-run", "--json", "--db",
            str(tmp_path / "d.db")]  # fmt: skip
    monkeypatch.setenv("TRAJGEN_LLM", "reference")
    out = CliRunner().invoke(app, args)
    assert out.exit_code == 0, out.output
    assert json.loads(out.stdout.splitlines()[0])["llm"] == "reference"
    monkeypatch.setenv("TRAJGEN_LLM", "ollama:llama3.1")
    out = CliRunner().invoke(app, args, env={"COLUMNS": "400"})
    assert out.exit_code == 2
    said = " ".join(out.output.split())
    assert "the environment names ollama:llama3.1" in said and "give --llm" in said
