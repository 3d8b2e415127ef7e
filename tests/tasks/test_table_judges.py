"""Table-only judges: on real episodes of the scripted reference and of each task's
near-miss and null controls, the judge reads only the success-check message and its verdict
matches the ground truth; the information it needs is in the table."""

from __future__ import annotations

import numpy as np
import pytest

from trajgen.agent import EpisodeConfig, SilentObserver
from trajgen.perception import Tracks, format_tracks
from trajgen.perception.tracking import Track
from trajgen.prompts import render_success_check
from trajgen.tasks import TASKS
from trajgen.wiring import TABLE_JUDGE_LABEL, run_episode

CONFIG = EpisodeConfig(video=False, max_attempts=1)
FAST = ("shake_mustard_bottle", "pick_rightmost_can", "lower_lamp_brightness")
CASES = [
    pytest.param(t, c, marks=() if t in FAST else pytest.mark.slow)
    for t in TASKS
    for c in ("reference", "near-miss", "null")
]


@pytest.mark.parametrize(("task_id", "policy"), CASES)
def test_table_judge_agrees_with_the_ground_truth(task_id: str, policy: str) -> None:
    control = None if policy == "reference" else policy
    rec = run_episode(task_id, config=CONFIG, observer=SilentObserver(), control=control)
    judged = rec.attempts[-1].judgement
    assert judged is not None and judged.reply.startswith(TABLE_JUDGE_LABEL)
    assert rec.success_ground_truth is (policy == "reference"), rec.attempts[-1].ground_truth
    # the verdict comes from the message alone
    judge = TASKS[task_id].table_judge
    assert judge is not None and judge(judged.prompt) is rec.success_ground_truth
    assert rec.success_model is rec.success_ground_truth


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
