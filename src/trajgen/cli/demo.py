"""The world demo: the simulated Panda grasps a can among two distractors, lifts it 10 cm,
holds 1 s (`trajgen demo`, `make demo`). It sits above trajgen.sim and trajgen.robots: a
world with a robot driving it."""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from trajgen.robots.panda import SimPanda
from trajgen.sim.recording import FrameStream, write_video
from trajgen.sim.types import ObjectSpec, SceneSpec
from trajgen.sim.world import World

__all__ = ["DEMO_SCENE", "DemoResult", "line", "run_demo"]

DEMO_SCENE = SceneSpec(
    (
        ObjectSpec("can_1", "can", 0.0, 0.5),
        ObjectSpec("apple_1", "apple", 0.2, 0.58),
        ObjectSpec("bowl_1", "bowl", -0.22, 0.45),
    )
)


@dataclass(frozen=True)
class DemoResult:
    """lifted_m: m the can rose (after the hold) above where it stood. slip_m: m it
    sank in the gripper during the 1 s hold. video: the mp4, or None.
    sim_time_s / wall_time_s: s of simulated / real time. steps: what happened."""

    lifted_m: float
    slip_m: float
    video: Path | None
    sim_time_s: float
    wall_time_s: float
    steps: tuple[str, ...]


def line(start: NDArray[np.float64] | list[float], end: list[float], n: int) -> list[list[float]]:
    """n poses evenly spaced from start (excluded) to end (included)."""
    a = np.asarray(start, dtype=np.float64)
    b = np.asarray(end, dtype=np.float64)
    return [list(a + (b - a) * t) for t in np.linspace(0.0, 1.0, n + 1)[1:]]


def run_demo(out_dir: Path | None = Path("out"), fps: float = 20.0) -> DemoResult:
    """Run the demo; write out_dir/demo.mp4 unless out_dir is None."""
    t0 = time.perf_counter()
    world = World(DEMO_SCENE)
    robot = SimPanda(world)
    streams = [FrameStream("front", fps=fps, width=640, height=480)] if out_dir else []
    world.start_recording(streams)
    can = world.built.object("can_1")
    x, y = can.spec.x, can.spec.y
    z_start = float(world.object_pose("can_1").pos[2])
    grasp_z = can.height - 0.035  # pads' centre 3.5 cm below the top keeps the palm clear
    steps: list[str] = []

    robot.open_gripper()
    r = robot.execute(line(robot.ee_pose().to_list(), [x, y, 0.2, 0.0], 100))
    steps.append(f"moved above the can in {r.n_poses} poses ({r.duration:.2f} s)")
    r = robot.execute(line(robot.ee_pose().to_list(), [x, y, grasp_z, 0.0], 40))
    steps.append(f"descended to z = {r.final.z:.3f} m")
    g = robot.close_gripper()
    steps.append(f"closed the gripper: width {g.width * 1000:.1f} mm, holding = {g.holding}")
    r = robot.execute(line(robot.ee_pose().to_list(), [x, y, grasp_z + 0.1, 0.0], 50))
    z_lift = float(world.object_pose("can_1").pos[2])
    steps.append(f"lifted 10 cm: the can rose {(z_lift - z_start) * 100:.2f} cm")
    world.step_for(1.0)
    z_hold = float(world.object_pose("can_1").pos[2])
    steps.append(f"held 1 s: the can slipped {(z_lift - z_hold) * 1000:.2f} mm")
    rec = world.stop_recording()
    video = None
    if out_dir is not None:
        video = write_video(Path(out_dir) / "demo.mp4", rec.frames["front"], fps)
        steps.append(f"wrote {video} ({len(rec.frames['front'])} frames)")
    world.close()
    return DemoResult(
        lifted_m=z_hold - z_start,
        slip_m=z_lift - z_hold,
        video=video,
        sim_time_s=world.time,
        wall_time_s=time.perf_counter() - t0,
        steps=tuple(steps),
    )
