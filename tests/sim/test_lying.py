import math

import mujoco
import numpy as np
import pytest

from trajgen.sim import ObjectSpec, SceneError, SceneSpec, World


@pytest.mark.parametrize("yaw", [0.0, 0.7, math.pi / 2, -2.5])
def test_a_lying_bottle_rests_on_its_side_pointing_along_yaw(yaw: float) -> None:
    world = World(
        SceneSpec((ObjectSpec("b", "bottle", 0.1, 0.5, yaw=yaw, lying=True),)), robot=None
    )
    start = world.object_pose("b").pos.copy()
    world.step_for(0.5)
    pose = world.object_pose("b")
    mat = np.zeros(9)
    mujoco.mju_quat2Mat(mat, pose.quat)
    axis = mat.reshape(3, 3)[:, 2]
    assert abs(axis[2]) < 0.02  # horizontal
    assert np.dot(axis[:2], [math.cos(yaw), math.sin(yaw)]) > 0.999
    assert np.linalg.norm(pose.pos - start) < 0.002  # it neither fell nor rolled
    world.close()


def test_a_mesh_kind_cannot_be_laid_down() -> None:
    with pytest.raises(SceneError, match="banana"):
        World(SceneSpec((ObjectSpec("b", "banana", 0.1, 0.5, lying=True),)), robot=None)
