"""The success check's table in the simulated world, per track mode: paper holds the
detected objects at every 20th pose of the arm's motion (and the scene as first
detected), nothing else; dense is this project's table."""

from __future__ import annotations

import pytest

from trajgen.agent import EpisodeConfig
from trajgen.environments.motion_frames import PAPER_FRAME_EVERY
from trajgen.environments.sim import SimEnvironment
from trajgen.perception import parse_track_table
from trajgen.robots import CONTROL_PERIOD
from trajgen.tasks import episode_rng, get_task
from trajgen.wiring import sim_environment

TASK = "push_can_right"


def _acted(track: str) -> SimEnvironment:
    """Detect the can, follow 100 poses, close and open the gripper, rest 2 s."""
    task = get_task(TASK)
    config = EpisodeConfig(video=False, track=track)
    env = sim_environment(task, task.build_scene(episode_rng(TASK, 0)), config)
    env.begin_attempt(0)
    env.detect_object("can")
    home = env.robot.ee_pose()
    poses = [[home.x, home.y, home.z - 0.1 * k / 100, home.yaw] for k in range(1, 101)]
    t0 = env.world.time
    env.execute_trajectory(poses)
    env.moved_s = env.world.time - t0  # type: ignore[attr-defined]
    env.close_gripper()
    env.open_gripper()
    env.world.step_for(2.0)
    return env


def test_the_paper_table_has_a_row_per_20_poses_of_motion() -> None:
    env = _acted("paper")
    try:
        table = env.tracks()
        tracks = parse_track_table(table)
        (can,) = tracks.values()  # the detected can only: no gripper track
        moved: float = env.moved_s  # type: ignore[attr-defined]
        every_s = PAPER_FRAME_EVERY * CONTROL_PERIOD
        # the first frame, then one per 20 pose periods inside execute (the gripper's
        # and the rest's seconds render nothing)
        assert len(can.positions) == 1 + int(moved / every_s + 1e-6)
        assert len(can.positions) <= 1 + int((moved + 0.1) / every_s)
        assert "width" not in table and "t:" not in table and "top" not in table
    finally:
        env.close()


def test_the_dense_table_stays_this_projects() -> None:
    env = _acted("dense")
    try:
        table = env.tracks()
        assert table.startswith("Tracked objects (camera). t: s since the attempt began.")
        (can,) = parse_track_table(table).values()
        assert can.t[-1] == pytest.approx(env.sim_time(), abs=0.25)  # rests included
    finally:
        env.close()
