import math

import numpy as np
import pytest

from trajgen.perception import Camera, look_at
from trajgen.perception.synthetic import top_down_camera
from trajgen.sim.types import CameraInfo


def _oblique() -> Camera:
    return Camera(
        width=320,
        height=240,
        fx=300.0,
        fy=310.0,
        cx=161.3,
        cy=118.9,
        world_from_camera=look_at((0.4, -0.2, 0.8), (0.0, 0.5, 0.0), up=(0.0, 0.0, 1.0)),
    )


def test_deproject_then_project_returns_the_pixels() -> None:
    cam = _oblique()
    rng = np.random.default_rng(0)
    u = rng.uniform(0, 319, 500)
    v = rng.uniform(0, 239, 500)
    z = rng.uniform(0.3, 2.0, 500)
    uv, depth = cam.project(cam.deproject_pixels(u, v, z))
    np.testing.assert_allclose(uv[:, 0], u, atol=1e-9)
    np.testing.assert_allclose(uv[:, 1], v, atol=1e-9)
    np.testing.assert_allclose(depth, z, atol=1e-12)


def test_principal_point_pixel_lies_on_the_optical_axis_without_half_pixel_offset() -> None:
    cam = _oblique()
    p = cam.deproject_pixels([cam.cx], [cam.cy], [1.5])[0]
    axis = cam.world_from_camera[:3, 2]
    np.testing.assert_allclose(p, cam.position + 1.5 * axis, atol=1e-12)
    # One pixel to the right moves by depth / fx along the camera's x-axis.
    q = cam.deproject_pixels([cam.cx + 1.0], [cam.cy], [1.5])[0]
    np.testing.assert_allclose(q - p, cam.world_from_camera[:3, 0] * 1.5 / cam.fx, atol=1e-12)


def test_depth_image_deprojection_matches_per_pixel_and_marks_invalid() -> None:
    cam = _oblique()
    depth = np.full((240, 320), 1.0, dtype=np.float32)
    depth[10, 20] = np.nan
    depth[11, 21] = 0.0
    pts = cam.deproject(depth)
    assert pts.shape == (240, 320, 3)
    assert np.isnan(pts[10, 20]).all() and np.isnan(pts[11, 21]).all()
    np.testing.assert_allclose(pts[100, 50], cam.deproject_pixels([50], [100], [1.0])[0])


def test_top_down_camera_puts_world_x_right_and_y_up_in_the_image() -> None:
    cam = Camera.from_info(top_down_camera(640, 480, eye=(0.0, 0.5, 1.0)))
    uv, z = cam.project([[0.0, 0.5, 0.0], [0.1, 0.5, 0.0], [0.0, 0.6, 0.0]])
    np.testing.assert_allclose(uv[0], [cam.cx, cam.cy], atol=1e-9)
    assert uv[1, 0] > uv[0, 0] and abs(uv[1, 1] - uv[0, 1]) < 1e-9
    assert uv[2, 1] < uv[0, 1] and abs(uv[2, 0] - uv[0, 0]) < 1e-9
    np.testing.assert_allclose(z, 1.0)


def test_from_info_and_from_intrinsics_agree() -> None:
    info = CameraInfo("c", 64, 48, 50.0, 51.0, 31.5, 23.5, look_at((0, 0, 1), (0, 0.1, 0)))
    a = Camera.from_info(info)
    b = Camera.from_intrinsics(a.K, 64, 48, info.world_from_camera)
    assert (a.fx, a.fy, a.cx, a.cy) == (b.fx, b.fy, b.cx, b.cy)
    np.testing.assert_array_equal(a.world_from_camera, b.world_from_camera)


def test_hand_eye_composes_base_gripper_and_camera_transforms() -> None:
    def pose(yaw: float, t: tuple[float, float, float]) -> np.ndarray:
        m = np.eye(4)
        c, s = math.cos(yaw), math.sin(yaw)
        m[:3, :3] = [[c, -s, 0], [s, c, 0], [0, 0, 1]]
        m[:3, 3] = t
        return m

    base_from_gripper = pose(0.3, (0.4, 0.1, 0.5))
    gripper_from_camera = pose(-1.0, (0.05, 0.0, 0.02))
    world_from_base = pose(math.pi / 2, (0.0, 0.0, 0.0))
    cam = Camera.from_hand_eye(
        np.array([[600, 0, 320], [0, 600, 240], [0, 0, 1]]),
        640,
        480,
        base_from_gripper=base_from_gripper,
        gripper_from_camera=gripper_from_camera,
        world_from_base=world_from_base,
    )
    expected = world_from_base @ base_from_gripper @ gripper_from_camera
    np.testing.assert_allclose(cam.world_from_camera, expected)
    np.testing.assert_allclose(cam.camera_from_world @ expected, np.eye(4), atol=1e-12)


def test_invalid_calibration_is_rejected_with_what_is_expected() -> None:
    bad = np.eye(4)
    bad[0, 0] = 2.0
    with pytest.raises(ValueError, match="proper rotation"):
        Camera(64, 48, 50.0, 50.0, 32.0, 24.0, bad)
    with pytest.raises(ValueError, match=r"\(3, 3\)"):
        Camera.from_intrinsics(np.eye(2), 64, 48, np.eye(4))
    with pytest.raises(ValueError, match="positive"):
        Camera(64, 48, 0.0, 50.0, 32.0, 24.0, np.eye(4))


def test_frames_of_one_calibration_share_one_camera_and_a_moved_one_gets_its_own() -> None:
    # Every rendered frame carries its own CameraInfo; a fixed camera's are equal.
    pose = look_at((0.0, 0.5, 1.0), (0.0, 0.5, 0.0))
    first = Camera.from_info(CameraInfo("top", 64, 48, 50.0, 50.0, 31.5, 23.5, pose))
    again = Camera.from_info(CameraInfo("top", 64, 48, 50.0, 50.0, 31.5, 23.5, pose.copy()))
    assert again is first
    moved_pose = look_at((0.1, 0.5, 1.0), (0.1, 0.5, 0.0))
    moved = Camera.from_info(CameraInfo("top", 64, 48, 50.0, 50.0, 31.5, 23.5, moved_pose))
    assert moved is not first
    np.testing.assert_array_equal(moved.world_from_camera, moved_pose)
    np.testing.assert_array_equal(first.world_from_camera, pose)
    assert Camera.from_info(CameraInfo("top", 32, 24, 25.0, 25.0, 15.5, 11.5, pose)) is not first


def test_an_invalid_calibration_is_refused_every_time() -> None:
    bad = np.eye(4)
    bad[0, 0] = 2.0
    info = CameraInfo("top", 64, 48, 50.0, 50.0, 31.5, 23.5, bad)
    for _ in range(2):
        with pytest.raises(ValueError, match="proper rotation"):
            Camera.from_info(info)
    with pytest.raises(ValueError, match=r"\(4, 4\)"):
        Camera.from_info(CameraInfo("top", 64, 48, 50.0, 50.0, 31.5, 23.5, np.eye(4)[:3]))


def test_deprojected_heights_are_the_z_of_the_deprojected_points() -> None:
    cam = _oblique()
    rng = np.random.default_rng(3)
    u, v = rng.integers(0, 320, 400), rng.integers(0, 240, 400)
    z = rng.uniform(0.3, 2.0, 400)
    z[::7] = np.nan
    z[::11] = 0.0
    np.testing.assert_array_equal(
        cam.deproject_heights(u, v, z), cam.deproject_pixels(u, v, z)[:, 2]
    )
