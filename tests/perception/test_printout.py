import math

import numpy as np
import pytest

from trajgen.perception import (
    Box3D,
    Detection,
    detect,
    format_detections,
    parse_printout,
)
from trajgen.perception.printout import PRINTED_DECIMALS
from trajgen.perception.synthetic import Cuboid, Cylinder, render, top_down_camera

from .scenes import label

HALF_STEP = 0.5 * 10.0**-PRINTED_DECIMALS + 1e-12


def _random_box(rng: np.random.Generator) -> Box3D:
    w, ln = sorted(rng.uniform(0.01, 0.3, 2))
    yaw_w = float(rng.uniform(-math.pi / 2, math.pi / 2))
    height = float(rng.uniform(0.01, 0.3))
    centre = (float(rng.uniform(-0.5, 0.5)), float(rng.uniform(0.2, 0.8)), height / 2)
    return Box3D(centre, float(w), float(ln), height, yaw_w, yaw_w - math.pi / 2, n_points=50)


def _values(b: Box3D) -> list[float]:
    return [*b.center, b.width, b.length, b.height, b.yaw_width, b.yaw_length]


@pytest.mark.parametrize("seed", range(20))
def test_write_then_parse_gives_the_same_boxes_to_the_printed_precision(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 5))
    dets = tuple(Detection(f"thing {i + 1}", box=_random_box(rng)) for i in range(n))
    text = format_detections("thing", dets)
    [section] = parse_printout(text)
    assert section.query == "thing" and section.text == text
    assert [d.name for d in section.detections] == [d.name for d in dets]
    for wrote, read in zip(dets, section.detections, strict=True):
        assert read.box is not None and wrote.box is not None
        assert read.box.n_points == 0 and read.box.fill is None and read.mask is None
        assert _values(read.box) == pytest.approx(_values(wrote.box), abs=HALF_STEP)
        assert read.top == pytest.approx(wrote.box.top_z, abs=2 * HALF_STEP)


def test_unmeasurable_instances_keep_their_place_and_nothing_found_is_empty() -> None:
    box = Box3D((0.1, 0.5, 0.06), 0.066, 0.066, 0.12, 0.0, -math.pi / 2)
    dets = (Detection("can 1", box=box), Detection("can 2"), Detection("can 3", box=box))
    text = "\n".join(
        [
            "some printed line of the model's own",
            format_detections("cans", dets),
            format_detections("pear", ()),
            format_detections("can", dets[:1]),
        ]
    )
    cans, pear, can = parse_printout(text)
    assert [d.name for d in cans.detections] == ["can 1", "can 2", "can 3"]
    assert [b is None for b in cans.boxes] == [False, True, False]
    assert [d.name for d in cans.measured] == ["can 1", "can 3"]
    assert pear.query == "pear" and pear.detections == ()
    assert can.query == "can" and can.measured[0].x == pytest.approx(0.1)
    with pytest.raises(ValueError, match="'can 2' was seen but not measured"):
        _ = cans.detections[1].x


def test_a_measured_printout_parses_back_to_the_fitted_boxes() -> None:
    info = top_down_camera(320, 240, eye=(0.0, 0.5, 1.0))
    frame = render(
        info,
        [
            Cylinder(label(1, "can_1", "can"), 0.15, 0.55, 0.033, 0.122),
            Cuboid(label(2, "block_1", "block"), -0.1, 0.45, 0.5, 0.08, 0.04, 0.05),
        ],
    )
    res = detect(frame, "objects")
    [back] = parse_printout(res.text)
    assert [d.name for d in back.detections] == [d.name for d in res.detections]
    for fitted, read in zip(res.boxes, back.boxes, strict=True):
        assert fitted is not None and read is not None
        assert _values(read) == pytest.approx(_values(fitted), abs=HALF_STEP)
