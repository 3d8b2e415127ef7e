"""The success check's track table: rows where motion starts, stops and turns, read back
by the one parser the table-only judges use."""

import math

import numpy as np
import pytest

from trajgen.perception import (
    SimSegmenter,
    Tracks,
    format_paper_tracks,
    format_tracks,
    gripper_track,
    parse_track_table,
    track,
    track_from_trace,
)
from trajgen.perception.track_table import (
    MAX_POSITION_ROWS,
    POSITION_TOL_M,
    select_rows,
)
from trajgen.sim.types import Trace
from trajgen.tasks.motion.fits import reversals

from .test_tracking import FRAMES


def _trace(pos: np.ndarray, yaw: np.ndarray, hz: float = 5.0) -> Trace:
    n = len(pos)
    quat = np.stack([np.cos(yaw / 2), 0 * yaw, 0 * yaw, np.sin(yaw / 2)], 1)[:, None, :]
    return Trace(
        object_names=("bottle_1",),
        time=np.arange(n) / hz,
        pos=pos[:, None, :],
        quat=quat,
        tcp=np.zeros((n, 4)),
        gripper_width=np.zeros(n),
        gripper_closed=np.zeros(n, bool),
        touching_table=np.ones((n, 1), bool),
        touching_robot=np.zeros((n, 1), bool),
        touching=np.zeros((n, 1, 1), bool),
        lowest_z=np.zeros((n, 1)),
    )


def _shake(cycles: int, hz: float = 5.0) -> np.ndarray:
    """Rest 4 s, lift, shake +-5 cm at 1 Hz along x, lower, rest: (T, 3) m."""
    rest = np.tile([0.17, 0.5, 0.1], (20, 1))
    lift = np.column_stack([np.full(8, 0.17), np.full(8, 0.5), np.linspace(0.1, 0.22, 8)])
    t = np.arange(int(cycles * hz)) / hz
    wave = np.column_stack(
        [0.17 + 0.05 * np.sin(2 * math.pi * t), np.full(t.size, 0.5), np.full(t.size, 0.22)]
    )
    return np.concatenate([rest, lift, wave, lift[::-1], rest])


@pytest.mark.parametrize("cycles", [1, 3, 6])
def test_a_shake_keeps_every_reversal(cycles: int) -> None:
    pos = _shake(cycles)
    text = format_tracks(track_from_trace(_trace(pos, np.zeros(len(pos))), {"bottle": "bottle_1"}))
    table = parse_track_table(text)["bottle"]
    truth = reversals(pos[:, 0], 0.03)
    assert truth == 2 * cycles
    assert reversals(table.x, 0.03) == truth
    # the old table (10 rows evenly spread) showed at most a couple of them
    even = np.linspace(0, len(pos) - 1, 10).round().astype(int)
    assert reversals(pos[even, 0], 0.03) < truth
    # start and end of the lift survive: the first and last rows at rest, the peak height shown
    assert table.z[0] == pytest.approx(0.1) and table.z[-1] == pytest.approx(0.1)
    assert table.z.max() == pytest.approx(0.22)
    assert len(table.t) < len(pos)


def test_rows_reproduce_every_frame_within_the_tolerance() -> None:
    rng = np.random.default_rng(0)
    t = np.arange(200) / 5.0
    v = np.cumsum(rng.normal(0, 0.004, (200, 3)), axis=0)
    rows, whole = select_rows(t, v, POSITION_TOL_M, 200)
    assert whole and rows[0] == 0 and rows[-1] == 199
    for k in range(3):
        assert np.abs(np.interp(t, t[rows], v[rows, k]) - v[:, k]).max() <= POSITION_TOL_M
    few, whole = select_rows(t, v, POSITION_TOL_M, 12)
    assert not whole and len(few) == 12


def test_a_long_noisy_track_stays_within_its_budget_and_says_so() -> None:
    rng = np.random.default_rng(1)
    pos = np.column_stack([np.cumsum(rng.normal(0, 0.01, 400)), np.zeros(400), np.zeros(400)])
    text = format_tracks(track_from_trace(_trace(pos, np.zeros(400)), {"bottle": "bottle_1"}))
    table = parse_track_table(text)["bottle"]
    assert len(table.t) == MAX_POSITION_ROWS
    assert "row budget reached" in text


def test_a_still_object_prints_two_rows_and_a_turn_shows_its_sign() -> None:
    pos = np.tile([0.0, 0.5, 0.05], (50, 1))
    yaw = np.concatenate([np.zeros(20), np.linspace(0, -1.2, 10), np.full(20, -1.2)])
    text = format_tracks(track_from_trace(_trace(pos, yaw), {"knob": "bottle_1"}))
    table = parse_track_table(text)["knob"]
    assert len(table.t) == 2
    assert table.orientations[:, 0].tolist() == pytest.approx([0.0, 4.0, 5.8, 9.8])
    assert table.rotation[-1] == pytest.approx(-1.2)


def test_camera_table_round_trips_and_marks_gaps() -> None:
    dets = SimSegmenter().segment(FRAMES[0], "box") + SimSegmenter().segment(FRAMES[0], "can")
    tracks = track(FRAMES, dets)
    text = format_tracks(tracks)
    parsed = parse_track_table(text)
    box, can = parsed["box"], parsed["can"]
    np.testing.assert_allclose([box.width, box.length, box.height], [0.05, 0.10, 0.04], atol=0.004)
    assert box.hidden.tolist() == [0.5]  # frame 5 was out of view
    ok = tracks["box"].found
    # every printed row is the frame's value at 3 decimals
    for row in box.positions:
        i = round(float(row[0]) / 0.1)
        assert ok[i]
        np.testing.assert_allclose(row[1:4], tracks["box"].position[i], atol=5e-4)
    assert box.rotation[-1] - box.rotation[0] == pytest.approx(math.radians(200), abs=0.06)
    assert can.round and can.orientations.size == 0 and len(can.t) == 2


def test_the_gripper_track_keeps_every_open_and_close() -> None:
    pos = np.tile([0.0, 0.4, 0.3], (40, 1))
    trace = _trace(pos, np.zeros(40))
    closed = np.zeros(40, bool)
    closed[10:25] = True
    trace = type(trace)(**{**trace.__dict__, "gripper_closed": closed, "tcp": np.zeros((40, 4))})
    hand = gripper_track(trace, trace.time)
    table = parse_track_table(format_tracks(Tracks((hand,), "camera")))["gripper"]
    assert table.gripper and np.isnan(table.top).all()
    # a row on each side of every change of the fingers, so a step function reads them right
    t = trace.time
    k = np.clip(np.searchsorted(table.t, t, side="right") - 1, 0, None)
    assert (table.fingers[k] > 0.5).tolist() == closed.tolist()


def test_the_paper_table_holds_positions_and_orientations_only() -> None:
    pos = _shake(2)
    yaw = np.linspace(0.0, 0.5, len(pos))
    tracks = track_from_trace(_trace(pos, yaw), {"bottle": "bottle_1"})
    text = format_paper_tracks(tracks)
    lines = text.splitlines()
    assert lines[:2] == ["bottle: positions and orientations over the trajectory", "Positions:"]
    assert len(lines) == 1 + 1 + len(pos) + 1 + 1  # every sample: no cap, no row choice
    assert lines[2] == "[0.170, 0.500, 0.100]"
    assert not any(w in text for w in ("width", "top", "t:", "gripper", " s "))
    back = parse_track_table(text)["bottle"]
    assert back.positions.shape == (len(pos), 5)
    np.testing.assert_allclose(back.positions[:, 1:4], np.round(pos, 3), atol=1e-9)
    np.testing.assert_allclose(back.rotation, np.round(yaw, 3), atol=1e-9)
    np.testing.assert_array_equal(back.t, np.arange(len(pos)))  # rows numbered: no times
    assert math.isnan(back.width) and np.isnan(back.top).all() and back.visible
