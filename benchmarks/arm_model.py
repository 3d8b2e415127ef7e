"""The simulated Sawyer's Robotiq 2F-85 measured on its model: opening, fingers, grip.

Prints (from the compiled model, in the gripper base's frame, z out of the palm):
- the pad gap and the pads' and fingertips' distance out from the base as the finger
  command closes (the 2F-85's fingertips move outwards while closing);
- the controlled point's distance out, the palm (the inner links' furthest point when
  open), so finger_length, and tip_below_tcp (fingertips when closed);
- a 0.35 kg can grasped 3 cm below its top and lifted 10 cm: how far it rose and how far
  it slipped over 1 s held still, then how far it slipped in the hand during a 2 Hz,
  5 cm shake along x for 2 s, with the gripper servo as built and with the stock
  Menagerie servo (kp 100, 5 N on the tendon) set on the compiled model;
- how closely the arm's servos track: the largest distance of the controlled point from
  the commanded poses while following a 15 cm circle of 101 poses (5 s).

Usage: python benchmarks/arm_model.py [--json]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import time

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco
import numpy as np

from trajgen.cli.demo import line
from trajgen.robots import SimArm, robot_entry
from trajgen.sim import ObjectSpec, SceneSpec, World, get_robot_model
from trajgen.sim.meshes import extent_along_z

RM = get_robot_model("sawyer")
HAND = robot_entry("sawyer").hand
_STOCK = {"gain": 0.8 * 100.0 / 255.0, "kp": 100.0, "kv": 10.0, "force": 5.0}


def out_from_base(world: World, bodies: tuple[str, ...]) -> float:
    """m, the furthest the colliding geoms of bodies reach out from the gripper base."""
    prefix = RM.prefix + "gripper/"
    names = frozenset(prefix + b for b in bodies)
    return extent_along_z(world.model, world.data, prefix + "base", names)


def closing_curve(world: World) -> list[dict[str, float]]:
    m, d = world.model, world.data
    rows = []
    for ctrl in (0.0, 50.0, 100.0, 150.0, 200.0, 255.0):
        d.ctrl[world.gripper_act] = ctrl
        for _ in range(1000):
            mujoco.mj_step(m, d)
        rows.append(
            {
                "ctrl": ctrl,
                "gap_m": round(world.gripper_width(), 4),
                "pads_out_m": round(out_from_base(world, ("left_pad", "right_pad")), 4),
                "tips_out_m": round(
                    out_from_base(
                        world, ("left_pad", "right_pad", "left_follower", "right_follower")
                    ),
                    4,
                ),
            }
        )
    world.reset()
    return rows


def lift(stock: bool) -> dict[str, float]:
    world = World(SceneSpec((ObjectSpec("can", "can", 0.0, 0.5),)), robot="sawyer")
    if stock:
        a = world.gripper_act
        world.model.actuator_gainprm[a, 0] = _STOCK["gain"]
        world.model.actuator_biasprm[a, 1] = -_STOCK["kp"]
        world.model.actuator_biasprm[a, 2] = -_STOCK["kv"]
        world.model.actuator_forcerange[a] = [-_STOCK["force"], _STOCK["force"]]
    arm = SimArm(world)
    top = world.built.object("can").height
    arm.execute(line(arm.ee_pose().to_list(), [0.0, 0.5, top + 0.1, 0.0], 40))
    arm.execute(line(arm.ee_pose().to_list(), [0.0, 0.5, top - 0.03, 0.0], 30))
    grip = arm.close_gripper()
    z0 = float(world.object_pose("can").pos[2])
    arm.execute(line(arm.ee_pose().to_list(), [0.0, 0.5, top + 0.07, 0.0], 30))
    z1 = float(world.object_pose("can").pos[2])
    world.step_for(1.0)
    z2 = float(world.object_pose("can").pos[2])
    x, y, z, yaw = arm.ee_pose().to_list()
    in_hand = world.object_pose("can").pos - world.tcp_pose()[:3]
    shake = [
        [x + 0.05 * math.sin(2 * math.pi * 2.0 * 0.05 * (i + 1)), y, z, yaw] for i in range(40)
    ]
    arm.execute(shake)
    moved = world.object_pose("can").pos - world.tcp_pose()[:3] - in_hand
    return {
        "grip_width_m": round(grip.width, 4),
        "lifted_m": round(z1 - z0, 4),
        "slip_1s_m": round(z1 - z2, 4),
        "slip_in_shake_m": round(float(np.linalg.norm(moved)), 4),
        "held_after_shake": bool(world.object_pose("can").pos[2] > z0 + 0.05),
    }


def tracking() -> dict[str, float]:
    # (an object in the scene: recording an empty scene fails in the contact probe)
    world = World(SceneSpec((ObjectSpec("can", "can", 0.4, 0.8),)), robot="sawyer")
    arm = SimArm(world)
    poses = [
        [0.15 * math.sin(a), 0.5 + 0.15 * math.cos(a), 0.25, 0.0]
        for a in np.linspace(0, 2 * math.pi, 101)
    ]
    arm.execute(line(arm.ee_pose().to_list(), poses[0], 20))
    world.start_recording()
    arm.execute(poses)
    tcp = world.stop_recording().trace.tcp[:, :3]
    path = np.array(poses)[:, :3]
    dist = np.min(np.linalg.norm(tcp[:, None] - path[None], axis=2), axis=1)
    return {"circle_max_off_m": round(float(dist.max()), 4)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    t0 = time.perf_counter()
    world = World(SceneSpec(()), robot="sawyer")
    m, d = world.model, world.data
    base = m.body(RM.prefix + "gripper/base").id
    rot = d.xmat[base].reshape(3, 3)
    tcp_out = float((d.site_xpos[world.tcp_site] - d.xpos[base]) @ rot[:, 2])
    palm = out_from_base(world, ("left_spring_link", "right_spring_link"))
    housing = out_from_base(world, ("base",))
    curve = closing_curve(world)
    result = {
        "open_gap_m": curve[0]["gap_m"],
        "stated_max_opening_m": HAND.max_opening,
        "tcp_out_m": round(tcp_out, 4),
        "inner_links_out_open_m": round(palm, 4),
        "housing_out_m": round(housing, 4),
        "finger_length_m": round(tcp_out - palm, 4),
        "stated_finger_length_m": HAND.finger_length,
        "tip_below_tcp_closed_m": round(curve[-1]["tips_out_m"] - tcp_out, 4),
        "stated_tip_below_tcp_m": HAND.tip_below_tcp,
        "closing": curve,
        "can_lift_as_built": lift(stock=False),
        "can_lift_stock_servo": lift(stock=True),
        "tracking": tracking(),
        "seconds": round(time.perf_counter() - t0, 1),
    }
    if args.json:
        print(json.dumps(result))
        return
    for k, v in result.items():
        if k == "closing":
            for row in v:  # type: ignore[attr-defined]
                print(f"  ctrl {row['ctrl']:5.0f}: gap {row['gap_m']:.4f} m, pads out to "
                      f"{row['pads_out_m']:.4f} m, tips {row['tips_out_m']:.4f} m")  # fmt: skip
        else:
            print(f"{k}: {v}")


if __name__ == "__main__":
    main()
