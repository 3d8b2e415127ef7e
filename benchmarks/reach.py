"""Where a simulated arm reaches with the gripper pointing down, at every yaw.

Samples, at each height z, each horizontal distance r from the base's axis and each
bearing (the direction from the base, from the table's left to its right), whether
the pose is reachable at every one of a set of yaws over [-pi, pi): the IK, started
from the robot's own restart seeds, puts the controlled point within the robot's
reach tolerance (1 mm, 0.01 rad) at that yaw or at yaw + pi (the same two-finger
grasp). Prints per height the band of distances reached at every bearing and yaw,
and the band that holds over a whole height range: the robot states that band as its
workspace (the limits of its entry in trajgen.robots.catalog).

Usage: python benchmarks/reach.py [--robot panda|sawyer] [--yaws N] [--json]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import time

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np

from trajgen.robots import ROBOTS, SimArm, robot_entry
from trajgen.robots.ik import top_down_quat
from trajgen.robots.sim_arm import IK_POS_TOL, IK_ROT_TOL
from trajgen.sim import SceneSpec, World


def reachable(robot: SimArm, pos: np.ndarray, yaw: float) -> bool:
    """Whether the IK reaches pos (m) at yaw (or yaw + pi) from any restart seed."""
    for y in (yaw, yaw + math.pi):
        quat = top_down_quat(y)
        for q0 in robot._seeds:  # the robot's own restart seeds
            r = robot.ik.solve(pos, quat, q0)
            if r.pos_err < IK_POS_TOL and r.rot_err < IK_ROT_TOL:
                return True
    return False


def band(ok: np.ndarray, rs: np.ndarray) -> tuple[float, float] | None:
    """The widest run of consecutive reached distances (r_min, r_max), m."""
    best: tuple[float, float] | None = None
    start = None
    for i, v in enumerate([*ok.tolist(), False]):
        if v and start is None:
            start = i
        elif not v and start is not None:
            if best is None or rs[i - 1] - rs[start] > best[1] - best[0]:
                best = (float(rs[start]), float(rs[i - 1]))
            start = None
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--yaws", type=int, default=8, help="yaws sampled over [-pi, pi)")
    ap.add_argument("--r-step", type=float, default=0.025, help="m between distances")
    ap.add_argument("--r-max", type=float, default=0.90, help="m, the furthest distance tried")
    ap.add_argument("--z-step", type=float, default=0.1, help="m between heights")
    ap.add_argument("--z-min", type=float, default=0.0)
    ap.add_argument("--z-max", type=float, default=0.7)
    ap.add_argument("--bearings", type=int, default=9, help="directions from -80 to 80 deg")
    ap.add_argument(
        "--robot",
        default="panda",
        choices=sorted(n for n, e in ROBOTS.items() if e.runs == "simulation"),
    )
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    entry = robot_entry(args.robot)
    robot = SimArm(World(SceneSpec(()), robot=entry.model), entry)
    rs = np.round(np.arange(0.10, args.r_max + 1e-9, args.r_step), 4)
    zs = np.round(np.arange(args.z_min, args.z_max + 1e-9, args.z_step), 4)
    bearings = np.radians(np.linspace(-80.0, 80.0, args.bearings))
    yaws = [-math.pi + 2 * math.pi * k / args.yaws for k in range(args.yaws)]
    t0 = time.perf_counter()
    ok = np.zeros((len(zs), len(rs)), dtype=bool)
    for k, z in enumerate(zs):
        for i, r in enumerate(rs):
            ok[k, i] = all(
                reachable(robot, np.array([r * math.sin(b), r * math.cos(b), z]), yaw)
                for b in bearings
                for yaw in yaws
            )
    elapsed = time.perf_counter() - t0
    per_z = {float(z): band(ok[k], rs) for k, z in enumerate(zs)}
    result: dict[str, object] = {
        "robot": args.robot,
        "yaws": args.yaws,
        "bearings_deg": [-80.0, 80.0, args.bearings],
        "r_step_m": args.r_step,
        "seconds": round(elapsed, 1),
        "band_per_z": {f"{z:.2f}": b for z, b in per_z.items()},
    }
    lows = []
    for k in range(len(zs)):
        bands = [per_z[float(z)] for z in zs[: k + 1]]
        if any(b is None for b in bands):
            break
        lo = max(b[0] for b in bands if b is not None)
        hi = min(b[1] for b in bands if b is not None)
        lows.append((float(zs[k]), lo, hi))
    result["bands_from_table"] = lows
    if args.json:
        print(json.dumps(result))
        return
    print(
        f"{ok.size} (z, r) cells x {args.bearings} bearings x {args.yaws} yaws in {elapsed:.0f} s"
    )
    for z, b in per_z.items():
        row = "".join("#" if v else "." for v in ok[list(per_z).index(z)])
        print(f"z {z:.2f}  {row}  band {b}")
    print(f"r from {rs[0]:.2f} to {rs[-1]:.2f} m in {args.r_step} m steps")
    for z, lo, hi in lows:
        print(f"z in [0, {z:.2f}]: every bearing and yaw reached for r in [{lo:.3f}, {hi:.3f}] m")


if __name__ == "__main__":
    main()
