"""Speed of the simulated world (not a test): physics, IK, rendering, trajectory execution.

python benchmarks/world.py [--json]
"""

from __future__ import annotations

import argparse
import json
import math
import time

from measure import compare, machine  # first: pins thread pools before numpy loads

# isort: split

import mujoco
import numpy as np

from trajgen.cli.demo import DEMO_SCENE, line
from trajgen.robots import IKSolver, SimPanda, top_down_quat
from trajgen.sim import ObjectSpec, SceneSpec, World


def physics(world: World, steps: int = 5_000) -> dict[str, object]:
    """Steps/s of bare mj_step, of the world with the robot's controller, and of the same
    with the ground-truth trace recorded (and assembled), interleaved; the headline is
    recording / controller (the trace's cost: 0.8 = it adds 25%)."""
    m, d = world.model, world.data
    world.reset()

    def raw() -> None:
        world.reset()
        for _ in range(steps):
            mujoco.mj_step(m, d)

    SimPanda(world)  # controller callback, as during an episode

    def controller() -> None:
        world.reset()
        world.step(steps)

    def recording() -> None:
        world.reset()
        world.start_recording()
        world.step(steps)
        world.stop_recording()

    cmp = compare(
        {"controller": controller, "recording": recording, "raw": raw},
        baseline="controller",
        time_cap_s=45,
    )
    t = cmp.timings
    dt = float(m.opt.timestep)
    rec = cmp.ratios["recording"]
    return {
        "physics_steps_per_s": steps / t["raw"].median_s,
        "physics_realtime_factor": steps / t["raw"].median_s * dt,
        "world_steps_per_s_with_controller": steps / t["controller"].median_s,
        "world_steps_per_s_recording": steps / t["recording"].median_s,
        "trace_ratio_recording_over_controller": rec.median,
        "trace_ratio_p25": rec.p25,
        "trace_ratio_p75": rec.p75,
        "trace_ratio_of_min_times": rec.of_mins,
        "physics_rounds": cmp.rounds,
        "physics_settled": cmp.settled,
    }


def ik(world: World) -> dict[str, float]:
    home = np.array(world.built.robot.home_qpos)
    solver = IKSolver(
        world.model, world.tcp_site, world.arm_qpos_adr, world.arm_dof_adr, posture=home
    )
    n = 500
    targets = [
        (
            np.array([0.25 * math.cos(a), 0.5 + 0.15 * math.sin(a), 0.1 + 0.05 * math.sin(3 * a)]),
            0.5 * math.sin(a),
        )
        for a in np.linspace(0, 2 * math.pi, n)
    ]
    q = solver.solve(targets[0][0], top_down_quat(targets[0][1]), home).q
    worst_p = worst_r = 0.0
    t = time.perf_counter()
    for p, yaw in targets:
        r = solver.solve(p, top_down_quat(yaw), q)
        q = r.q
        worst_p, worst_r = max(worst_p, r.pos_err), max(worst_r, r.rot_err)
    per = (time.perf_counter() - t) / n
    rng = np.random.default_rng(0)
    ok = 0
    trials = 200
    for _ in range(trials):
        p = rng.uniform([-0.4, 0.3, 0.02], [0.4, 0.7, 0.45])
        r = solver.solve(p, top_down_quat(rng.uniform(-1.5, 1.5)), home)
        ok += r.pos_err < 1e-3 and r.rot_err < 0.01
    return {
        "ik_ms_per_warm_waypoint": per * 1000,
        "ik_warm_worst_pos_err_m": worst_p,
        "ik_warm_worst_rot_err_rad": worst_r,
        "ik_random_targets_solved": ok / trials,
    }


def render(world: World) -> dict[str, float]:
    out: dict[str, float] = {}
    world.render("top", width=64, height=64)  # GL context creation
    for w, h in ((256, 256), (640, 480)):
        for kind in ("rgb", "depth", "segmentation"):
            flags = {
                "rgb": kind == "rgb",
                "depth": kind == "depth",
                "segmentation": kind == "segmentation",
            }
            world.render("top", width=w, height=h, **flags)
            n = 10
            t = time.perf_counter()
            for _ in range(n):
                world.render("top", width=w, height=h, **flags)
            out[f"render_ms_{kind}_{w}x{h}"] = (time.perf_counter() - t) / n * 1000
    return out


def trajectory(world: World) -> dict[str, float]:
    world.reset()
    robot = SimPanda(world)
    poses = line(robot.ee_pose().to_list(), [0.2, 0.55, 0.15, 0.5], 100)
    t = time.perf_counter()
    res = robot.execute(poses)
    wall = time.perf_counter() - t
    world.reset()
    world.start_recording()
    t = time.perf_counter()
    robot.execute(poses)
    wall_rec = time.perf_counter() - t
    return {
        "trajectory_100_wall_s": wall,
        "trajectory_100_wall_s_recording_trace": wall_rec,
        "trajectory_100_sim_s": res.duration,
        "trajectory_100_final_error_m": res.final_error,
    }


def build_and_reset() -> dict[str, float]:
    spec = SceneSpec((*DEMO_SCENE.objects, ObjectSpec("bag", "chip_bag", 0.3, 0.3)))
    World(spec)  # first build parses the robot meshes once per process
    t = time.perf_counter()
    w = World(spec)
    build = time.perf_counter() - t
    t = time.perf_counter()
    for _ in range(100):
        w.reset()
    return {"scene_build_s": build, "reset_ms": (time.perf_counter() - t) / 100 * 1000}


def lift_slip() -> dict[str, float]:
    from trajgen.cli.demo import run_demo

    r = run_demo(out_dir=None)
    return {"demo_lifted_m": r.lifted_m, "demo_slip_m": r.slip_m}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--json", action="store_true", help="print one JSON line")
    ap.add_argument("--only-trace", action="store_true", help="only the physics/trace figures")
    args = ap.parse_args()
    world = World(DEMO_SCENE)  # Panda + 3 objects
    results: dict[str, object] = dict(machine())
    results.update(physics(world))
    if args.only_trace:
        print(
            json.dumps(results)
            if args.json
            else "\n".join(f"{k:45s} {v}" for k, v in results.items())
        )
        return
    results.update(ik(world))
    results.update(render(world))
    results.update(trajectory(World(DEMO_SCENE)))
    results.update(build_and_reset())
    results.update(lift_slip())
    world.close()
    if args.json:
        print(json.dumps(results))
    else:
        for k, v in results.items():
            print(f"{k:45s} {v}")


if __name__ == "__main__":
    main()
