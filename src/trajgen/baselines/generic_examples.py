"""The baseline's generic in-context examples beyond pick and place, written for trajgen.

Code as Policies prompts its model with several dozen examples spread over perception
(naming and finding objects, answering questions about the scene), positions (points
worked out from objects), motion (paths and shapes the gripper follows) and function
definitions, besides high-level pick-and-place programs. These are ours, in that
coverage, over blocks, bowls, cups and boxes: none solves (or names an object of) a
benchmark task. trajgen.baselines.examples adds the pick-and-place set and assembles the
base prompt.
"""

from __future__ import annotations

from trajgen.baselines.example import Example

__all__ = ["FUNCTION_EXAMPLES", "MOTION_EXAMPLES", "PERCEPTION_EXAMPLES", "POSITION_EXAMPLES"]


def _ex(section: str, query: str, code: str) -> Example:
    return Example(query, code, section=section)


def _perception(query: str, code: str) -> Example:
    return _ex("perception", query, code)


def _position(query: str, code: str) -> Example:
    return _ex("positions", query, code)


def _motion(query: str, code: str) -> Example:
    return _ex("motion", query, code)


def _function(query: str, code: str) -> Example:
    return _ex("functions", query, code)


PERCEPTION_EXAMPLES: tuple[Example, ...] = (
    _perception(
        "what is on the table?",
        "print(', '.join(get_obj_names()))\ntask_completed()",
    ),
    _perception(
        "how many blocks are there?",
        """
blocks = [name for name in get_obj_names() if 'block' in name.split()]
print(f'there are {len(blocks)} blocks')
task_completed()
""",
    ),
    _perception(
        "what parts does the cup have?",
        """
parts = get_obj_parts('cup')
print(', '.join(parts) if parts else 'the cup has no named parts')
task_completed()
""",
    ),
    _perception(
        "how tall is the red block?",
        """
box = get_obj_box('red block')
print(f"the red block is {box['height'] * 100:.1f} cm tall")
task_completed()
""",
    ),
    _perception(
        "is the blue block to the left of the green bowl?",
        """
left = get_obj_pos('blue block')[0] < get_obj_pos('green bowl')[0]
print('yes' if left else 'no')
task_completed()
""",
    ),
    _perception(
        "which block is furthest from the robot?",
        """
blocks = [name for name in get_obj_names() if 'block' in name.split()]
print(max(blocks, key=lambda name: get_obj_pos(name)[1]))  # away from the robot is +y
task_completed()
""",
    ),
    _perception(
        "which two blocks are closest to each other?",
        """
import math

blocks = [name for name in get_obj_names() if 'block' in name.split()]
pairs = [(a, b) for i, a in enumerate(blocks) for b in blocks[i + 1:]]

def gap(pair):
    (ax, ay, _), (bx, by, _) = get_obj_pos(pair[0]), get_obj_pos(pair[1])
    return math.hypot(ax - bx, ay - by)

a, b = min(pairs, key=gap)
print(f'the {a} and the {b}, {gap((a, b)) * 100:.1f} cm apart')
task_completed()
""",
    ),
    _perception(
        "is anything inside the yellow bowl?",
        """
bowl = get_obj_box('yellow bowl')
bx, by, _ = bowl['center']
inside = []
for name in get_obj_names():
    x, y, z = get_obj_pos(name)
    near = abs(x - bx) < bowl['width'] / 2 and abs(y - by) < bowl['width'] / 2
    if name != 'yellow bowl' and near and z < bowl['top']:
        inside.append(name)
print(', '.join(inside) if inside else 'the yellow bowl is empty')
task_completed()
""",
    ),
    _perception(
        "which object is the widest?",
        """
print(max(get_obj_names(), key=lambda name: get_obj_box(name)['length']))
task_completed()
""",
    ),
    _perception(
        "which block is nearest the gripper?",
        """
import math

gx, gy, gz, _ = get_ee_pose()
blocks = [name for name in get_obj_names() if 'block' in name.split()]

def distance(name):
    x, y, z = get_obj_pos(name)
    return math.dist((x, y, z), (gx, gy, gz))

print(min(blocks, key=distance))
task_completed()
""",
    ),
    _perception(
        "list the blocks from nearest to furthest from the robot",
        """
blocks = [name for name in get_obj_names() if 'block' in name.split()]
print(', '.join(sorted(blocks, key=lambda name: get_obj_pos(name)[1])))
task_completed()
""",
    ),
    _perception(
        "how far apart are the two bowls?",
        """
import math

bowls = [name for name in get_obj_names() if 'bowl' in name.split()]
(x1, y1, _), (x2, y2, _) = get_obj_pos(bowls[0]), get_obj_pos(bowls[1])
print(f'{math.hypot(x1 - x2, y1 - y2) * 100:.1f} cm between their centres')
task_completed()
""",
    ),
    _perception(
        "which way does the long side of the blue box point?",
        """
import math

box = get_obj_box('blue box')
print(f"{math.degrees(box['yaw_length']):.0f} degrees from the x axis, anticlockwise")
task_completed()
""",
    ),
    _perception(
        "is the green block sitting on another block?",
        """
x, y, z = get_obj_pos('green block')
below = []
for name in get_obj_names():
    if name == 'green block' or 'block' not in name.split():
        continue
    box = get_obj_box(name)
    bx, by, _ = box['center']
    if abs(bx - x) < box['length'] / 2 and abs(by - y) < box['length'] / 2 and box['top'] < z:
        below.append(name)
print(f"yes, on the {below[0]}" if below else 'no')
task_completed()
""",
    ),
    _perception(
        "which objects are taller than 10 cm?",
        """
tall = [name for name in get_obj_names() if get_obj_box(name)['height'] > 0.10]
print(', '.join(tall) if tall else 'none')
task_completed()
""",
    ),
    _perception(
        "are there more blocks than cups?",
        """
names = get_obj_names()
blocks = [n for n in names if 'block' in n.split()]
cups = [n for n in names if 'cup' in n.split()]
print('yes' if len(blocks) > len(cups) else 'no', f'({len(blocks)} blocks, {len(cups)} cups)')
task_completed()
""",
    ),
)
"""Naming and finding objects and answering questions about the scene (print the answer)."""


POSITION_EXAMPLES: tuple[Example, ...] = (
    _position(
        "move the gripper above the red bowl",
        """
box = get_obj_box('red bowl')
x, y, _ = box['center']
move_to([x, y, box['top'] + 0.10])
task_completed()
""",
    ),
    _position(
        "move the gripper 5 cm to the left",
        """
x, y, z, yaw = get_ee_pose()
move_to([x - 0.05, y, z])  # left is -x
task_completed()
""",
    ),
    _position(
        "go 15 cm above the point halfway between the red block and the blue block",
        """
(x1, y1, _), (x2, y2, _) = get_obj_pos('red block'), get_obj_pos('blue block')
move_to([(x1 + x2) / 2, (y1 + y2) / 2, 0.15])
task_completed()
""",
    ),
    _position(
        "hover 3 cm above the tallest object",
        """
tallest = max(get_obj_names(), key=lambda name: get_obj_box(name)['top'])
box = get_obj_box(tallest)
x, y, _ = box['center']
move_to([x, y, box['top'] + 0.03])
task_completed()
""",
    ),
    _position(
        "put the red block 10 cm in front of the blue bowl",
        """
x, y, z = get_obj_pos('blue bowl')
pick('red block')
place([x, y - 0.10])  # in front means nearer the robot: smaller y
task_completed()
""",
    ),
    _position(
        "move the blue block 20 cm to the right of where it is",
        """
x, y, z = get_obj_pos('blue block')
pick('blue block')
place([x + 0.20, y])
task_completed()
""",
    ),
    _position(
        "put the purple block halfway between the gripper and the red bowl",
        """
gx, gy, _, _ = get_ee_pose()
bx, by, _ = get_obj_pos('red bowl')
pick('purple block')
place([(gx + bx) / 2, (gy + by) / 2])
task_completed()
""",
    ),
    _position(
        "put the yellow block to the right of the green box, touching it",
        """
import math

box = get_obj_box('green box')
x, y, _ = box['center']
block = get_obj_box('yellow block')
# how far the box reaches along x, whichever way it lies
a = box['yaw_length']
half_x = abs(math.cos(a)) * box['length'] / 2 + abs(math.sin(a)) * box['width'] / 2
pick('yellow block')
place([x + half_x + block['width'] / 2 + 0.005, y])
task_completed()
""",
    ),
    _position(
        "set the red block down on top of the blue box",
        """
box = get_obj_box('blue box')
x, y, _ = box['center']
pick('red block')
place([x, y, box['top']])  # its bottom at the top of the box
task_completed()
""",
    ),
    _position(
        "move the gripper 10 cm further from the robot, keeping its height",
        """
x, y, z, yaw = get_ee_pose()
move_to([x, y + 0.10, z])
task_completed()
""",
    ),
    _position(
        "put the green block 5 cm behind the cup, on the side away from the robot",
        """
box = get_obj_box('cup')
x, y, _ = box['center']
pick('green block')
place([x, y + box['width'] / 2 + 0.05])
task_completed()
""",
    ),
    _position(
        "put the orange block where the red block was, after moving the red block 10 cm left",
        """
x, y, z = get_obj_pos('red block')
pick('red block')
place([x - 0.10, y])
pick('orange block')
place([x, y])
task_completed()
""",
    ),
)
"""Points worked out from objects and the gripper: above, beside, between, in front."""


MOTION_EXAMPLES: tuple[Example, ...] = (
    _motion(
        "move the closed gripper along a square with 6 cm sides, starting where it is",
        """
x, y, z, yaw = get_ee_pose()
close_gripper()
side = 0.06
move_along([[x + side, y, z], [x + side, y + side, z], [x, y + side, z], [x, y, z]])
task_completed()
""",
    ),
    _motion(
        "trace a triangle 8 cm across, 5 cm above the blue block",
        """
box = get_obj_box('blue block')
cx, cy, _ = box['center']
z = box['top'] + 0.05
corners = [[cx - 0.04, cy - 0.03, z], [cx + 0.04, cy - 0.03, z], [cx, cy + 0.04, z]]
move_to(corners[0])
move_along(corners[1:] + corners[:1])
task_completed()
""",
    ),
    _motion(
        "move the gripper 10 cm to the right in a zigzag",
        """
x, y, z, yaw = get_ee_pose()
zigzag = [[x + 0.02 * i, y + (0.02 if i % 2 else 0.0), z] for i in range(1, 6)]
move_along(zigzag)
task_completed()
""",
    ),
    _motion(
        "lower the gripper by 5 cm, a centimetre at a time",
        """
x, y, z, yaw = get_ee_pose()
for i in range(1, 6):
    move_to([x, y, z - 0.01 * i])
task_completed()
""",
    ),
    _motion(
        "sweep the closed gripper 12 cm along y at a height of 15 cm",
        """
x, y, z, yaw = get_ee_pose()
close_gripper()
move_to([x, y, 0.15])
move_to([x, y + 0.12, 0.15])
task_completed()
""",
    ),
    _motion(
        "turn the gripper 45 degrees clockwise",
        """
import math

x, y, z, yaw = get_ee_pose()
move_to([x, y, z, yaw - math.pi / 4])  # clockwise is negative
task_completed()
""",
    ),
    _motion(
        "line the fingers up to close across the long side of the red box",
        """
box = get_obj_box('red box')
x, y, z, yaw = get_ee_pose()
move_to([x, y, z, box['yaw_length']])
task_completed()
""",
    ),
    _motion(
        "pass 10 cm above every block, from left to right",
        """
blocks = sorted(
    (name for name in get_obj_names() if 'block' in name.split()),
    key=lambda name: get_obj_pos(name)[0],
)
waypoints = []
for name in blocks:
    box = get_obj_box(name)
    x, y, _ = box['center']
    waypoints.append([x, y, box['top'] + 0.10])
move_along(waypoints)
task_completed()
""",
    ),
    _motion(
        "move the gripper along a 6 cm square turned by 45 degrees",
        """
import math

x, y, z, yaw = get_ee_pose()
a = math.pi / 4
square = [(0.0, 0.0), (0.06, 0.0), (0.06, 0.06), (0.0, 0.06), (0.0, 0.0)]
turned = [[x + px * math.cos(a) - py * math.sin(a), y + px * math.sin(a) + py * math.cos(a), z]
          for px, py in square]
move_along(turned)
task_completed()
""",
    ),
    _motion(
        "trace the outline of the green box 2 cm above it with the closed gripper",
        """
import math

box = get_obj_box('green box')
cx, cy, _ = box['center']
z = box['top'] + 0.02
a = box['yaw_length']
hl, hw = box['length'] / 2, box['width'] / 2
corners = []
for u, v in [(hl, hw), (-hl, hw), (-hl, -hw), (hl, -hw), (hl, hw)]:
    corners.append([cx + u * math.cos(a) - v * math.sin(a),
                    cy + u * math.sin(a) + v * math.cos(a), z])
close_gripper()
move_to(corners[0])
move_along(corners[1:])
task_completed()
""",
    ),
    _motion(
        "make the square path from before twice as big",
        """
x, y, z, yaw = get_ee_pose()
side = 0.12  # the 6 cm square, doubled
move_along([[x + side, y, z], [x + side, y + side, z], [x, y + side, z], [x, y, z]])
task_completed()
""",
    ),
    _motion(
        "move the gripper in a straight line to 20 cm above the cup, then straight down to 5 cm "
        "above it",
        """
box = get_obj_box('cup')
x, y, _ = box['center']
move_to([x, y, box['top'] + 0.20])
move_to([x, y, box['top'] + 0.05])
task_completed()
""",
    ),
)
"""Paths the gripper follows: polygons, zigzags, steps, turns, shapes moved and scaled."""


FUNCTION_EXAMPLES: tuple[Example, ...] = (
    _function(
        "define a function that finds objects by a word in their names, and put every cup "
        "into the blue bowl",
        """
def objects_named(word):
    return [name for name in get_obj_names() if word in name.split()]

for cup in objects_named('cup'):
    pick(cup)
    place('blue bowl')
task_completed()
""",
    ),
    _function(
        "define a function that hovers over an object, and hover over each block in turn",
        """
def hover(name, height=0.08):
    box = get_obj_box(name)
    x, y, _ = box['center']
    move_to([x, y, box['top'] + height])

for name in get_obj_names():
    if 'block' in name.split():
        hover(name)
task_completed()
""",
    ),
    _function(
        "define a function that stacks blocks in the order given, and stack the red, green "
        "and blue blocks",
        """
def stack(names):
    for below, above in zip(names, names[1:]):
        pick(above)
        place(below)

stack(['red block', 'green block', 'blue block'])
task_completed()
""",
    ),
    _function(
        "define a function that gives the object nearest a point, and put the block nearest "
        "the gripper into the red cup",
        """
import math

def nearest(names, x, y):
    return min(names, key=lambda n: math.hypot(get_obj_pos(n)[0] - x, get_obj_pos(n)[1] - y))

gx, gy, _, _ = get_ee_pose()
blocks = [name for name in get_obj_names() if 'block' in name.split()]
pick(nearest(blocks, gx, gy))
place('red cup')
task_completed()
""",
    ),
    _function(
        "define a function for a square path around a point, and trace one above each bowl",
        """
def square_around(x, y, z, side):
    h = side / 2
    return [[x - h, y - h, z], [x + h, y - h, z], [x + h, y + h, z], [x - h, y + h, z],
            [x - h, y - h, z]]

for name in get_obj_names():
    if 'bowl' in name.split():
        box = get_obj_box(name)
        x, y, _ = box['center']
        path = square_around(x, y, box['top'] + 0.05, box['length'])
        move_to(path[0])
        move_along(path[1:])
task_completed()
""",
    ),
    _function(
        "define a function that sorts objects from left to right, and say the order of the cups",
        """
def left_to_right(names):
    return sorted(names, key=lambda name: get_obj_pos(name)[0])

cups = [name for name in get_obj_names() if 'cup' in name.split()]
print(', '.join(left_to_right(cups)))
task_completed()
""",
    ),
    _function(
        "define a function that moves an object by an offset, and move each block 5 cm "
        "further from the robot",
        """
def shift(name, dx, dy):
    x, y, z = get_obj_pos(name)
    pick(name)
    place([x + dx, y + dy])

for name in get_obj_names():
    if 'block' in name.split():
        shift(name, 0.0, 0.05)
task_completed()
""",
    ),
    _function(
        "define a function that tells whether an object lies inside a bowl, and put the blocks "
        "that are in no bowl into the yellow bowl",
        """
def in_bowl(name, bowl):
    box = get_obj_box(bowl)
    bx, by, _ = box['center']
    x, y, z = get_obj_pos(name)
    return abs(x - bx) < box['width'] / 2 and abs(y - by) < box['width'] / 2

names = get_obj_names()
bowls = [n for n in names if 'bowl' in n.split()]
for name in names:
    if 'block' in name.split() and not any(in_bowl(name, b) for b in bowls):
        pick(name)
        place('yellow bowl')
task_completed()
""",
    ),
)
"""Functions defined once and reused in the same program."""
