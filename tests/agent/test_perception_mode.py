"""Perception is an episode setting: the camera's boxes, or the simulator's geometry
through the same detect_object printout; every bench variant field changes the episode."""

from __future__ import annotations

import dataclasses

import pytest
from typer.testing import CliRunner

from trajgen.agent import EpisodeConfig, SilentObserver
from trajgen.agent.config import PERCEPTION_MODES
from trajgen.baselines.primitives import CapPrimitives
from trajgen.bench import BenchEpisode, Variant
from trajgen.cli.app import app
from trajgen.environments.sim import SimEnvironment
from trajgen.llm import ScriptedLLM
from trajgen.perception import parse_printout
from trajgen.robots.catalog import ROBOTS
from trajgen.tasks import episode_rng, get_task
from trajgen.wiring import RunOptions, run_episode, sim_environment


def _config(v: Variant) -> EpisodeConfig:
    return BenchEpisode("x", v, "push_can_right", 0, 0).spec().config


def _env(task_id: str, perception: str) -> SimEnvironment:
    task = get_task(task_id)
    scene = task.build_scene(episode_rng(task.id, 0, 0))
    return sim_environment(task, scene, EpisodeConfig(video=False, perception=perception))


def _printout(task_id: str, perception: str, query: str) -> str:
    env = _env(task_id, perception)
    try:
        env.begin_attempt(0)
        return env.detect_object(query).text
    finally:
        env.close()


def test_ground_truth_prints_the_true_geometry_in_the_camera_format() -> None:
    camera = _printout("open_bottle_cap", "camera", "bottle cap")
    truth = _printout("open_bottle_cap", "ground-truth", "bottle cap")
    [cam_det] = parse_printout(camera)[0].detections
    [true_det] = parse_printout(truth)[0].detections
    assert cam_det.name == true_det.name == "bottle cap"
    # the cap is 2.4 cm tall on a neck the top camera cannot see
    assert true_det.height == pytest.approx(0.024, abs=0.001)
    assert true_det.bottom == pytest.approx(0.18, abs=0.002)
    assert cam_det.height > true_det.height + 0.02
    assert cam_det.top == pytest.approx(true_det.top, abs=0.003)
    assert (cam_det.x, cam_det.y) == pytest.approx((true_det.x, true_det.y), abs=0.003)
    assert camera.splitlines()[0] == truth.splitlines()[0]


def test_unknown_perception_mode_names_the_valid_ones() -> None:
    with pytest.raises(ValueError, match="camera, ground-truth"):
        EpisodeConfig(perception="lidar")
    with pytest.raises(ValueError, match="camera, ground-truth"):
        Variant(perception="ground_truth")
    assert PERCEPTION_MODES == ("camera", "ground-truth")


def test_the_baseline_measures_objects_as_the_perception_mode_does() -> None:
    boxes = {}
    for mode in PERCEPTION_MODES:
        env = _env("open_bottle_cap", mode)
        try:
            env.begin_attempt(0)
            boxes[mode] = CapPrimitives(env).get_obj_box("bottle cap")
        finally:
            env.close()
    assert boxes["ground-truth"]["height"] == pytest.approx(0.024, abs=0.001)
    assert boxes["camera"]["height"] > 0.045  # the neck under the cap is hidden from above
    assert boxes["camera"]["top"] == pytest.approx(boxes["ground-truth"]["top"], abs=0.003)


DETECT = '```python\ndetect_object("bottle cap")\n```'
DONE = "```python\ntask_completed()\n```"
ALTERNATIVES: dict[str, object] = {
    "llm": "null",
    "prompt_variant": "output_numbers",
    "method": "cap",
    "replanning": False,
    "perception": "ground-truth",
    "attempts": 1,
    "vision": "every-detect",
    "judge": "frames",
    "robot": "second_arm",
    "loop": "paper",
    "track": "paper",
    "between_attempts": "arm-home",
    "settings": (("max_turns", 6),),
}
"""For each field of a bench Variant, another value than the default ("second_arm": a
catalogue entry the test adds, a copy of the Panda's under another name)."""


def test_every_variant_field_but_the_label_changes_the_episode_config_or_model(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setitem(
        ROBOTS, "second_arm", dataclasses.replace(ROBOTS["panda"], name="second_arm")
    )
    fields = {f.name for f in dataclasses.fields(Variant)} - {"label"}
    assert fields == set(ALTERNATIVES), "a new Variant field needs an entry here"
    for name, value in ALTERNATIVES.items():
        if name == "llm":
            continue  # the model itself (checked by the episode below)
        # the trajgen loop re-plans only after a scene reset: arm-home is varied under loop paper
        base = Variant(loop="paper") if name == "between_attempts" else Variant()
        other = dataclasses.replace(base, **{name: value})
        assert _config(other) != _config(base), name
        assert other.name != base.name, name
    assert dataclasses.replace(Variant(), label="x").name == Variant().name


def test_the_perception_field_changes_what_the_model_reads() -> None:
    outputs = []
    for mode in PERCEPTION_MODES:
        llm = ScriptedLLM([DETECT, DONE, DONE, "summary"] * 3, model="probe")
        rec = run_episode(
            "open_bottle_cap", llm, config=EpisodeConfig(video=False, perception=mode,
                                                         max_attempts=1),
            run=RunOptions(SilentObserver()),
        )  # fmt: skip
        outputs.append(rec.attempts[0].turns[0].blocks[0].output)
        assert rec.config.perception == mode
    assert outputs[0] != outputs[1]
    assert all("bottle cap: position" in o for o in outputs)


@pytest.mark.parametrize(
    "args",
    [
        ["run", "--task", "pick_rightmost_can", "--perception", "lidar"],
        ["bench", "--tasks", "pick_rightmost_can", "--perception", "lidar", "--db", "unused.db"],
    ],
)
def test_the_cli_names_the_valid_perception_modes(args: list[str]) -> None:
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 2
    assert "camera, ground-truth" in " ".join(result.output.split())
