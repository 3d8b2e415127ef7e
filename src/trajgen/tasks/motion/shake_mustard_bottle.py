"""shake the mustard bottle."""

from __future__ import annotations

import numpy as np

from trajgen.sim.types import SceneSpec, Trace
from trajgen.tasks import table_checks as tc
from trajgen.tasks.base import Task, Verdict
from trajgen.tasks.judge import null_if_empty
from trajgen.tasks.layout import Item, Region, place
from trajgen.tasks.motion.fits import reversals
from trajgen.tasks.motion.paths import shake
from trajgen.tasks.motions import APPROACH_M, easy_yaw
from trajgen.tasks.reference import Pose, Script, Seen, scripted_policy

INSTRUCTION = "shake the mustard bottle"
LIFTED_M = 0.03
"""m, the bottle's lowest point must be this high for its motion to count as shaking."""
HYSTERESIS_M = 0.03
"""m, a turn back by less than this is a wobble, not a reversal of a shake."""
SHAKES = 2
"""The paper's "at least twice": one shake is two reversals (there and back)."""
GRASP_BELOW_TOP_M = 0.045
"""m below the printed top (which includes the cap) that the reference grasps: the pads
then hold the body's upper 3 cm, the deepest the palm allows."""
GRIP_SLIP_M = 0.01
"""m, the bottle must stay this close to where it sits in the gripper (shaken, not flung)."""


def build_scene(rng: np.random.Generator) -> SceneSpec:
    other = str(rng.choice(["can", "apple", "bowl"]))
    first, second = rng.permutation([(-0.30, -0.06), (0.06, 0.30)])
    return place(
        rng,
        [
            Item("mustard", "mustard_bottle", Region(float(first[0]), float(first[1]), 0.38, 0.58)),
            Item(other, other, Region(float(second[0]), float(second[1]), 0.40, 0.62)),
        ],
    )


def check(trace: Trace, scene: SceneSpec) -> Verdict:
    """While the bottle is lifted >= 3 cm and held, its position reverses at least
    four times (3 cm hysteresis) along some axis: reversals // 2 >= 2 shakes; it
    stays within 1 cm of where it first sat in the grip."""
    if (v := null_if_empty(trace)) is not None:
        return v
    i = trace.index("mustard")
    up = (trace.lowest_z[:, i] >= LIFTED_M) & trace.touching_robot[:, i]
    m: dict[str, float] = {"lifted_samples": float(up.sum())}
    if not up.any():
        return Verdict(False, "the mustard bottle was never lifted in the gripper", m)
    idx = np.flatnonzero(up)
    idx = idx[: np.argmax(np.diff(np.append(idx, idx[-1] + 2)) > 1) + 1]  # first lift only
    pos = trace.pos[idx, i]
    rel = pos - trace.tcp[idx, :3]
    slip = float(np.linalg.norm(rel - rel[0], axis=1).max())
    per_axis = [reversals(pos[:, k], HYSTERESIS_M) for k in range(3)]
    shakes = max(per_axis) // 2
    m.update(
        reversals_x=per_axis[0],
        reversals_y=per_axis[1],
        reversals_z=per_axis[2],
        shakes=shakes,
        required=SHAKES,
        grip_slip_m=slip,
    )
    if slip > GRIP_SLIP_M:
        return Verdict(False, f"the bottle moved {slip * 100:.1f} cm in the gripper", m)
    if shakes < SHAKES:
        return Verdict(False, f"the bottle was shaken {shakes} time(s) (< {SHAKES})", m)
    return Verdict(True, f"the bottle was shaken {shakes} times while held up", m)


def plan_shake(seen: Seen, start: Pose, cycles: int = 3) -> Script:
    (bottle,) = seen.get("mustard bottle")
    s = Script(start).say(
        f"I pick the mustard bottle up across its {bottle.width:.3f} m side, lift it 12 cm, "
        f"shake it left and right {cycles} times (+-5 cm at 1 Hz), and put it back down."
    )
    yaw = easy_yaw(bottle.yaw_width, bottle.x, bottle.y)
    grasp_z = bottle.top - GRASP_BELOW_TOP_M
    s.move(
        "move above the bottle, fingers across its narrow side",
        bottle.x,
        bottle.y,
        bottle.top + APPROACH_M,
        yaw,
    )
    s.grip(False, "open before descending")
    s.move(
        "lower the fingers around the bottle's upper part",
        bottle.x,
        bottle.y,
        grasp_z,
        yaw,
        spacing=0.004,
    )
    s.grip(True, "grasp the bottle")
    x, y, z = bottle.x, bottle.y, grasp_z + 0.12
    s.move("lift it 12 cm", x, y, z, yaw, spacing=0.004)
    shake(s, f"shake it {cycles} times along x", (1.0, 0.0, 0.0), 0.05, 1.0, cycles)
    s.hold("let it settle in the grip", 0.3)
    s.move("lower it back onto the table", x, y, grasp_z + 0.003, yaw, spacing=0.004)
    s.grip(False, "release the bottle")
    return s.move("rise clear", x, y, z, yaw)


def plan(seen: Seen, start: Pose) -> Script:
    return plan_shake(seen, start)


def _near_miss(seen: Seen, start: Pose) -> Script:
    return plan_shake(seen, start, cycles=1)


def judge_table(message: str) -> bool:
    """Table-only judge: while first lifted (its bottom >= 3 cm up), the bottle's position
    reverses >= 4 times (3 cm hysteresis) along x, y or z: two shakes."""
    table = tc.read(message)
    bottle = tc.one(table, "mustard bottle") or tc.one(table, "bottle")
    if bottle is None:
        return False
    _t, v = tc.dense(bottle)
    up = np.flatnonzero(v[:, 3] - bottle.height >= LIFTED_M)
    if up.size == 0:
        return False
    up = up[: np.argmax(np.diff(np.append(up, up[-1] + 2)) > 1) + 1]
    return max(reversals(v[up, k], HYSTERESIS_M) for k in range(3)) // 2 >= SHAKES


TASK = Task(
    id="shake_mustard_bottle",
    instruction=INSTRUCTION,
    tags=("pick", "motion-shape"),
    criterion=(
        "the mustard bottle is moved in any shaking motion (up-and-down, left-and-right, "
        "etc.) at least twice, at any speed"
    ),
    build_scene=build_scene,
    check=check,
    reference=scripted_policy(INSTRUCTION, plan),
    table_judge=judge_table,
)

NEAR_MISS = scripted_policy(INSTRUCTION, _near_miss)
"""A control that must fail: the reference, except that it shakes the bottle only once."""
