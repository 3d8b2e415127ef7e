"""Table-only judges on hand-made tracks: the information a judge needs is in the table.
On real episodes (the scripted reference and each task's near-miss and null controls) every
task's judge is checked against the ground truth in test_end_to_end.py."""

from __future__ import annotations

import numpy as np

from trajgen.perception import Tracks, format_tracks
from trajgen.perception.tracking import Track
from trajgen.prompts import render_success_check
from trajgen.tasks import TASKS


def _track(name: str, t: np.ndarray, pos: np.ndarray, yaw: np.ndarray, **kw: object) -> Track:
    n = t.size
    return Track(
        name=name, object_name=name, time=t, position=pos, top_z=kw.pop("top", np.full(n, np.nan)),
        yaw=yaw, found=np.ones(n, bool), width=float("nan"), length=float("nan"),
        height=float("nan"), **kw,  # type: ignore[arg-type]
    )  # fmt: skip


def _lamp_message(turn: float) -> str:
    """A dimmer at (0, 0.5) and the gripper closing on it and turning by `turn` rad."""
    t = np.arange(60) / 5.0
    knob = _track("dimmer switch", t, np.tile([0.0, 0.5, 0.03], (60, 1)), np.zeros(60),
                  top=np.full(60, 0.06))  # fmt: skip
    hand_pos = np.tile([0.0, 0.5, 0.05], (60, 1))
    hand_pos[:10] = [0.0, 0.35, 0.4]
    yaw = np.concatenate([np.zeros(20), np.linspace(0, turn, 20), np.full(20, turn)])
    closed = np.zeros(60, bool)
    closed[15:45] = True
    hand = _track("gripper", t, hand_pos, yaw, closed=closed)
    return render_success_check("lower the brightness of the lamp",
                                format_tracks(Tracks((knob, hand), "camera")))  # fmt: skip


def test_the_rotation_sign_in_the_table_decides_the_dimmer() -> None:
    judge = TASKS["lower_lamp_brightness"].table_judge
    assert judge is not None
    assert judge(_lamp_message(1.2)) is True  # anticlockwise: a rising angle
    assert judge(_lamp_message(-1.2)) is False  # clockwise
    assert judge(_lamp_message(0.2)) is False  # too little
