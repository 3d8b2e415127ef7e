import math

import numpy as np

from trajgen.perception import PRINTOUT_FORMAT, detect
from trajgen.perception.synthetic import Cuboid, Cylinder, render, top_down_camera
from trajgen.sim.types import Frame

from .scenes import label

CAN_A = label(1, "can_1", "can", colour="red")
CAN_B = label(2, "can_2", "can", colour="red")
CAN_C = label(3, "can_3", "can", colour="red")
BLOCK = label(4, "block_1", "block", synonyms=("cube", "brick"), colour="green")
APPLE = label(5, "apple_1", "apple", colour="red")


def _frame() -> Frame:
    info = top_down_camera(640, 480, eye=(0.0, 0.5, 1.0))
    return render(
        info,
        [
            Cylinder(CAN_A, 0.20, 0.55, 0.033, 0.122),
            Cylinder(CAN_B, -0.15, 0.40, 0.033, 0.122),
            Cylinder(CAN_C, 0.02, 0.62, 0.033, 0.122),
            Cuboid(BLOCK, -0.02, 0.38, math.radians(30.0), 0.08, 0.04, 0.05),
            Cylinder(APPLE, 0.25, 0.35, 0.04, 0.075),
        ],
    )


SNAPSHOT = """\
detect_object("the block"): 1 found (m, rad)
block: position [-0.020, 0.380, 0.025], width 0.041, length 0.081, height 0.050, \
yaw_width -1.047, yaw_length 0.524"""


def test_printout_snapshot_of_one_instance() -> None:
    assert detect(_frame(), "the block").text == SNAPSHOT


def test_printout_lines_per_instance_are_stable_and_parseable() -> None:
    res = detect(_frame(), "cans")
    lines = res.text.splitlines()
    assert lines[0] == 'detect_object("cans"): 3 found, left to right (m, rad)'
    assert [ln.split(":")[0] for ln in lines[1:]] == ["can 1", "can 2", "can 3"]
    for ln, want_x in zip(lines[1:], (-0.15, 0.02, 0.20), strict=True):
        x = float(ln.split("[")[1].split(",")[0])
        assert abs(x - want_x) < 0.002
        assert "width" in ln and "yaw_width" in ln and "-0.000" not in ln
        numbers = ln.split("[")[1].replace("]", "").replace(",", " ").split()
        assert all(len(n.split(".")[1]) == 3 for n in numbers if "." in n)


def test_a_missing_box_keeps_every_other_name() -> None:
    frame = _frame()
    assert frame.depth is not None and frame.segmentation is not None
    depth = frame.depth.copy()
    depth[frame.segmentation == 3] = np.nan  # the middle can is seen but has no depth
    broken = Frame(frame.camera, None, depth, frame.segmentation, frame.labels, frame.time)
    res = detect(broken, "cans")
    lines = res.text.splitlines()
    assert lines[2] == "can 2: seen but not measurable (too few pixels with valid depth)"
    assert lines[1].startswith("can 1: position [") and lines[3].startswith("can 3: position [")
    assert abs(float(lines[1].split("[")[1].split(",")[0]) + 0.15) < 0.002
    assert abs(float(lines[3].split("[")[1].split(",")[0]) - 0.20) < 0.002
    assert res.boxes[1] is None and res.detections[1].object_name == "can_3"


def test_nothing_matches_names_what_is_visible() -> None:
    res = detect(_frame(), "banana")
    assert res.text == (
        'detect_object("banana"): nothing matches. Visible: green block, red apple, red can (x3).'
    )
    assert res.detections == () and res.boxes == ()


def test_z_is_never_below_the_table() -> None:
    res = detect(_frame(), "apple")
    [box] = res.boxes
    assert box is not None and box.center[2] >= 0.0
    assert abs(box.top_z - 0.075) < 0.001


def test_format_documentation_names_every_printed_field() -> None:
    line = detect(_frame(), "block").text.splitlines()[1]
    for field in ("position", "width", "length", "height", "yaw_width", "yaw_length"):
        assert field in line and field in PRINTOUT_FORMAT
