"""The state log on a real simulated Panda: its rate in simulated time, the commanded pose
it records, a scene reset restarting its clock, its memory bound, and its file."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from trajgen.environments.state_log import (
    STATE_HZ,
    StateLog,
    StatesFileError,
    load_states,
    states_path,
)
from trajgen.robots import SimArm
from trajgen.sim import ObjectSpec, SceneSpec, World


@pytest.fixture(scope="module")
def logged() -> tuple[World, SimArm, StateLog]:
    world = World(SceneSpec((ObjectSpec("can", "can", 0.2, 0.5),)))
    arm = SimArm(world)
    log = StateLog(world, arm)
    arm.execute([[0.05, 0.4, 0.35, 0.0], [0.1, 0.42, 0.3, 0.2]])
    arm.close_gripper()
    log.begin_attempt(1)
    world.reset()
    world.step_for(0.5)
    return world, arm, log


def test_frames_at_the_rate_with_the_commands_of_their_time(
    logged: tuple[World, SimArm, StateLog],
) -> None:
    world, _arm, log = logged
    s = log.states()
    first = s.attempt == 0
    assert np.allclose(np.diff(s.time[first]), 1 / STATE_HZ, atol=world.model.opt.timestep)
    # the poses commanded, in order, then held while the arm settles and the gripper closes
    cmds = [tuple(np.round(c, 3)) for c in s.ee_command[first]]
    assert list(dict.fromkeys(cmds)) == [(0.05, 0.4, 0.35, 0.0), (0.1, 0.42, 0.3, 0.2)]
    assert s.gripper_command[first][0] == 0 and s.gripper_command[first][-1] == 1
    assert s.gripper[first][-1] < s.gripper[first][0]  # m: the fingers closed
    adr = world.arm_qpos_adr
    assert np.allclose(s.qpos[:, adr], s.joints)  # the joints are part of the full qpos
    # the reset starts the second attempt's clock at 0, its state the initial one
    second = s.attempt == 1
    assert s.time[second][0] == 0 and np.isclose(s.time[second][-1], 0.5, atol=1 / STATE_HZ)
    assert np.allclose(s.qpos[second][0], s.qpos[0], atol=1e-3)
    assert s.qpos.dtype == np.float32 and not s.truncated


def test_the_log_stops_at_its_memory_bound() -> None:
    world = World(SceneSpec((ObjectSpec("can", "can", 0.2, 0.5),)))
    width = 1 + 1 + world.model.nq + 7 + 1 + 4 + 1 + 7
    log = StateLog(world, SimArm(world), max_bytes=10 * 4 * width)
    world.step_for(1.0)
    s = log.states()
    assert s.frames == 10 and s.truncated


def test_the_file_round_trips_and_a_bad_one_says_so(
    logged: tuple[World, SimArm, StateLog], tmp_path: Path
) -> None:
    s = logged[2].states()
    path = states_path(tmp_path / "ep.json")
    assert path.name == "ep.states.npz"
    path.write_bytes(s.to_npz())
    back = load_states(path)
    assert back.joint_names == s.joint_names and back.hz == STATE_HZ
    assert np.array_equal(back.qpos, s.qpos) and np.array_equal(back.ee_command, s.ee_command)
    (tmp_path / "bad.states.npz").write_bytes(b"not a zip")
    with pytest.raises(StatesFileError, match="not a trajgen state log"):
        load_states(tmp_path / "bad.states.npz")
    with pytest.raises(StatesFileError, match="no state log"):
        load_states(tmp_path / "missing.states.npz")
