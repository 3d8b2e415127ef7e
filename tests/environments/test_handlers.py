"""The parts both environments share: a trajectory with gripper values followed in
stretches, nothing moving when a pose is bad, and each object tracked once."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

import pytest

from fakes.world import PointRobot
from trajgen.environments.detections import track_new
from trajgen.environments.handlers import follow
from trajgen.perception import Detection
from trajgen.trajectory import GRIPPER_CLOSED, GRIPPER_OPEN, TrajectoryError

OPEN, CLOSED = GRIPPER_OPEN, GRIPPER_CLOSED


def test_gripper_values_split_the_trajectory_where_they_change() -> None:
    robot = PointRobot()
    entered: list[bool] = []  # the gripper state as each stretch of motion began

    @contextmanager
    def moving() -> Iterator[None]:
        entered.append(robot.gripper_state().closed)
        yield

    poses = [[0.0, 0.36, 0.38, 0.0, g] for g in (OPEN, OPEN, CLOSED, CLOSED, OPEN)]
    follow(robot, poses, with_gripper=True, moving=moving)
    assert [len(a) for a in robot.executed] == [2, 2, 1]
    assert entered == [False, True, False]
    assert not robot.gripper_state().closed
    follow(robot, [[0.0, 0.36, 0.38, 0.0]], with_gripper=False, moving=moving)
    assert [len(a) for a in robot.executed] == [2, 2, 1, 1] and len(entered) == 4


def test_a_bad_pose_anywhere_moves_nothing_and_leaves_the_gripper() -> None:
    robot = PointRobot()
    poses = [
        [0.0, 0.36, 0.38, 0.0, CLOSED],
        [0.0, 0.36, 0.38, 0.0, OPEN],
        [0.0, 0.36, -0.5, 0.0, OPEN],
    ]
    with pytest.raises(TrajectoryError):
        follow(robot, poses, with_gripper=True)
    assert robot.executed == [] and not robot.gripper_state().closed


def test_an_object_found_again_under_another_name_is_tracked_once() -> None:
    tracked = [Detection("can", seg_ids=(3,))]
    track_new(tracked, [Detection("object 2", seg_ids=(3,)), Detection("bowl", seg_ids=(5,))])
    assert [d.name for d in tracked] == ["can", "bowl"]
    track_new(tracked, [Detection("bowl"), Detection("apple"), Detection("apple")])
    assert [d.name for d in tracked] == ["can", "bowl", "apple"]  # no ids: by name
