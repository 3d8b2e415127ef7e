import math

import numpy as np
import pytest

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


def test_nothing_matches_says_so_and_names_no_object_of_the_scene() -> None:
    frame = _frame()
    res = detect(frame, "banana")
    assert res.text == (
        'detect_object("banana"): nothing matches. detect_object("objects") finds every '
        "object on the table."
    )
    assert res.detections == () and res.boxes == ()
    scene_words = {w for lab in frame.labels.values() for w in (lab.category, lab.colour)}
    assert not any(w and w in res.text for w in scene_words - {""})


@pytest.mark.parametrize(
    "query", ["object", "objects", "all objects", "everything", "items", "things",
              "all the objects on the table", "every item", "Everything!"],
)  # fmt: skip
def test_a_generic_query_prints_every_object_left_to_right(query: str) -> None:
    res = detect(_frame(), query)
    lines = res.text.splitlines()
    assert lines[0] == f'detect_object("{query}"): 5 found, left to right (m, rad)'
    assert [ln.split(":")[0] for ln in lines[1:]] == [f"object {i}" for i in range(1, 6)]
    xs = [b.center[0] for b in res.boxes if b is not None]
    assert xs == sorted(xs) and len(xs) == 5
    assert {d.object_name for d in res.detections} == {
        "can_1", "can_2", "can_3", "block_1", "apple_1"
    }  # fmt: skip


def _stacked() -> Frame:
    """A bottle with a 3 cm cap (a part of it) and a block on a plate."""
    info = top_down_camera(640, 480, eye=(0.0, 0.5, 1.0))
    bottle = label(1, "bottle_1", "bottle", colour="blue")
    cap = label(2, "bottle_1", "bottle", part="cap", colour="blue")
    plate = label(3, "plate_1", "plate", colour="white")
    block = label(4, "block_1", "block", colour="green")
    return render(
        info,
        [
            Cylinder(bottle, -0.15, 0.5, 0.032, 0.15),
            Cylinder(cap, -0.15, 0.5, 0.018, 0.03, z0=0.15),
            Cylinder(plate, 0.15, 0.5, 0.11, 0.02),
            Cuboid(block, 0.15, 0.5, 0.3, 0.06, 0.04, 0.05, z0=0.02),
        ],
    )


@pytest.mark.parametrize("query", ["bottle cap", "cap", "the cap of the bottle", "bottle's cap"])
def test_a_part_box_spans_the_part_not_the_table_below(query: str) -> None:
    [box] = detect(_stacked(), query).boxes
    assert box is not None
    assert box.height == pytest.approx(0.03, abs=0.002)
    assert box.bottom_z == pytest.approx(0.15, abs=0.002)
    assert box.center[2] == pytest.approx(0.165, abs=0.002)
    line = detect(_stacked(), query).text.splitlines()[1]
    assert "height 0.030" in line and "0.165]" in line


def test_an_object_standing_on_another_spans_itself() -> None:
    [block] = detect(_stacked(), "block").boxes
    [plate] = detect(_stacked(), "plate").boxes
    assert block is not None and plate is not None
    assert block.bottom_z == pytest.approx(0.02, abs=0.002)
    assert block.height == pytest.approx(0.05, abs=0.002)
    assert plate.bottom_z == 0.0 and plate.height == pytest.approx(0.02, abs=0.002)
    # a whole object still reaches down to the table
    [bottle] = detect(_stacked(), "bottle").boxes
    assert bottle is not None and bottle.bottom_z == 0.0
    assert bottle.height == pytest.approx(0.18, abs=0.002)


def test_z_is_never_below_the_table() -> None:
    res = detect(_frame(), "apple")
    [box] = res.boxes
    assert box is not None and box.center[2] >= 0.0
    assert abs(box.top_z - 0.075) < 0.001


def test_format_documentation_names_every_printed_field() -> None:
    line = detect(_frame(), "block").text.splitlines()[1]
    for field in ("position", "width", "length", "height", "yaw_width", "yaw_length"):
        assert field in line and field in PRINTOUT_FORMAT
