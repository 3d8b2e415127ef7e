"""In-context examples of the Code-as-Policies-style baseline, all written for trajgen.

Each example is a query (shown as a comment) and the code that answers it, written
against the baseline's functions (cap_api). BASE_EXAMPLES are generic tabletop
programs (blocks, bowls, cups, boxes: none of the benchmark's tasks) in Code as Policies'
coverage and about its size: perception, positions, motion and functions
(trajgen.baselines.generic_examples) and pick and place (PLANNING_EXAMPLES). TASK_EXAMPLES
hold one example per paper task outside HELD_OUT_INSTRUCTIONS, the ten tasks the paper
keeps unseen; the unseen-task study appends 0, 10 or 20 of them (task_examples).
"""

from __future__ import annotations

from trajgen.baselines.example import Example
from trajgen.baselines.generic_examples import (
    FUNCTION_EXAMPLES,
    MOTION_EXAMPLES,
    PERCEPTION_EXAMPLES,
    POSITION_EXAMPLES,
)
from trajgen.tasks.paper import UNSEEN_TASKS

__all__ = [
    "BASE_EXAMPLES",
    "HELD_OUT_INSTRUCTIONS",
    "PLANNING_EXAMPLES",
    "TASK_EXAMPLES",
    "TEN_TASK_EXAMPLES",
    "Example",
    "task_examples",
]


HELD_OUT_INSTRUCTIONS = UNSEEN_TASKS
"""The paper's ten unseen tasks (its appendix, Code as Policies comparison)."""


def _ex(query: str, code: str) -> Example:
    return Example(query, code)


PLANNING_EXAMPLES: tuple[Example, ...] = (
    _ex("pick up the yellow block", "pick('yellow block')\ntask_completed()"),
    _ex(
        "put the blue block on the red bowl",
        "pick('blue block')\nplace('red bowl')\ntask_completed()",
    ),
    _ex(
        "put the green block 10 cm to the right of the red block",
        """
x, y, z = get_obj_pos('red block')
pick('green block')
place([x + 0.10, y])
task_completed()
""",
    ),
    _ex(
        "bring the red block a little closer to the robot",
        """
x, y, z = get_obj_pos('red block')
pick('red block')
place([x, y - 0.08])  # the robot is at y = 0, so closer means a smaller y
task_completed()
""",
    ),
    _ex(
        "stack all the blocks",
        """
blocks = [name for name in get_obj_names() if 'block' in name.split()]
for below, above in zip(blocks, blocks[1:]):
    pick(above)
    place(below)
task_completed()
""",
    ),
    _ex(
        "put all the blocks into the green bowl",
        """
for name in get_obj_names():
    if 'block' in name.split():
        pick(name)
        place('green bowl')
task_completed()
""",
    ),
    _ex(
        "which block is closest to the robot?",
        """
blocks = [name for name in get_obj_names() if 'block' in name.split()]
closest = min(blocks, key=lambda name: get_obj_pos(name)[1])
print(f'the {closest} is closest to the robot')
task_completed()
""",
    ),
    _ex(
        "put the block that is furthest to the left in the blue cup",
        """
blocks = [name for name in get_obj_names() if 'block' in name.split()]
pick(min(blocks, key=lambda name: get_obj_pos(name)[0]))
place('blue cup')
task_completed()
""",
    ),
    _ex(
        "put the red block halfway between the two bowls",
        """
bowls = [name for name in get_obj_names() if 'bowl' in name.split()]
(x1, y1, _), (x2, y2, _) = get_obj_pos(bowls[0]), get_obj_pos(bowls[1])
pick('red block')
place([(x1 + x2) / 2, (y1 + y2) / 2])
task_completed()
""",
    ),
    _ex(
        "line the blocks up from left to right, 8 cm apart, at y = 0.45",
        """
blocks = sorted(
    (name for name in get_obj_names() if 'block' in name.split()),
    key=lambda name: get_obj_pos(name)[0],
)
start_x = -0.08 * (len(blocks) - 1) / 2
for i, name in enumerate(blocks):
    pick(name)
    place([start_x + 0.08 * i, 0.45])
task_completed()
""",
    ),
    _ex(
        "turn the blue block by 90 degrees",
        """
import math

x, y, z, yaw = pick('blue block')
pose = get_ee_pose()
move_to([pose[0], pose[1], pose[2], yaw + math.pi / 2])
place([x, y])
task_completed()
""",
    ),
    _ex(
        "raise the gripper by 10 cm",
        """
x, y, z, yaw = get_ee_pose()
move_to([x, y, z + 0.10])
task_completed()
""",
    ),
    _ex(
        "tap the top of the green block with the closed gripper",
        """
box = get_obj_box('green block')
x, y, _ = box['center']
close_gripper()
move_to([x, y, box['top'] + 0.10])
move_to([x, y, box['top'] + 0.005])
move_to([x, y, box['top'] + 0.10])
task_completed()
""",
    ),
    _ex(
        "move the yellow cup next to the blue cup, on the side away from the robot",
        """
box = get_obj_box('blue cup')
x, y, _ = box['center']
pick('yellow cup')
place([x, y + box['length'] / 2 + 0.07])
task_completed()
""",
    ),
    _ex(
        "put each block in the bowl of its colour",
        """
names = get_obj_names()
for name in names:
    words = name.split()
    if 'block' in words and f'{words[0]} bowl' in names:
        pick(name)
        place(f'{words[0]} bowl')
task_completed()
""",
    ),
    _ex(
        "swap the red block and the blue block",
        """
(rx, ry, _), (bx, by, _) = get_obj_pos('red block'), get_obj_pos('blue block')
pick('red block')
place([(rx + bx) / 2, max(ry, by) + 0.10])  # out of the way, further from the robot
pick('blue block')
place([rx, ry])
pick('red block')
place([bx, by])
task_completed()
""",
    ),
    _ex(
        "take the tower of blocks apart and set them in a row to its right",
        """
x, y, _ = get_obj_pos('red block')
tower = [name for name in get_obj_names() if 'block' in name.split()
         and abs(get_obj_pos(name)[0] - x) < 0.02 and abs(get_obj_pos(name)[1] - y) < 0.02]
tower.sort(key=lambda name: get_obj_pos(name)[2], reverse=True)  # the top block first
for i, name in enumerate(tower):
    pick(name)
    place([x + 0.08 * (i + 1), y])
task_completed()
""",
    ),
    _ex(
        "put the smallest block on the largest block",
        """
blocks = [name for name in get_obj_names() if 'block' in name.split()]

def size(name):
    box = get_obj_box(name)
    return box['width'] * box['length'] * box['height']

pick(min(blocks, key=size))
place(max(blocks, key=size))
task_completed()
""",
    ),
    _ex(
        "put the green block in the bowl furthest from it",
        """
import math

gx, gy, _ = get_obj_pos('green block')
bowls = [name for name in get_obj_names() if 'bowl' in name.split()]
far = max(bowls, key=lambda n: math.hypot(get_obj_pos(n)[0] - gx, get_obj_pos(n)[1] - gy))
pick('green block')
place(far)
task_completed()
""",
    ),
    _ex(
        "put the red block in the green bowl and the blue block in the yellow bowl",
        """
pick('red block')
place('green bowl')
pick('blue block')
place('yellow bowl')
task_completed()
""",
    ),
    _ex(
        "hold the yellow block 10 cm to the right of where it was",
        """
x, y, z = get_obj_pos('yellow block')
pick('yellow block')
px, py, pz, yaw = get_ee_pose()
move_to([x + 0.10, y, pz])  # keep holding it: no place
task_completed()
""",
    ),
    _ex(
        "if there is a red block, put it in the blue bowl; otherwise say so",
        """
if 'red block' in get_obj_names():
    pick('red block')
    place('blue bowl')
else:
    print('there is no red block')
task_completed()
""",
    ),
    _ex(
        "order the blocks by height, shortest on the left, 8 cm apart where they are now",
        """
blocks = [name for name in get_obj_names() if 'block' in name.split()]
xs = sorted(get_obj_pos(name)[0] for name in blocks)
y = max(get_obj_pos(name)[1] for name in blocks) + 0.10  # a free row behind them
for i, name in enumerate(sorted(blocks, key=lambda n: get_obj_box(n)['height'])):
    pick(name)
    place([xs[0] + 0.08 * i, y])
task_completed()
""",
    ),
    _ex(
        "put the cup in the red bowl, then the box where the cup was",
        """
x, y, z = get_obj_pos('cup')
pick('cup')
place('red bowl')
pick('box')
place([x, y])
task_completed()
""",
    ),
)
"""Generic pick-and-place and multi-step programs."""

BASE_EXAMPLES: tuple[Example, ...] = (
    *PERCEPTION_EXAMPLES,
    *POSITION_EXAMPLES,
    *MOTION_EXAMPLES,
    *FUNCTION_EXAMPLES,
    *PLANNING_EXAMPLES,
)
"""Every generic example, in the prompt's order; the base prompt ("cap")."""


_FRUITS = "('apple', 'orange', 'pear', 'banana', 'lemon', 'peach', 'plum', 'strawberry')"


def _task(instruction: str, code: str) -> Example:
    return Example(instruction, code, task=instruction, section="tasks")


TASK_EXAMPLES: tuple[Example, ...] = (
    _task(
        "pick the chip bag on the left of the table",
        """
bags = [name for name in get_obj_names() if name.endswith('chip bag') or 'bag' in name.split()]
pick(min(bags, key=lambda name: get_obj_pos(name)[0]))  # left is the smallest x
task_completed()
""",
    ),
    _task(
        "pick the rightmost can",
        """
cans = [name for name in get_obj_names() if 'can' in name.split()]
pick(max(cans, key=lambda name: get_obj_pos(name)[0]))  # right is the largest x
task_completed()
""",
    ),
    _task(
        "pick the fruit in the middle",
        f"""
fruits = [name for name in get_obj_names() if name.split()[-1] in {_FRUITS}]
fruits.sort(key=lambda name: get_obj_pos(name)[0])
pick(fruits[len(fruits) // 2])
task_completed()
""",
    ),
    _task(
        "pick the chip bag which is to the right of the can",
        """
can_x = get_obj_pos('can')[0]
bags = [name for name in get_obj_names() if 'bag' in name.split()]
right_of_can = [name for name in bags if get_obj_pos(name)[0] > can_x]
pick(min(right_of_can, key=lambda name: get_obj_pos(name)[0] - can_x))
task_completed()
""",
    ),
    _task(
        "knock over the left bottle",
        """
bottles = [name for name in get_obj_names() if 'bottle' in name.split()]
box = get_obj_box(min(bottles, key=lambda name: get_obj_pos(name)[0]))
x, y, _ = box['center']
push_z = 0.8 * box['top']  # push high up so it tips instead of sliding
behind = y - box['width'] / 2 - 0.05  # start on the robot's side of it
close_gripper()
move_to([x, behind, box['top'] + 0.10, 0.0])  # yaw 0: the closed fingers lie along x
move_to([x, behind, push_z])
move_to([x, y + 0.12, push_z])  # push away from the robot until it falls
move_to([x, y + 0.08, box['top'] + 0.10])
task_completed()
""",
    ),
    _task(
        "move the fruit which is on the right towards the bottle",
        f"""
import math

fruits = [name for name in get_obj_names() if name.split()[-1] in {_FRUITS}]
fruit = max(fruits, key=lambda name: get_obj_pos(name)[0])
fruit_box, bottle_box = get_obj_box(fruit), get_obj_box('bottle')
(fx, fy, _), (bx, by, _) = fruit_box['center'], bottle_box['center']
d = math.hypot(fx - bx, fy - by)
gap = bottle_box['width'] / 2 + fruit_box['width'] / 2 + 0.01  # centre to centre
pick(fruit)
place([bx + (fx - bx) / d * gap, by + (fy - by) / d * gap])  # on the fruit's side
task_completed()
""",
    ),
    _task(
        "move the banana near the pear",
        """
import math

banana, pear = get_obj_box('banana'), get_obj_box('pear')
(bx, by, _), (px, py, _) = banana['center'], pear['center']
d = math.hypot(bx - px, by - py)
ux, uy = (bx - px) / d, (by - py) / d
# how far the banana reaches towards the pear, given how it lies
a = math.atan2(uy, ux) - banana['yaw_length']
reach = abs(math.cos(a)) * banana['length'] / 2 + abs(math.sin(a)) * banana['width'] / 2
gap = pear['width'] / 2 + reach + 0.005  # a curved banana leaves more room than its box
pick('banana')
place([px + ux * gap, py + uy * gap])
task_completed()
""",
    ),
    _task(
        "push the bottle on the left side to the orange",
        """
import math

bottles = [name for name in get_obj_names() if 'bottle' in name.split()]
bottle = get_obj_box(min(bottles, key=lambda name: get_obj_pos(name)[0]))
orange = get_obj_box('orange')
(bx, by, _), (ox, oy, _) = bottle['center'], orange['center']
d = math.hypot(ox - bx, oy - by)
ux, uy = (ox - bx) / d, (oy - by) / d
yaw = math.atan2(uy, ux) + math.pi / 2  # the closed fingers' line across the push
back = bottle['width'] / 2 + 0.05
sx, sy = bx - ux * back, by - uy * back
# the fingers touch the bottle after about 4 cm; stop it 1.5 cm short of the orange
travel = d - bottle['width'] / 2 - orange['width'] / 2 - 0.015 + 0.04
close_gripper()
move_to([sx, sy, bottle['top'] + 0.10, yaw])
move_to([sx, sy, 0.04])  # low, so the bottle slides upright on the table
move_to([sx + ux * travel, sy + uy * travel, 0.04])
move_to([sx + ux * (travel - 0.03), sy + uy * (travel - 0.03), bottle['top'] + 0.10])
task_completed()
""",
    ),
    _task(
        "move the can to the bottom of the table",
        """
import math

x, y, _ = get_obj_pos('can')
# the bottom edge is the one nearest the robot: carry the can 15 cm nearer to the
# robot than where the gripper starts; the arm cannot reach straight in front of its
# own base, so stay at least 0.22 m to the side
start = get_ee_pose()
side = x if x != 0 else 1.0
pick('can')
place([math.copysign(max(abs(x), 0.22), side), start[1] - 0.15])
task_completed()
""",
    ),
    _task(
        "move the lonely object to the others",
        """
import math

names = get_obj_names()
pos = {name: get_obj_pos(name) for name in names}

def dist(a, b):
    return math.hypot(pos[a][0] - pos[b][0], pos[a][1] - pos[b][1])

lonely = max(names, key=lambda n: min(dist(n, m) for m in names if m != n))
goal = min((n for n in names if n != lonely), key=lambda n: dist(lonely, n))
d = dist(lonely, goal)
gap = get_obj_box(goal)['width'] / 2 + get_obj_box(lonely)['width'] / 2 + 0.02
gx, gy = pos[goal][0], pos[goal][1]
pick(lonely)
place([gx + (pos[lonely][0] - gx) / d * gap, gy + (pos[lonely][1] - gy) / d * gap])
task_completed()
""",
    ),
    _task(
        "push the can towards the right",
        """
box = get_obj_box('can')
x, y, _ = box['center']
start = x - box['width'] / 2 - 0.05  # on the can's left side
close_gripper()
move_to([start, y, box['top'] + 0.10, 1.5708])  # closed fingers' line along y
move_to([start, y, 0.04])  # low, so the can slides instead of tipping
move_to([start + 0.19, y, 0.04])  # contact after about 4 cm, then 15 cm of push
move_to([start + 0.16, y, box['top'] + 0.10])
task_completed()
""",
    ),
    _task(
        "use the sponge to clean the can",
        """
can = get_obj_box('can')
sponge = get_obj_box('sponge')
x, y, _ = can['center']
pick('sponge')
# hold the sponge against the side of the can that faces the robot
reach = can['width'] / 2 + sponge['length'] / 2
move_to([x, y - reach - 0.05, 0.2, 0.0])
move_to([x, y - reach - 0.05, 0.07])
move_along([[x, y - reach + 0.008, 0.07], [x, y - reach + 0.008, 0.10],
            [x, y - reach + 0.008, 0.06], [x, y - reach + 0.008, 0.09]])
move_to([x, y - reach - 0.06, 0.18])
task_completed()
""",
    ),
    _task(
        "place the apple in the bowl",
        "pick('apple')\nplace('bowl')\ntask_completed()",
    ),
    _task(
        "pick the apple from the bowl and place it on the table",
        """
box = get_obj_box('bowl')
x, y, _ = box['center']
pick('apple')
# a free spot beside the bowl, towards the middle of the table
side = -1.0 if x > 0 else 1.0
place([x + side * (box['width'] / 2 + 0.08), y])
task_completed()
""",
    ),
    _task(
        "wipe the plate with the sponge",
        """
plate = get_obj_box('plate')
x, y, _ = plate['center']
sponge = get_obj_box('sponge')
grasp_z = pick('sponge')[2]
held_above_bottom = grasp_z - (sponge['top'] - sponge['height'])
press_z = plate['top'] + held_above_bottom - 0.005  # the sponge pressed onto the plate
move_to([x - 0.04, y - 0.04, press_z + 0.03])
zigzag = [[x - 0.04 + 0.02 * i, y + (0.04 if i % 2 else -0.04), press_z] for i in range(5)]
move_along(zigzag)
move_to([x, y, plate['top'] + 0.15])
place([x + plate['width'] / 2 + 0.08, y])
task_completed()
""",
    ),
    _task(
        "shake the mustard bottle",
        """
x, y, z = get_obj_pos('mustard bottle')
pick('mustard bottle')
px, py, pz, yaw = get_ee_pose()
shake = []
for _ in range(3):  # three times up and down
    shake += [[px, py, pz + 0.06], [px, py, pz - 0.04]]
move_along(shake + [[px, py, pz]])
place([x, y])
task_completed()
""",
    ),
    _task(
        "stir the mug with the spoon",
        """
import math

mug = get_obj_box('mug')
mx, my, _ = mug['center']
spoon = get_obj_box('spoon')
grasp_z = pick('spoon')[2]  # the spoon stands upright
tip_down = grasp_z - (spoon['top'] - spoon['height'])  # from the fingers to its tip
move_to([mx, my, mug['top'] + tip_down + 0.05])
stir_z = mug['top'] + tip_down - 0.6 * mug['height']  # the tip well inside the mug
move_to([mx, my, stir_z])
r = 0.2 * mug['width']
turns = [[mx + r * math.cos(a), my + r * math.sin(a), stir_z]
         for a in [2 * math.pi * k / 24 for k in range(49)]]  # two turns round
move_along(turns)
move_to([mx, my, mug['top'] + tip_down + 0.05])
place([mx + mug['width'] / 2 + 0.08, my])
task_completed()
""",
    ),
    _task(
        "draw a five-pointed star 10cm wide on the table with a pen",
        """
import math

pen = get_obj_box('pen')
grasp_z = pick('pen')[2]  # the pen stands upright
tip_down = grasp_z - (pen['top'] - pen['height'])  # from the fingers to its tip
cx, cy, r = 0.0, 0.5, 0.05  # 10 cm wide
# joining every second of the five corners draws the star; six points close it
corners = [(cx + r * math.sin(4 * math.pi * k / 5), cy + r * math.cos(4 * math.pi * k / 5))
           for k in range(6)]
draw_z = tip_down - 0.003  # press the tip lightly onto the table
move_to([corners[0][0], corners[0][1], draw_z + 0.05])
move_to([corners[0][0], corners[0][1], draw_z])
move_along([[px, py, draw_z] for px, py in corners[1:]])
move_to([corners[0][0], corners[0][1], draw_z + 0.08])
task_completed()
""",
    ),
    _task(
        "drop the ball into the cup",
        """
cup = get_obj_box('cup')
x, y, _ = cup['center']
pick('ball')
move_to([x, y, cup['top'] + 0.12])
move_to([x, y, cup['top'] + 0.06])
open_gripper()  # let it fall in
move_to([x, y, cup['top'] + 0.15])
task_completed()
""",
    ),
    _task(
        "align the bottle vertically",
        """
import math

x, y, z = get_obj_pos('bottle')
gx, gy, gz, yaw = pick('bottle')
# fingers across the bottle at yaw 0 (or pi) leave its long side along y, pointing
# at the top and bottom edges of the table; turn the least
move_to([gx, gy, gz + 0.08, yaw - math.remainder(yaw, math.pi)])
place([x, y])
task_completed()
""",
    ),
)
"""One example per non-held-out paper task, in the paper's order."""

TEN_TASK_EXAMPLES: tuple[str, ...] = tuple(e.query for e in TASK_EXAMPLES[::2])
"""The 10 task examples of "cap_10": every other one in the paper's order (a spread over
picking, pushing, placing and tool use)."""


def task_examples(n: int) -> tuple[Example, ...]:
    """The task examples the unseen-task study appends: 0, 10 (TEN_TASK_EXAMPLES) or all 20.

    Raises ValueError for any other count.
    """
    if n == 0:
        return ()
    if n == 10:
        return tuple(e for e in TASK_EXAMPLES if e.query in TEN_TASK_EXAMPLES)
    if n == len(TASK_EXAMPLES):
        return TASK_EXAMPLES
    raise ValueError(f"task_examples takes 0, 10 or {len(TASK_EXAMPLES)}; got {n}")
