"""An episode as a Rerun recording (`--rerun FILE.rrd`; the optional extra
`pip install 'trajgen[rerun]'`): the boxes detect_object printed and each executed
trajectory's planned poses, per attempt; the gripper's path as it moved, on the timeline
`episode_time` (simulated s from the episode's first step, over all attempts, as the
stills count it); and the stills (the top and front cameras at the start and the end, the
strip). Written to the file with Rerun's SDK and nothing else: no viewer is spawned and
no port is opened (open the file with `rerun FILE.rrd`). World frame, metres.
"""

from __future__ import annotations

import importlib
from collections.abc import Sequence
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np
from numpy.typing import NDArray

from trajgen.agent.record import AttemptRecord, EpisodeRecord
from trajgen.environments.stills import Still
from trajgen.errors import UsageError
from trajgen.sim import World

__all__ = ["PATH_STEPS", "GripperPath", "RerunSetupError", "load_rerun", "write_rerun"]

EXTRA = "pip install 'trajgen[rerun]' (rerun-sdk)"
PATH_STEPS = 25
"""Physics steps between samples of the gripper's path (50 ms at the 2 ms step)."""
TIMELINE = "episode_time"


class RerunSetupError(UsageError, RuntimeError):
    """--rerun was asked for, but the Rerun SDK is not installed; the message says how."""


def load_rerun() -> ModuleType:
    """Import the Rerun SDK, or say how to install it (before the episode runs)."""
    try:
        return importlib.import_module("rerun")
    except ImportError as exc:
        raise RerunSetupError(
            f"--rerun needs the optional Rerun SDK: {EXTRA}; import failed: {exc}"
        ) from None


class GripperPath:
    """The controlled point's position (m, world frame) every PATH_STEPS physics steps of
    world from now on, with its episode time (s)."""

    def __init__(self, world: World) -> None:
        self._dt = float(world.model.opt.timestep)
        self._steps = 0
        self.times_s: list[float] = []
        self.points: list[NDArray[np.float64]] = []
        world.add_step_callback(self._on_step)

    def _on_step(self, world: World) -> None:
        if self._steps % PATH_STEPS == 0:
            self.times_s.append(self._steps * self._dt)
            self.points.append(np.array(world.data.site_xpos[world.tcp_site], dtype=np.float64))
        self._steps += 1


def _log_attempt(rr: Any, rec: Any, attempt: AttemptRecord) -> None:
    root = f"world/attempt_{attempt.index + 1}"
    boxes = [d for d in attempt.detections if d.box is not None]
    if boxes:
        rec.log(
            f"{root}/boxes",
            rr.Boxes3D(
                centers=[d.box.center for d in boxes if d.box is not None],
                half_sizes=[
                    (d.box.length / 2, d.box.width / 2, d.box.height / 2)
                    for d in boxes
                    if d.box is not None
                ],
                rotation_axis_angles=[
                    rr.RotationAxisAngle(axis=(0.0, 0.0, 1.0), radians=d.box.yaw_length)
                    for d in boxes
                    if d.box is not None
                ],
                labels=[d.name for d in boxes],
            ),
            static=True,
        )
    for k, poses in enumerate(attempt.executed_paths()):
        rec.log(f"{root}/planned/{k + 1}", rr.LineStrips3D([poses]), static=True)


def write_rerun(
    path: Path, record: EpisodeRecord, gripper: GripperPath, stills: Sequence[Still]
) -> Path:
    """Write the recording of the episode to path (its folder made); path."""
    rr = load_rerun()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    rec = rr.RecordingStream("trajgen", recording_id=path.stem)
    rec.save(str(path))
    rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    rec.log("task", rr.TextDocument(record.instruction), static=True)
    for attempt in record.attempts:
        _log_attempt(rr, rec, attempt)
    if gripper.points:
        rec.log("world/executed", rr.LineStrips3D([np.stack(gripper.points)]), static=True)
        for t, p in zip(gripper.times_s, gripper.points, strict=True):
            rec.set_time(TIMELINE, duration=t)
            rec.log("world/gripper", rr.Points3D([p], radii=0.01))
    for still in stills:
        image = rr.EncodedImage(contents=still.jpeg, media_type="image/jpeg")
        if still.kind == "strip":
            rec.log("camera/strip", image, static=True)
        else:
            rec.set_time(TIMELINE, duration=still.times_s[0])
            rec.log(f"camera/{still.kind.split('-')[1]}", image)
    rec.flush()
    rec.disconnect()
    return path
