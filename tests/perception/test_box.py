import math

import numpy as np
import pytest

from trajgen.perception import BoxFitParams, Camera, fit_box, points_to_box, side_yaw
from trajgen.perception.synthetic import Cuboid, Cylinder, render, top_down_camera

from .scenes import label, yaw_error

BOX = label(1, "box_1", "box")


def test_side_yaw_convention() -> None:
    for a in np.linspace(-10, 10, 401):
        f = side_yaw(math.cos(a), math.sin(a))
        assert -math.pi / 2 <= f < math.pi / 2
        assert yaw_error(f, float(a), math.pi) < 1e-9
    # At yaw 0 the fingers close along x; a side along y is grasped across at yaw -pi/2.
    assert side_yaw(1.0, 0.0) == 0.0
    assert side_yaw(-1.0, 0.0) == 0.0
    assert side_yaw(0.0, 1.0) == -math.pi / 2
    assert side_yaw(1.0, 1.0) == pytest.approx(math.pi / 4)


@pytest.mark.parametrize(("width", "height"), [(640, 480), (256, 256)])
def test_box_pose_and_size_over_yaw_0_to_90(width: int, height: int) -> None:
    info = top_down_camera(width, height, fovy_deg=45.0, eye=(0.0, 0.5, 0.9))
    cam = Camera.from_info(info)
    pixel = cam.ground_sample(0.9 - 0.07)
    for deg in np.arange(0.0, 90.1, 2.5):
        yaw = math.radians(float(deg))
        shape = Cuboid(BOX, 0.05, 0.53, yaw, length=0.12, width=0.05, height=0.07)
        frame = render(info, [shape])
        assert frame.segmentation is not None and frame.depth is not None
        box = fit_box(frame.segmentation == 1, frame.depth, cam)
        assert box is not None
        assert math.hypot(box.center[0] - 0.05, box.center[1] - 0.53) <= max(0.003, pixel)
        assert abs(box.top_z - 0.07) <= 0.002
        assert abs(box.center[2] - 0.035) <= 0.002
        assert abs(box.width - 0.05) <= max(0.005, 1.5 * pixel)
        assert abs(box.length - 0.12) <= max(0.005, 1.5 * pixel)
        assert abs(box.height - 0.07) <= 0.002
        # The length side runs along the shape's yaw, the width side across it.
        assert math.degrees(yaw_error(box.yaw_length, yaw, math.pi)) <= 3.0
        assert math.degrees(yaw_error(box.yaw_width, yaw + math.pi / 2, math.pi)) <= 3.0
        for a in (box.yaw_width, box.yaw_length):
            assert -math.pi / 2 <= a < math.pi / 2
        assert box.width <= box.length and not box.round


def test_width_is_always_the_shorter_side_near_yaw_zero() -> None:
    info = top_down_camera(640, 480)
    cam = Camera.from_info(info)
    for deg in (-1.0, -0.2, 0.0, 0.2, 1.0, 89.5, 90.5):
        frame = render(info, [Cuboid(BOX, 0.0, 0.5, math.radians(deg), 0.09, 0.06, 0.05)])
        assert frame.segmentation is not None and frame.depth is not None
        box = fit_box(frame.segmentation == 1, frame.depth, cam)
        assert box is not None
        assert box.width == pytest.approx(0.06, abs=0.003)
        assert box.length == pytest.approx(0.09, abs=0.003)
        assert math.degrees(yaw_error(box.yaw_length, math.radians(deg), math.pi)) < 3.0


def test_cylinder_is_round_and_sized_by_its_diameter() -> None:
    info = top_down_camera(640, 480)
    cam = Camera.from_info(info)
    frame = render(info, [Cylinder(BOX, -0.1, 0.45, radius=0.033, height=0.12)])
    assert frame.segmentation is not None and frame.depth is not None
    box = fit_box(frame.segmentation == 1, frame.depth, cam)
    assert box is not None and box.round
    assert box.width == pytest.approx(0.066, abs=0.003)
    assert box.length == pytest.approx(0.066, abs=0.003)
    assert box.top_z == pytest.approx(0.12, abs=0.001)


def test_empty_and_tiny_masks_are_not_found() -> None:
    info = top_down_camera(64, 48)
    cam = Camera.from_info(info)
    depth = np.full((48, 64), 0.9, dtype=np.float32)
    mask = np.zeros((48, 64), dtype=bool)
    assert fit_box(mask, depth, cam) is None
    mask[10, 10] = True
    assert fit_box(mask, depth, cam) is None
    mask[10, 11] = True
    assert fit_box(mask, depth, cam) is None
    mask[11, 10] = True
    assert fit_box(mask, depth, cam) is not None
    depth[mask] = np.nan
    assert fit_box(mask, depth, cam) is None


def test_specks_and_table_bleed_do_not_grow_the_box() -> None:
    info = top_down_camera(640, 480)
    cam = Camera.from_info(info)
    frame = render(info, [Cuboid(BOX, 0.0, 0.5, 0.3, 0.1, 0.04, 0.06)])
    assert frame.segmentation is not None and frame.depth is not None
    clean = frame.segmentation == 1
    ref = fit_box(clean, frame.depth, cam)
    dirty = clean.copy()
    dirty[5:7, 5:7] = True  # a 4-pixel speck on the table far away
    dirty[400, 600] = True
    rows, cols = np.nonzero(clean)
    dirty[rows.min() - 3 : rows.min(), cols.min() : cols.max()] = True  # bleed onto the table
    box = fit_box(dirty, frame.depth, cam)
    assert ref is not None and box is not None
    assert box.center[0] == pytest.approx(ref.center[0], abs=1e-3)
    assert box.center[1] == pytest.approx(ref.center[1], abs=1e-3)
    assert box.length == pytest.approx(ref.length, abs=1e-3)
    assert box.width == pytest.approx(ref.width, abs=1e-3)


def test_points_below_the_table_never_put_the_box_below_it() -> None:
    pts = np.array([[0.0, 0.0, -0.01], [0.01, 0.0, -0.02], [0.0, 0.02, -0.01], [0.01, 0.02, -0.03]])
    box = points_to_box(pts, params=BoxFitParams(table_z=0.0))
    assert box is not None
    assert box.center[2] >= 0.0 and box.top_z == 0.0 and box.height == 0.0


def test_mask_shape_mismatch_names_the_expected_shape() -> None:
    cam = Camera.from_info(top_down_camera(64, 48))
    with pytest.raises(ValueError, match=r"\(48, 64\)"):
        fit_box(np.zeros((10, 10), bool), np.zeros((10, 10), np.float32), cam)


def test_the_support_percentile_is_numpys_bit_for_bit() -> None:
    from trajgen.perception.box import _percentile

    rng = np.random.default_rng(5)
    for n in [1, 2, 3, 4, 5, 7, 8, 9, 64, 333, 1000]:
        for q in (0.0, 10.0, 25.0, 33.3, 50.0, 75.0, 99.0, 100.0):
            values = rng.normal(0.05, 0.02, n)
            values[: n // 3] = values[0]  # ties, as depth pixels of a flat table give
            rng.shuffle(values)
            assert _percentile(values.copy(), q) == float(np.percentile(values, q)), (n, q)
