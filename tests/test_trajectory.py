"""Trajectory validation: each violation names the pose index, value and limit."""

from __future__ import annotations

import math

import numpy as np
import pytest

from trajgen.trajectory import DEFAULT_LIMITS, TrajectoryError, WorkspaceLimits, validate_trajectory


def straight(n: int, z: float = 0.1, step: float = 0.01) -> list[list[float]]:
    return [[-0.2 + i * step, 0.5, z, 0.0] for i in range(n)]


def test_valid_list_becomes_a_float_array_copy() -> None:
    poses = straight(500, step=0.0008)
    out = validate_trajectory(poses)
    assert out.shape == (500, 4) and out.dtype == np.float64
    arr = np.asarray(poses)
    out2 = validate_trajectory(arr)
    out2[0, 0] = 9.0
    assert arr[0, 0] == pytest.approx(-0.2)


@pytest.mark.parametrize(
    ("poses", "index", "fragment"),
    [
        ([[0.0, 0.5, 0.1]], 0, "pose 0 has 3 values"),
        ([[0.0, 0.5, 0.1, 0.0], 5], 1, "pose 1 is int 5"),
        ([[0.0, 0.5, 0.1, 0.0], [0.0, 0.5, math.nan, 0.0]], 1, "pose 1 has a non-finite z"),
        ([[0.0, 0.5, 0.1, math.inf]], 0, "non-finite yaw"),
        ([[0.0, 0.5, 0.1, 0.0], [0.0, 0.5, -0.01, 0.0]], 1, "z = -0.010 m, below the table"),
        ([[0.7, 0.5, 0.1, 0.0]], 0, "x = 0.700 m, outside the workspace: x must be in [-0.600"),
        ([[0.0, 0.1, 0.1, 0.0]], 0, "y = 0.100 m, outside the workspace"),
        ([[0.0, 0.5, 0.8, 0.0]], 0, "z = 0.800 m, outside the workspace"),
        ([[0.0, 0.5, 0.1, 4.0]], 0, "yaw = 4.000 rad"),
        ([[0.0, 0.5, 0.1, 0.0], [0.2, 0.5, 0.1, 0.0]], 1, "pose 1 is 0.200 m from pose 0"),
    ],
)
def test_violations_name_index_value_and_limit(
    poses: list[object], index: int, fragment: str
) -> None:
    with pytest.raises(TrajectoryError) as info:
        validate_trajectory(poses)
    assert fragment in str(info.value)
    assert info.value.index == index


def test_not_a_list_and_wrong_shapes() -> None:
    with pytest.raises(TrajectoryError, match="must be a list of poses, got str"):
        validate_trajectory("poses")
    with pytest.raises(TrajectoryError, match=r"shape \(N, 4\); got shape \(3,\)"):
        validate_trajectory(np.zeros(3))
    for empty in ([], np.zeros((0, 4))):
        with pytest.raises(TrajectoryError, match="the trajectory is empty"):
            validate_trajectory(empty)
    with pytest.raises(TrajectoryError, match="must be numbers"):
        validate_trajectory([["a", 0.5, 0.1, 0.0]])


def test_pose_count_is_bounded() -> None:
    limits = WorkspaceLimits(max_poses=100)
    validate_trajectory(straight(100, step=0.001), limits)
    with pytest.raises(TrajectoryError, match="101 poses; at most 100 are allowed"):
        validate_trajectory(straight(101, step=0.001), limits)
    with pytest.raises(TrajectoryError, match="at most 5000"):
        validate_trajectory(np.tile([0.0, 0.5, 0.1, 0.0], (10**6, 1)))


def test_first_pose_is_checked_against_the_current_position() -> None:
    validate_trajectory(straight(3), start=[-0.25, 0.5, 0.1])
    with pytest.raises(
        TrajectoryError,
        match=r"pose 0 is 0\.400 m from where the gripper is now, \[-0\.200, 0\.500, 0\.500\]",
    ):
        validate_trajectory(straight(3), start=[-0.2, 0.5, 0.5])


def test_the_reach_band_is_stated_and_validated() -> None:
    banded = WorkspaceLimits(reach_min=0.3, reach_max=0.7)
    assert "between 0.300 and 0.700 m" in banded.describe()
    assert "every yaw" not in DEFAULT_LIMITS.describe()
    with pytest.raises(ValueError, match="reach_min must be >= 0 and below reach_max"):
        WorkspaceLimits(reach_min=0.8, reach_max=0.7)


def test_gripper_column() -> None:
    out = validate_trajectory([[0.0, 0.5, 0.1, 0.0, 0], [0.0, 0.5, 0.1, 0.0, 1]], with_gripper=True)
    assert out.shape == (2, 5)
    one_or_zero = r"pose 1 has gripper = 0\.5.*1 \(open\) or 0 \(closed\)"
    with pytest.raises(TrajectoryError, match=one_or_zero):
        validate_trajectory([[0.0, 0.5, 0.1, 0.0, 0], [0.0, 0.5, 0.1, 0.0, 0.5]], with_gripper=True)
    with pytest.raises(TrajectoryError, match="must have 5 values"):
        validate_trajectory([[0.0, 0.5, 0.1, 0.0]], with_gripper=True)


def test_limits_describe_themselves() -> None:
    text = DEFAULT_LIMITS.describe()
    assert "x in [-0.600, 0.600] m" in text and "at most 5000 poses per call" in text


def test_the_circle_task_point_is_reachable() -> None:
    validate_trajectory([[0.0, 0.3, 0.0, 0.0]])


def test_a_refusal_states_only_what_was_told() -> None:
    from trajgen.trajectory import Told

    with pytest.raises(TrajectoryError) as caught:
        validate_trajectory([[0.0, 0.4, 0.3, 0.0], [0.0, 0.4, 0.9, 0.0]])
    full = caught.value
    assert (
        str(full) == "pose 1 has z = 0.900 m, outside the workspace: z must be in [0.000, 0.700] m"
    )
    told = full.as_told(Told(limits=False))
    assert str(told) == "pose 1 has z = 0.900 m, outside the workspace" and told.index == 1
    assert str(told.as_told(Told())) == str(full)  # the parts travel with it
    with pytest.raises(TrajectoryError) as caught:
        validate_trajectory([[0.0, 0.4, 0.3, 4.0]])
    assert "yaw must be in [-3.142, 3.142] rad" in str(caught.value.as_told(Told(limits=False)))
