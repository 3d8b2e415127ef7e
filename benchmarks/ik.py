"""IK cost per episode and per pose (not a test): the robot's planning of a reference
episode against the previous planner, and its IK solves against the baseline solver (the
one factorised twice per step), interleaved.

Per episode ("plans"): records every SimArm.plan call (poses, the joints planned from)
of the scripted reference episode of each task, then replays them on the same scene
with the current planner and the previous one (tests/fakes/previous_plan.py: both of
the first pose's yaws solved, every restart run): first checks that they plan the same
(outcomes, the yaw offset, the largest joint difference), then times whole replays,
CPU seconds of this process, in interleaved rounds (medians; ratio: the median of the
per-round ratios).

Per pose: records every IKSolver.solve call (target, orientation, start) of the same
episode (warm starts and the restarts from the robot's seeds where they fail), then
replays them with both solvers: first checks that they agree (the largest joint
difference, converged and iteration mismatches), then times whole replays in
interleaved rounds (benchmarks/measure.py); a replay's time over the poses the episode
planned. With --episodes N: also N rounds of the first task's reference episode
profiled (benchmarks/episode.py, video off) with the robot on the baseline solver and
on the current one, alternating, in this process: planning s and harness / physics of
each (medians).

python benchmarks/ik.py [--json] [--task pick_rightmost_can --task move_can_to_bottom]
    [--episodes 3]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from measure import compare, machine  # first: pins thread pools before numpy loads

# isort: split

from episode import one  # benchmarks/episode.py: the profiled reference episode

# isort: split

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

import numpy as np
from numpy.typing import NDArray

from fakes.previous_ik import PreviousIKSolver  # the baseline the tests compare with
from fakes.previous_plan import PreviousPlanArm
from trajgen.agent import EpisodeConfig, SilentObserver
from trajgen.robots import IKResult, IKSolver, SimArm, sim_arm
from trajgen.robots.catalog import sim_entry
from trajgen.robots.panda import SimPanda
from trajgen.sim import World
from trajgen.tasks import episode_rng, get_task
from trajgen.trajectory import TrajectoryError
from trajgen.wiring import RunOptions, run_episode

Call = tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]
PlanCall = tuple[NDArray[np.float64], NDArray[np.float64]]


def reference(task: str) -> None:
    """The task's scripted reference episode (trial 0, seed 0, video off, one attempt)."""
    with tempfile.TemporaryDirectory(prefix="trajgen-ik-") as tmp:
        rec = run_episode(
            task,
            config=EpisodeConfig(video=False, max_attempts=1),
            out_dir=Path(tmp),
            run=RunOptions(SilentObserver()),
        )
    if not rec.success_ground_truth:
        raise RuntimeError(f"the reference episode of {task} failed: {rec.end_reason}")


def record_plans(task: str) -> list[PlanCall]:
    """The plan calls of the task's reference episode: (poses (N, 4), joints planned from)."""
    calls: list[PlanCall] = []
    plan = SimArm.plan

    def recording_plan(self: SimArm, poses: object) -> Any:
        calls.append((np.array(poses, dtype=np.float64), self._q_to.copy()))
        return plan(self, poses)

    SimArm.plan = recording_plan  # type: ignore[method-assign]
    try:
        reference(task)
    finally:
        SimArm.plan = plan  # type: ignore[method-assign]
    return calls


def replay(arm: SimArm, calls: list[PlanCall]) -> list[tuple[object, ...]]:
    """Each call planned by arm from its joints: ("planned", offset, joints) or
    ("refused", pose index, message)."""
    out: list[tuple[object, ...]] = []
    for poses, q_from in calls:
        arm._q_to = q_from.copy()
        try:
            _, qs = arm.plan(poses)
        except TrajectoryError as e:
            out.append(("refused", e.index, str(e)))
            continue
        out.append(("planned", arm._plan_offset, qs))
    return out


def one_task_plans(task: str, rounds: int = 7) -> dict[str, object]:
    calls = record_plans(task)
    world = World(get_task(task).build_scene(episode_rng(task, 0, 0)))
    # the poses passed the workspace check from where the arm was in the episode; here
    # the arm stands elsewhere, so the distance of the first pose is not checked again
    limits = dataclasses.replace(sim_entry(world.built.robot.name).limits, max_step=math.inf)
    arms = {
        "previous": PreviousPlanArm(world, limits=limits),
        "current": SimArm(world, limits=limits),
    }
    a, b = replay(arms["previous"], calls), replay(arms["current"], calls)
    same, diff = True, 0.0
    for x, y in zip(a, b, strict=True):
        same &= x[:2] == y[:2]
        if x[0] == y[0] == "planned":
            diff = max(diff, float(np.abs(np.asarray(x[2]) - np.asarray(y[2])).max()))
        else:
            same &= x[2] == y[2]
    cpu: dict[str, list[float]] = {k: [] for k in arms}
    for r in range(rounds):
        for k in list(arms) if r % 2 == 0 else list(arms)[::-1]:
            t = time.process_time()
            replay(arms[k], calls)
            cpu[k].append(time.process_time() - t)
    ratios = [p / c for p, c in zip(cpu["previous"], cpu["current"], strict=True)]
    return {
        "plan_calls": len(calls),
        "poses_planned": int(sum(len(p) for p, _ in calls)),
        "same_outcomes": same,
        "max_joint_diff_rad": diff,
        "ik_cpu_s_per_episode_previous_median": round(statistics.median(cpu["previous"]), 4),
        "ik_cpu_s_per_episode_current_median": round(statistics.median(cpu["current"]), 4),
        "speedup_median": round(statistics.median(ratios), 2),
        "speedup_range": [round(min(ratios), 2), round(max(ratios), 2)],
        "rounds": rounds,
    }


def record_calls(task: str) -> tuple[list[Call], int]:
    """The IK calls of the task's reference episode (trial 0, seed 0) and the poses planned."""
    calls: list[Call] = []
    poses = [0]
    solve, plan = IKSolver.solve, SimPanda.plan

    def recording_solve(self: IKSolver, pos: Any, quat: Any, q0: Any) -> IKResult:
        calls.append((np.array(pos, float), np.array(quat, float), np.array(q0, float)))
        return solve(self, pos, quat, q0)

    def counting_plan(self: SimPanda, p: object) -> Any:
        out = plan(self, p)
        poses[0] += len(out[0])
        return out

    IKSolver.solve = recording_solve  # type: ignore[method-assign]
    SimPanda.plan = counting_plan  # type: ignore[method-assign]
    try:
        reference(task)
    finally:
        IKSolver.solve = solve  # type: ignore[method-assign]
        SimPanda.plan = plan  # type: ignore[method-assign]
    return calls, poses[0]


def one_task(task: str) -> dict[str, object]:
    calls, poses = record_calls(task)
    world = World(get_task(task).build_scene(episode_rng(task, 0, 0)))
    args = (world.model, world.tcp_site, world.arm_qpos_adr, world.arm_dof_adr)
    kw: dict[str, Any] = {"posture": np.array(world.built.robot.home_qpos)}
    base, new = PreviousIKSolver(*args, **kw), IKSolver(*args, **kw)
    worst_conv = worst_other = 0.0
    mismatches = converged = 0
    for c in calls:
        a, b = base.solve(*c), new.solve(*c)
        diff = float(np.abs(a.q - b.q).max())
        mismatches += a.converged != b.converged or a.iterations != b.iterations
        if a.converged:
            converged += 1
            worst_conv = max(worst_conv, diff)
        else:
            worst_other = max(worst_other, diff)
    cmp = compare(
        {
            "baseline": lambda: [base.solve(*c) for c in calls],
            "current": lambda: [new.solve(*c) for c in calls],
        },
        baseline="baseline",
        per_call={"baseline": poses, "current": poses},
        min_rounds=7,
        time_cap_s=90.0,
    )
    ratio = cmp.ratios["current"]
    return {
        "solve_calls": len(calls),
        "converged_calls": converged,
        "poses_planned": poses,
        "max_joint_diff_converged_rad": worst_conv,
        "max_joint_diff_not_converged_rad": worst_other,
        "converged_or_iterations_mismatches": mismatches,
        "ms_per_pose_baseline_median": round(cmp.timings["baseline"].median_s * 1e3, 3),
        "ms_per_pose_current_median": round(cmp.timings["current"].median_s * 1e3, 3),
        "speedup_median": round(ratio.median, 3),
        "speedup_iqr": [round(ratio.p25, 3), round(ratio.p75, 3)],
        "rounds": cmp.rounds,
        "settled": cmp.settled,
    }


def episodes(task: str, rounds: int) -> dict[str, object]:
    """Profiled reference episodes on either solver, alternating (the first is warm-up)."""
    runs: dict[str, list[dict[str, float]]] = {"baseline": [], "current": []}

    def run(which: str) -> dict[str, float]:
        sim_arm.IKSolver = PreviousIKSolver if which == "baseline" else IKSolver  # type: ignore[misc]
        try:
            return one(task, False)
        finally:
            sim_arm.IKSolver = IKSolver  # type: ignore[misc]

    run("current")
    for r in range(rounds):
        for which in ("baseline", "current") if r % 2 == 0 else ("current", "baseline"):
            runs[which].append(run(which))
    keys = ("planning", "physics", "wall", "harness_over_physics")
    return {
        which: {k: round(statistics.median(x[k] for x in rs), 3) for k in keys}
        for which, rs in runs.items()
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--task", action="append", help="default: pick_rightmost_can")
    ap.add_argument("--episodes", type=int, default=0, help="profiled episode rounds")
    args = ap.parse_args()
    tasks = args.task or ["pick_rightmost_can"]
    out: dict[str, object] = {
        **machine(),
        "plans": {t: one_task_plans(t) for t in tasks},
        "solves": {t: one_task(t) for t in tasks},
    }
    if args.episodes:
        out["episodes"] = {"task": tasks[0], **episodes(tasks[0], args.episodes)}
    if args.json:
        print(json.dumps(out))
        return
    for k, v in out.items():
        print(f"{k:14s} {v}")


if __name__ == "__main__":
    main()
