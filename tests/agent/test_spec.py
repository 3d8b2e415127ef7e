"""The EpisodeSpec: one value per episode, validated once, read back from JSON and TOML
exactly as written."""

from __future__ import annotations

import tomllib
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import trajgen
from trajgen.agent.config import (
    BETWEEN_ATTEMPTS,
    JUDGE_MODES,
    PERCEPTION_MODES,
    TRACK_MODES,
    VIDEO_POLICIES,
    VISION_MODES,
    EpisodeConfig,
)
from trajgen.agent.spec import EpisodeSpec, Goal, SpecError, field_names, spec_toml
from trajgen.llm import CACHE_MODES
from trajgen.perception.detectors import DETECTORS
from trajgen.prompts import VARIANTS
from trajgen.robots.catalog import ROBOTS
from trajgen.viz.overlays import OVERLAYS


def test_the_spec_is_exported_from_the_package() -> None:
    assert trajgen.EpisodeSpec is EpisodeSpec


def test_every_leaf_name_is_one_field() -> None:
    names = field_names()
    assert len(names) == len(set(names))
    spec = EpisodeSpec.from_fields(task="push_can_right", max_attempts=2, detector="owlv2")
    assert spec.goal.task == "push_can_right" and spec.config.max_attempts == 2
    assert spec.segmenter.detector == "owlv2"
    assert set(spec.fields()) == set(names)
    assert EpisodeSpec.from_fields(**spec.fields()) == spec


def test_with_fields_replaces_only_what_it_names() -> None:
    base = EpisodeSpec.from_fields(task="push_can_right", llm="reference", seed=4)
    other = base.with_fields(max_attempts=1, vision="start")
    assert other.goal == base.goal and other.model == base.model
    assert (other.config.max_attempts, other.config.vision) == (1, "start")
    assert base.config.max_attempts == 3  # frozen: base is unchanged


@pytest.mark.parametrize(
    ("fields", "expected"),
    [
        ({}, r"give --task ID \(see `trajgen tasks`\), or --instruction TEXT with --scene"),
        ({"task": "a", "instruction": "b"}, "--task and --instruction exclude each other"),
        ({"instruction": "b"}, "--instruction needs exactly one of --scene"),
        ({"instruction": "b", "scene": "apple", "scene_from": "a"}, "give one of --scene"),
        ({"task": "a", "scene": "apple"}, "--scene and --scene-from go with --instruction"),
        ({"task": "a", "llm": "nope:x"}, r"^unknown backend 'nope:x'; valid forms"),
        ({"task": "a", "cache_mode": "z"}, "^unknown cache mode 'z'; valid: record"),
        ({"task": "a", "timeout_s": -1}, "the timeout must be positive"),
        ({"task": "a", "video": "some"}, "unknown video policy 'some'; valid: all, failures"),
        ({"task": "a", "robot": "r2"}, "unknown robot 'r2'; valid robots: "),
        ({"task": "a", "detector": "eyes"}, "unknown detector 'eyes'; valid: sim, langsam"),
        ({"task": "a", "loop": "x"}, "unknown loop mode 'x'; valid: trajgen, paper"),
        ({"task": "a", "trial": -1}, "^trial: Input should be greater than or equal to 0"),
        ({"task": "a", "colour": "red"}, "unknown spec field.* colour; valid: task, "),
    ],
)
def test_an_invalid_spec_names_the_field_and_the_valid_values(
    fields: dict[str, object], expected: str
) -> None:
    with pytest.raises(SpecError, match=expected):
        EpisodeSpec.from_fields(**fields)


def test_a_scene_alone_is_a_session_scene_and_an_instruction_alone_is_for_a_real_robot() -> None:
    assert EpisodeSpec.from_fields(scene="apple, bowl").goal.instruction is None
    assert EpisodeSpec.from_fields(scene_from="push_can_right").goal.task is None
    real = next(n for n, e in ROBOTS.items() if e.runs == "real")
    assert EpisodeSpec.from_fields(instruction="wave", robot=real).goal.scene is None


def test_two_complaints_are_both_said() -> None:
    with pytest.raises(SpecError, match=r"unknown robot.*unknown detector"):
        EpisodeSpec.from_fields(task="a", robot="r2", detector="eyes")


def test_a_bool_video_reads_as_a_policy_as_older_records_stored_it() -> None:
    assert EpisodeConfig(video=True).video == "all"
    assert EpisodeConfig(video=False).video == "none"
    assert not EpisodeConfig(video=False).records_video
    assert EpisodeConfig(video="failures").records_video


def test_a_spec_file_round_trips_as_json_and_toml(tmp_path: Path) -> None:
    spec = EpisodeSpec.from_fields(
        instruction='put the "apple"\nin the bowl\\', scene="red apple, bowl", llm="reference",
        cache=tmp_path / "cache", weights=tmp_path / "w", max_model_s=12.5, overlays=("path",),
    )  # fmt: skip
    for name in ("spec.json", "spec.toml"):
        assert EpisodeSpec.load(spec.save(tmp_path / name)) == spec
    assert tomllib.loads(spec.to_toml())["goal"]["scene"] == "red apple, bowl"


def test_a_file_that_is_no_spec_is_refused_with_the_reason(tmp_path: Path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text("[goal\n")
    with pytest.raises(SpecError, match="not TOML"):
        EpisodeSpec.load(bad)
    with pytest.raises(SpecError, match="cannot read the spec file"):
        EpisodeSpec.load(tmp_path / "missing.json")
    bad.write_text('[goal]\ntask = "a"\n[config]\nrobot = "r2"\n')
    with pytest.raises(SpecError, match="unknown robot 'r2'"):
        EpisodeSpec.load(bad)


def test_toml_strings_keep_every_character() -> None:
    text = 'a"b\\c\nd\te\x01f\x7fg\u00e9h\U0001f600'
    assert tomllib.loads(spec_toml({"t": {"k": text}}))["t"]["k"] == text


# --- a property: any valid spec reads back equal --------------------------------------
_text = st.text(st.characters(exclude_categories=("Cs",)), min_size=1, max_size=30)
_opt_pos = st.none() | st.floats(min_value=0.001, max_value=1e6, allow_nan=False)


@st.composite
def specs(draw: st.DrawFn) -> EpisodeSpec:
    if draw(st.booleans()):
        goal = {"task": draw(_text)}
    elif draw(st.booleans()):
        goal = {"instruction": draw(_text), "scene": draw(_text)}
    else:
        goal = {"instruction": draw(_text), "scene_from": draw(_text)}
    robot = draw(st.sampled_from(sorted(n for n, e in ROBOTS.items() if e.runs == "simulation")))
    loop = draw(st.sampled_from(("trajgen", "paper")))
    fields = {
        **goal,
        "trial": draw(st.integers(0, 10**6)),
        "seed": draw(st.integers(-(2**62), 2**62)),
        "llm": draw(st.none() | st.sampled_from(("reference", "openai:gpt-4o", "null"))),
        "base_url": draw(st.none() | _text),
        "cache": draw(st.none() | st.just(Path("cache/dir"))),
        "cache_mode": draw(st.sampled_from(CACHE_MODES)),
        "timeout_s": draw(_opt_pos),
        "max_concurrent": draw(st.none() | st.integers(0, 64)),
        "requests_per_minute": draw(_opt_pos),
        "max_retries": draw(st.none() | st.integers(0, 9)),
        "max_attempts": draw(st.integers(1, 20)),
        "max_model_s": draw(st.floats(min_value=0.1, max_value=1e5)),
        "prompt_variant": draw(st.sampled_from(sorted(VARIANTS))),
        "robot": robot,
        "temperature": draw(st.floats(0.0, 2.0)),
        "video": draw(st.sampled_from(VIDEO_POLICIES)),
        "overlays": tuple(draw(st.lists(st.sampled_from(OVERLAYS), unique=True, min_size=1))),
        "perception": draw(st.sampled_from(PERCEPTION_MODES)),
        "vision": draw(st.sampled_from(VISION_MODES)),
        "judge": draw(st.sampled_from(JUDGE_MODES)),
        "loop": loop,
        "track": draw(st.sampled_from(TRACK_MODES)),
        "between_attempts": "scene-reset"
        if loop == "trajgen"
        else draw(st.sampled_from(BETWEEN_ATTEMPTS)),
        "detector": draw(st.sampled_from(DETECTORS)),
        "out_dir": draw(st.sampled_from((Path("runs"), Path("/tmp/x y"), Path("a/b")))),
        "keep_files": draw(st.booleans()),
    }
    return EpisodeSpec.from_fields(**fields)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(specs())
def test_any_spec_reads_back_equal_from_json_and_toml(spec: EpisodeSpec) -> None:
    assert EpisodeSpec.from_json(spec.to_json()) == spec
    assert EpisodeSpec.from_toml(spec.to_toml()) == spec


def test_goal_alone_is_a_part_of_its_own() -> None:
    assert EpisodeSpec(goal=Goal(task="push_can_right")).goal.task == "push_can_right"


def test_every_field_has_one_line_of_help() -> None:
    from trajgen.agent.spec import FIELD_HELP

    assert set(FIELD_HELP) == set(field_names())
    assert all(text.strip() and "\n" not in text for text in FIELD_HELP.values())
