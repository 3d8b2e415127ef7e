"""An episode on a real robot's seam: a catalogue entry that runs on hardware, its
builder, a camera frame source. The robot here is the point robot of fakes.world (no
simulator behind the Robot protocol) and the camera replays a frame rendered once from a
scene; the loop, sandbox, perception, prompts and records are the real ones."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest

from fakes.world import PointRobot
from trajgen.agent import EpisodeConfig
from trajgen.llm import ScriptedLLM
from trajgen.perception import SimSegmenter
from trajgen.robots import GripperSpec
from trajgen.robots.catalog import ROBOTS, RealBuild, RobotEntry
from trajgen.sim import Frame, ObjectSpec, SceneSpec, World
from trajgen.tasks import get_task
from trajgen.trajectory import WorkspaceLimits
from trajgen.wiring import RobotSetupError, RunOptions, run_episode

ARM = "bench_arm"
CAN = (0.05, 0.55)

SEEN = """```python
detect_object("can")
path = np.linspace([0.0, 0.35, 0.4, 0.0], [0.05, 0.55, 0.2, 0.0], 30)
execute_trajectory(path[1:].tolist())
task_completed()
```"""
COMPLETED = "```python\ntask_completed()\n```"


def real_entry(name: str, build: RealBuild | None, needs: str) -> RobotEntry:
    """A catalogue entry of a real robot called name."""
    hand = GripperSpec(max_opening=0.05, finger_length=0.03, tip_below_tcp=0.0, pad_height=0.01)
    return RobotEntry(
        name=name,
        arm="a point",
        gripper="two fingers",
        hand=hand,
        limits=WorkspaceLimits(reach_min=0.2, reach_max=0.8),
        start_pose=(0.0, 0.35, 0.4, 0.0),
        wrist_turn_deg=330.0,
        runs="real",
        build=build,
        needs=needs,
    )


class ReplayedCamera:
    """A FrameSource that returns one recorded frame, re-stamped with the time asked."""

    def __init__(self, frame: Frame) -> None:
        self._frame = frame
        self.taken = 0

    def read(self) -> Frame:
        self.taken += 1
        f = self._frame
        return Frame(f.camera, f.rgb, f.depth, f.segmentation, f.labels, time=0.5 * self.taken)

    def close(self) -> None:
        pass


@pytest.fixture(scope="module")
def recorded() -> Frame:
    world = World(SceneSpec((ObjectSpec("can_1", "can", *CAN),)))
    try:
        return world.render("top", width=320, height=240)
    finally:
        world.close()


@pytest.fixture
def real_arm(monkeypatch: pytest.MonkeyPatch) -> Iterator[list[str]]:
    hosts: list[str] = []

    def connect(host: str, entry: RobotEntry) -> PointRobot:
        assert entry.name == ARM
        hosts.append(host)
        return PointRobot()

    monkeypatch.setitem(ROBOTS, ARM, real_entry(ARM, RealBuild(connect), "a bench"))
    yield hosts


def test_a_real_robot_runs_the_loop_with_a_camera_and_no_ground_truth(
    real_arm: list[str], recorded: Frame
) -> None:
    camera = ReplayedCamera(recorded)
    llm = ScriptedLLM([SEEN, COMPLETED])
    record = run_episode(
        get_task("push_can_right"), llm, config=EpisodeConfig(robot=ARM, max_attempts=1),
        robot_host="arm.local", segmenter=SimSegmenter(), run=RunOptions(camera=camera),
    )  # fmt: skip
    assert real_arm == ["arm.local"] and record.config.robot == ARM
    assert record.backend == "scripted" and record.success_ground_truth is None
    assert record.success_model is True and record.video is None
    attempt = record.attempts[0]
    (can,) = attempt.detections
    assert can.box is not None
    assert np.hypot(can.box.center[0] - CAN[0], can.box.center[1] - CAN[1]) < 0.01
    assert attempt.tracks is not None and can.name in attempt.tracks
    assert camera.taken == 2  # the start frame, and one after the motion


@pytest.mark.parametrize(
    ("host", "camera", "expected"),
    [
        (None, True, "give --robot-host HOST"),
        ("arm.local", False, "needs a camera"),
    ],
)
def test_a_real_robot_without_what_it_needs_is_refused_before_it_connects(
    real_arm: list[str], recorded: Frame, host: str | None, camera: bool, expected: str
) -> None:
    with pytest.raises(RobotSetupError, match=expected):
        run_episode(
            "push_can_right", ScriptedLLM([]), config=EpisodeConfig(robot=ARM),
            robot_host=host, segmenter=SimSegmenter(),
            run=RunOptions(camera=ReplayedCamera(recorded) if camera else None),
        )  # fmt: skip
    assert real_arm == []


def test_a_catalogue_robot_without_a_builder_names_what_it_needs(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setitem(ROBOTS, "far_arm", real_entry("far_arm", None, "pip install x"))
    with pytest.raises(RobotSetupError, match=r"cannot build it \(it needs pip install x\)"):
        run_episode("push_can_right", config=EpisodeConfig(robot="far_arm"), robot_host="h")
