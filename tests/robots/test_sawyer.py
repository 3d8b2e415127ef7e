"""The simulated Sawyer with a Robotiq 2F-85: model, tcp convention, IK, grasp, facts, refusal."""

import math

import numpy as np
import pytest

from trajgen.agent import EpisodeConfig, SilentObserver
from trajgen.cli.demo import line
from trajgen.robots import Robot, SimArm, robot_entry
from trajgen.sim import ObjectSpec, SceneSpec, World, get_robot_model
from trajgen.sim.meshes import extent_along_z
from trajgen.trajectory import TrajectoryError, WorkspaceLimits
from trajgen.wiring import RunOptions, run_episode

SAWYER = get_robot_model("sawyer")
ENTRY = robot_entry("sawyer")


@pytest.fixture(scope="module")
def arm() -> SimArm:
    return SimArm(World(SceneSpec((ObjectSpec("can", "can", 0.0, 0.5),)), robot="sawyer"))


@pytest.fixture
def fresh(arm: SimArm) -> SimArm:
    arm.world.reset()
    return arm


def _gripper_extent(world: World, bodies: tuple[str, ...]) -> float:
    """m, how far out from the gripper base (along its z axis) the colliding geoms of
    bodies reach now."""
    prefix = SAWYER.prefix + "gripper/"
    names = frozenset(prefix + b for b in bodies)
    return extent_along_z(world.model, world.data, prefix + "base", names)


def test_the_model_compiles_with_the_arm_and_gripper_in_the_scene(fresh: SimArm) -> None:
    w = fresh.world
    m = w.model
    assert isinstance(fresh, Robot)
    assert len(w.arm_qpos_adr) == 7 and len(w.arm_act) == 7
    assert fresh.info.name == "sawyer" and fresh.info.gripper == "Robotiq 2F-85 (MuJoCo Menagerie)"
    assert fresh.info.runs == "simulation" and fresh.limits == ENTRY.limits
    assert ENTRY.model == SAWYER.name
    robot_bodies = {
        b for b in range(m.nbody) if m.body(b).name.startswith(SAWYER.prefix) and b != 0
    }
    groups = {int(m.geom_group[g]) for g in range(m.ngeom) if m.geom_bodyid[g] in robot_bodies}
    assert groups == {2, 3}  # drawn robot parts; collision shapes are never drawn
    assert w.built.robot_geom_ids and all(
        m.geom_bodyid[g] in robot_bodies for g in w.built.robot_geom_ids
    )
    assert all(m.body_gravcomp[b] == 1.0 for b in robot_bodies)
    # at rest at home: the servos hold the start pose
    w.step_for(0.5)
    assert fresh.ee_pose().to_list() == pytest.approx(list(ENTRY.start_pose), abs=1e-3)


def test_tcp_site_is_between_the_pads_closing_along_x_pointing_down(fresh: SimArm) -> None:
    w = fresh.world
    d = w.data
    rot = d.site_xmat[w.tcp_site].reshape(3, 3)
    assert rot[:, 2] == pytest.approx([0.0, 0.0, -1.0], abs=1e-3)  # z out of the palm: down
    assert rot[:, 0] == pytest.approx([1.0, 0.0, 0.0], abs=1e-3)  # yaw 0: closes along x
    pads = d.geom_xpos[w.pad_geom_ids]
    mid, across = pads.mean(axis=0), pads[0] - pads[1]
    tcp = d.site_xpos[w.tcp_site]
    assert abs(float(np.dot(across / np.linalg.norm(across), rot[:, 0]))) > 0.999
    assert np.linalg.norm((mid - tcp)[:2]) < 1e-3  # on the line between the pads


@pytest.mark.parametrize("yaw", [-2.8, -1.2, 0.0, 1.0, 2.6])
def test_ik_reaches_top_down_poses_at_several_yaws(fresh: SimArm, yaw: float) -> None:
    target = [0.15, 0.5, 0.12, yaw]
    _, qs = fresh.plan(line(fresh.ee_pose().to_list(), target, 40))
    pos, _ = fresh.ik.site_pose(qs[-1])
    assert np.linalg.norm(pos - np.array(target[:3])) < 1e-3
    result = fresh.execute(line(fresh.ee_pose().to_list(), target, 40))
    assert result.settled and result.final_error < 2e-3
    got = fresh.ee_pose()
    assert math.remainder(got.yaw - yaw, 2 * math.pi) == pytest.approx(0.0, abs=0.01)


def test_gripper_grasps_and_lifts_the_can(fresh: SimArm) -> None:
    w = fresh.world
    top = w.built.object("can").height
    fresh.execute(line(fresh.ee_pose().to_list(), [0.0, 0.5, top + 0.1, 0.0], 40))
    fresh.execute(line(fresh.ee_pose().to_list(), [0.0, 0.5, top - 0.03, 0.0], 30))
    s = fresh.close_gripper()
    assert s.closed and s.holding and s.width == pytest.approx(0.066, abs=3e-3)
    z0 = w.object_pose("can").pos[2]
    fresh.execute(line(fresh.ee_pose().to_list(), [0.0, 0.5, top + 0.1, 0.0], 30))
    z_lift = w.object_pose("can").pos[2]
    w.start_recording()
    w.step_for(1.0)
    tr = w.stop_recording().trace
    assert z_lift - z0 > 0.12
    assert z_lift - w.object_pose("can").pos[2] < 0.002  # held still for 1 s
    assert tr.gripper_closed.all() and tr.gripper_width.min() > 0.06
    assert not tr.touching_table[:, tr.index("can")].any()


def test_gripper_facts_are_those_measured_on_the_model(fresh: SimArm) -> None:
    g = fresh.gripper
    w = fresh.world
    rot = w.data.xmat[w.model.body(SAWYER.prefix + "gripper/base").id].reshape(3, 3)
    base = w.data.xpos[w.model.body(SAWYER.prefix + "gripper/base").id]
    tcp_out = float((w.data.site_xpos[w.tcp_site] - base) @ rot[:, 2])
    assert g.max_opening == 0.085  # the 2F-85's rated stroke
    assert w.gripper_width() == pytest.approx(0.087, abs=1e-3)  # the model's pads open
    # the palm: the inner links between the fingers reach this far out when open
    palm = _gripper_extent(w, ("left_spring_link", "right_spring_link"))
    assert g.finger_length == pytest.approx(tcp_out - palm, abs=1e-3)
    pads = _gripper_extent(w, ("left_pad",))
    assert pads == pytest.approx(tcp_out, abs=0.002)  # open, the pads end at the tcp
    s = fresh.close_gripper()
    assert s.width < 0.002 and not s.holding
    tips = _gripper_extent(w, ("left_follower", "right_follower", "left_pad", "right_pad"))
    assert g.tip_below_tcp == pytest.approx(tips - tcp_out, abs=1e-3)
    s = fresh.open_gripper()
    assert not s.closed and s.width == pytest.approx(0.087, abs=1e-3)


def test_execute_refuses_an_unreachable_pose_before_moving(fresh: SimArm) -> None:
    w = fresh.world
    q0, t0 = w.data.qpos.copy(), w.time
    start = fresh.ee_pose().to_list()
    off_table = [ENTRY.limits.x_max + 0.05, 0.5, 0.1, 0.0]
    with pytest.raises(TrajectoryError, match=r"pose 4\d has x = 0\.6\d\d m, outside"):
        fresh.execute(line(start, off_table, 50))
    # inside a wider box the IK finds the pose out of the arm's reach, again before motion
    wide = SimArm(w, limits=WorkspaceLimits(y_max=1.6))
    with pytest.raises(TrajectoryError, match="out of the arm's reach") as e:
        wide.execute(line(start, [0.0, 1.55, 0.3, 0.0], 200))
    assert e.value.index is not None and e.value.index > 0
    assert w.time == t0 and np.array_equal(w.data.qpos, q0)


@pytest.mark.slow
@pytest.mark.parametrize("task", ["place_apple_in_bowl", "push_can_right"])
def test_task_references_succeed_on_the_sawyer(task: str) -> None:
    # assembled by the wiring for --robot sawyer: the prompt states the Sawyer's facts
    rec = run_episode(
        task,
        seed=1,
        config=EpisodeConfig(video=False, max_attempts=1, robot="sawyer"),
        run=RunOptions(SilentObserver()),
    )
    assert rec.scripted_reference
    assert rec.config.robot == "sawyer"
    prompt = "\n".join(m.content for m in rec.attempts[0].messages)
    assert "0.085" in prompt, "the prompt states the 2F-85's opening, from the robot"
    assert rec.success_ground_truth, rec.attempts[-1].ground_truth
