import json
import math

import numpy as np
import pytest
from typer.testing import CliRunner

from trajgen.cli.app import app
from trajgen.cli.demo import line, run_demo
from trajgen.robots import CONTROL_PERIOD, Robot, SimPanda
from trajgen.sim import ObjectSpec, SceneSpec, World
from trajgen.trajectory import TrajectoryError


@pytest.fixture(scope="module")
def robot() -> SimPanda:
    world = World(SceneSpec((ObjectSpec("can", "can", 0.0, 0.5),)))
    return SimPanda(world)


@pytest.fixture
def fresh(robot: SimPanda) -> SimPanda:
    robot.world.reset()
    return robot


def test_is_a_robot_with_gripper_data(fresh: SimPanda) -> None:
    assert isinstance(fresh, Robot)
    g = fresh.gripper
    assert g.max_opening == pytest.approx(0.08)
    assert 0.03 < g.finger_length < 0.06 and 0.0 < g.tip_below_tcp < 0.015
    assert fresh.ee_pose().to_list() == pytest.approx([0.0, 0.35, 0.4, 0.0], abs=1e-3)


def test_follows_a_trajectory_and_fewer_points_are_faster(fresh: SimPanda) -> None:
    start = fresh.ee_pose().to_list()
    end = [0.25, 0.55, 0.15, 0.6]
    r100 = fresh.execute(line(start, end, 100))
    assert r100.settled and r100.final_error < 1e-3
    assert fresh.ee_pose().to_list() == pytest.approx(end, abs=2e-3)
    assert 100 * CONTROL_PERIOD <= r100.duration <= 100 * CONTROL_PERIOD + 1.0
    r20 = fresh.execute(line(fresh.ee_pose().to_list(), start, 20))
    assert r20.settled and r20.duration < r100.duration / 2


def test_tracks_the_path_between_poses(fresh: SimPanda) -> None:
    w = fresh.world
    poses = [
        [0.15 * math.sin(a), 0.5 + 0.15 * math.cos(a), 0.25, 0.0]
        for a in np.linspace(0, 2 * math.pi, 101)
    ]
    fresh.execute(line(fresh.ee_pose().to_list(), poses[0], 20))
    w.start_recording()
    fresh.execute(poses)
    tcp = w.stop_recording().trace.tcp
    path = np.array(poses)[:, :3]
    dist = np.min(np.linalg.norm(tcp[:, None, :3] - path[None], axis=2), axis=1)
    assert dist.max() < 0.01  # within 1 cm of the commanded polyline's vertices


@pytest.mark.parametrize(
    ("bad", "match"),
    [
        ([[0.0, 0.35, 0.4]], "pose 0 has 3 values"),
        ([[0.0, 0.35, 0.39, 0.0], [0.0, 0.35, math.nan, 0.0]], "pose 1 has a non-finite z"),
        ([[0.0, 0.35, 0.35, 0.0], [0.0, 0.35, -0.01, 0.0]], "pose 1 has z = -0.010 m, below"),
        ([[0.0, 0.35, 0.4, 0.0], [0.7, 0.35, 0.4, 0.0]], "pose 1 has x = 0.700 m, outside"),
        ([[0.0, 0.35, 0.4, 4.0]], "pose 0 has yaw = 4.000 rad"),
        (
            [[0.0, 0.6, 0.4, 0.0]],
            "pose 0 is 0.250 m from where the gripper is now, \\[0.000, 0.350, 0.400\\]",
        ),
    ],
)
def test_bad_input_raises_before_anything_moves(
    fresh: SimPanda, bad: list[list[float]], match: str
) -> None:
    w = fresh.world
    q0, t0 = w.data.qpos.copy(), w.time
    with pytest.raises(TrajectoryError, match=match):
        fresh.execute(bad)
    assert np.array_equal(w.data.qpos, q0) and w.time == t0


def test_unreachable_pose_names_its_index(fresh: SimPanda) -> None:
    w = fresh.world
    poses = line(fresh.ee_pose().to_list(), [0.58, 0.84, 0.45, 0.0], 12)
    q0 = w.data.qpos.copy()
    with pytest.raises(TrajectoryError, match=r"pose \d+ \[.*\] is out of the arm's reach") as e:
        fresh.execute(poses)
    assert e.value.index is not None and e.value.index > 0
    assert "every yaw is reachable where the horizontal distance" in str(e.value)
    assert np.array_equal(w.data.qpos, q0)


def test_wrist_twist_past_the_joint_limit_says_regrasp(fresh: SimPanda) -> None:
    start = fresh.ee_pose().to_list()
    yaws = np.linspace(0.0, math.radians(400), 80)
    poses = [[start[0], start[1], start[2], math.remainder(y, 2 * math.pi)] for y in yaws]
    with pytest.raises(TrajectoryError, match="regrasp"):
        fresh.execute(poses)


def test_yaw_symmetry_reports_the_commanded_yaw(fresh: SimPanda) -> None:
    start = fresh.ee_pose().to_list()
    poses = [[start[0], start[1], start[2], y] for y in np.linspace(0, 3.0, 30)]
    fresh.execute(poses)
    assert fresh.ee_pose().yaw == pytest.approx(3.0, abs=0.01)
    fresh.execute([[start[0], start[1], start[2], -3.0]])
    assert fresh.ee_pose().yaw == pytest.approx(-3.0, abs=0.01)
    fresh.home()
    assert fresh.ee_pose().to_list() == pytest.approx([0.0, 0.35, 0.4, 0.0], abs=2e-3)


def test_gripper_closes_on_nothing_and_opens(fresh: SimPanda) -> None:
    s = fresh.close_gripper()
    assert s.closed and s.width < 0.002 and not s.holding
    s = fresh.open_gripper()
    assert not s.closed and s.width == pytest.approx(0.08, abs=1e-3)


def test_grasp_and_lift_holds(fresh: SimPanda) -> None:
    w = fresh.world
    fresh.execute(line(fresh.ee_pose().to_list(), [0.0, 0.5, 0.2, 0.0], 40))
    fresh.execute(line(fresh.ee_pose().to_list(), [0.0, 0.5, 0.085, 0.0], 30))
    s = fresh.close_gripper()
    assert s.holding and s.width == pytest.approx(0.066, abs=2e-3)
    z0 = 0.06
    fresh.execute(line(fresh.ee_pose().to_list(), [0.0, 0.5, 0.185, 0.0], 30))
    z_lift = w.object_pose("can").pos[2]
    w.start_recording()
    w.step_for(1.0)
    tr = w.stop_recording().trace
    z_hold = w.object_pose("can").pos[2]
    assert z_lift - z0 > 0.095
    assert z_lift - z_hold < 0.002
    i = tr.index("can")
    assert tr.touching_robot[:, i].all() and not tr.touching_table[:, i].any()
    assert tr.gripper_closed.all()


def test_demo_lifts_the_can() -> None:
    result = run_demo(out_dir=None)
    assert result.lifted_m > 0.09 and result.slip_m < 0.002 and result.video is None


@pytest.mark.slow
def test_demo_command_prints_json_and_writes_the_video(tmp_path) -> None:  # type: ignore[no-untyped-def]
    out = CliRunner().invoke(app, ["demo", "--json", "--out", str(tmp_path)])
    assert out.exit_code == 0, out.output
    result = json.loads(out.output.strip().splitlines()[-1])
    assert result["lifted_m"] > 0.09
    assert (tmp_path / "demo.mp4").stat().st_size > 10_000
    assert result["video"] == str(tmp_path / "demo.mp4")
