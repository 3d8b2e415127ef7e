"""A whole episode on the real-Franka path: run_episode on FrankyRobot connected to
franky-sim (the `server` fixture), seeing through a recorded camera frame of a simulated
scene (write_recording, replayed by HoldLastFrame) segmented by a colour-threshold
stand-in for a learned model, driven by a scripted model (labelled: not a language
model). The loop, sandbox, perception, tracker, prompts and records are the real ones.
The tests skip only when the franky extra is not installed (the module takes about 25 s
with the server's start: fast tier)."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterator, Sequence
from pathlib import Path

import numpy as np
import pytest

from perception.standins import ColourModel
from robots.franky_server import SKIP_REASON, SimServer
from trajgen.agent import EpisodeConfig
from trajgen.agent.runner import SandboxRunner
from trajgen.environments import HoldLastFrame
from trajgen.llm import Message, ScriptedLLM
from trajgen.perception import ModelSegmenter, RecordedSource, write_recording
from trajgen.robots import FrankyRobot, RobotMotionError, connect_franky
from trajgen.robots.base import RobotState
from trajgen.robots.catalog import ROBOTS, RealBuild, RobotEntry
from trajgen.sim import ObjectSpec, SceneSpec, World
from trajgen.tasks import get_task
from trajgen.wiring import RobotSetupError, RunOptions, run_episode

CAN = (0.0, 0.5)  # m, where the recorded scene's can stands (above franky-sim's cube)
GOAL = [0.0, 0.5, 0.25, 0.0]  # m, rad: above the can

DETECT = '```python\ndetect_object("can")\n```'
MOVE = f"""```python
path = np.linspace([0.0, 0.35, 0.4, 0.0], {GOAL}, 16)
execute_trajectory(path[1:].tolist())
```"""
TOO_NEAR = """```python
path = np.linspace([0.0, 0.5, 0.25, 0.0], [0.0, 0.26, 0.25, 0.0], 13)
execute_trajectory(path[1:].tolist())
```"""
COMPLETED = "```python\ntask_completed()\n```"


@pytest.fixture(scope="module")
def recording(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """One top-camera frame (rgb, depth, calibration; no segmentation) of a can."""
    world = World(SceneSpec((ObjectSpec("can_1", "can", *CAN),)))
    try:
        frame = world.render("top", width=320, height=240, segmentation=False)
    finally:
        world.close()
    return write_recording(tmp_path_factory.mktemp("camera") / "rec", [frame])


@pytest.fixture
def connected(monkeypatch: pytest.MonkeyPatch) -> Iterator[list[FrankyRobot]]:
    """The catalogue's franky builder, keeping each robot it connects for the test to read."""
    robots: list[FrankyRobot] = []
    entry = ROBOTS["franky"]
    build = entry.build
    assert isinstance(build, RealBuild)

    def connect(host: str, entry: RobotEntry) -> FrankyRobot:
        robots.append(connect_franky(host, entry))
        return robots[-1]

    monkeypatch.setitem(
        ROBOTS,
        "franky",
        dataclasses.replace(entry, build=dataclasses.replace(build, make=connect)),
    )
    yield robots


def _pose_error(state: RobotState, wanted: Sequence[float]) -> tuple[float, float]:
    """m and deg between the controlled point and a pose [x, y, z, yaw]."""
    p = state.pose.to_list()
    d = float(np.linalg.norm(np.array(p[:3]) - np.array(wanted[:3])))
    return d, abs(math.degrees(math.remainder(p[3] - wanted[3], math.pi)))


def test_an_episode_runs_on_franky_from_a_recorded_frame(
    server: SimServer, recording: Path, connected: list[FrankyRobot], tmp_path: Path
) -> None:
    seen: dict[str, object] = {}

    def move(messages: Sequence[Message]) -> str:
        seen["after detect"] = messages[-1].content
        return MOVE

    def too_near(messages: Sequence[Message]) -> str:
        seen["moved"] = connected[0].state()
        seen["true pose"] = server.true_pose()
        return TOO_NEAR

    def complete(messages: Sequence[Message]) -> str:
        seen["after refusal"] = messages[-1].content
        seen["refused"] = connected[0].state()
        return COMPLETED

    llm = ScriptedLLM([DETECT, move, too_near, complete, COMPLETED])
    camera = HoldLastFrame(RecordedSource(recording))
    record = run_episode(
        get_task("push_can_right"), llm, config=EpisodeConfig(robot="franky", max_attempts=1),
        robot_host=server.host, out_dir=tmp_path,
        segmenter=ModelSegmenter(ColourModel({"can": "red"})), run=RunOptions(camera=camera),
    )  # fmt: skip
    camera.close()
    assert record.config.robot == "franky" and record.backend == "scripted"
    assert record.success_ground_truth is None and record.success_model is True
    assert len(list(tmp_path.glob("push_can_right-trial0-seed0-franky-*.json"))) == 1
    attempt = record.attempts[0]
    # the detection: the can of the recorded frame, printed to the model
    (can,) = attempt.detections
    assert can.box is not None
    assert math.hypot(can.box.center[0] - CAN[0], can.box.center[1] - CAN[1]) < 0.01
    printout = attempt.turns[0].blocks[0].output
    assert "can" in printout and printout.strip() in str(seen["after detect"])
    # the arm reached the commanded poses, by the robot's state and the physics' own
    moved = seen["moved"]
    assert isinstance(moved, RobotState)
    d, dyaw = _pose_error(moved, GOAL)
    assert d < 0.002 and dyaw < 1.0, moved
    true = np.asarray(seen["true pose"])
    assert float(np.linalg.norm(true[:3] - np.array(GOAL[:3]))) < 0.002
    # a pose inside reach_min was refused before anything moved; the model was told why
    refused = attempt.turns[2].blocks[0]
    assert refused.error_type == "TrajectoryError" and refused.error is not None
    assert "outside the arm's reach" in refused.error
    assert "outside the arm's reach" in str(seen["after refusal"])
    after = seen["refused"]
    assert isinstance(after, RobotState)
    assert np.abs(np.array(after.joints) - np.array(moved.joints)).max() < 1e-3
    # the tracker's table over the frames read after each action names the can
    assert attempt.tracks is not None and can.name in attempt.tracks
    # the episode let go of the robot: another client can connect
    connect_franky(server.host, connect_timeout=5.0).close()


def test_the_robot_is_let_go_when_the_episode_fails(
    server: SimServer, recording: Path, connected: list[FrankyRobot]
) -> None:
    def fail(messages: Sequence[Message]) -> str:
        raise RuntimeError("the scripted model stops here")

    camera = HoldLastFrame(RecordedSource(recording))
    with pytest.raises(RuntimeError, match="stops here"):
        run_episode(
            "push_can_right", ScriptedLLM([DETECT, fail]),
            config=EpisodeConfig(robot="franky", max_attempts=1), robot_host=server.host,
            segmenter=ModelSegmenter(ColourModel({"can": "red"})), run=RunOptions(camera=camera),
        )  # fmt: skip
    assert len(connected) == 1
    connect_franky(server.host, connect_timeout=5.0).close()


def test_no_franky_at_the_host_is_a_one_line_setup_error(recording: Path) -> None:
    pytest.importorskip("franky", reason=SKIP_REASON)
    host = "127.0.0.254"  # a loopback address nobody listens on
    with pytest.raises(RobotSetupError, match=r"franky-sim -s mujoco") as err:
        run_episode(
            "push_can_right", ScriptedLLM([]), config=EpisodeConfig(robot="franky"),
            robot_host=host, segmenter=ModelSegmenter(ColourModel({"can": "red"})),
            run=RunOptions(camera=HoldLastFrame(RecordedSource(recording))),
        )  # fmt: skip
    assert "\n" not in str(err.value) and host in str(err.value)


def test_a_motion_error_of_a_number_trajectory_is_the_models_feedback() -> None:
    def stops(trajectory: object) -> None:
        raise RobotMotionError("the arm stopped while following the trajectory: a reflex")

    runner = SandboxRunner({"execute_trajectory": stops}, motion_errors=(RobotMotionError,))
    try:
        block = runner.run_trajectory([[0.0, 0.4, 0.3, 0.0]])
    finally:
        runner.close()
    assert block.error_type == "RobotMotionError"
    assert block.error is not None and "a reflex" in block.error
