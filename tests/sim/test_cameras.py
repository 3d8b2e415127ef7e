import numpy as np
import pytest

from trajgen.sim import CameraInfo, ObjectSpec, SceneSpec, World

# the sponge's top face is a flat rectangle 0.10 x 0.066 m at z = 0.032
SPONGE = (0.1, 0.5)
TOP_Z = 0.032


@pytest.fixture(scope="module")
def world() -> World:
    return World(
        SceneSpec(
            (
                ObjectSpec("sponge", "sponge", *SPONGE),
                ObjectSpec("bowl", "bowl", -0.2, 0.45),
                ObjectSpec("can", "can", 0.25, 0.65),
            )
        )
    )


def project(cam: CameraInfo, p: np.ndarray) -> tuple[np.ndarray, float]:
    pc = np.linalg.inv(cam.world_from_camera) @ np.append(p, 1.0)
    u = cam.fx * pc[0] / pc[2] + cam.cx
    v = cam.fy * pc[1] / pc[2] + cam.cy
    return np.array([u, v]), float(pc[2])


def ray_plane_depth(cam: CameraInfo, u: int, v: int, z: float) -> float:
    """Depth along the optical axis of the plane z through pixel (u, v)'s centre."""
    d_cam = np.array([(u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, 1.0])
    r, o = cam.world_from_camera[:3, :3], cam.world_from_camera[:3, 3]
    d_world = r @ d_cam
    return float((z - o[2]) / d_world[2])


@pytest.mark.parametrize(("camera", "size"), [("top", (256, 256)), ("front", (320, 240))])
def test_known_point_lands_on_its_pixel_with_its_depth(
    world: World, camera: str, size: tuple[int, int]
) -> None:
    frame = world.render(camera, width=size[0], height=size[1], rgb=False)
    cam = frame.camera
    assert frame.depth is not None and frame.segmentation is not None
    assert frame.depth.dtype == np.float32 and frame.segmentation.dtype == np.int32
    sponge_id = world.built.object("sponge").seg_id
    centre = np.array([*SPONGE, TOP_Z])
    uv, z_cam = project(cam, centre)
    u, v = (round(float(c)) for c in uv)
    assert frame.segmentation[v, u] == sponge_id
    assert frame.labels[sponge_id].object_name == "sponge"
    # the pixel centre's ray hits the flat top face: depth is exact along the axis
    assert frame.depth[v, u] == pytest.approx(ray_plane_depth(cam, u, v, TOP_Z), abs=1e-3)
    assert frame.depth[v, u] == pytest.approx(z_cam, abs=5e-3)
    # the face's edges project where the renderer draws them (within a pixel)
    for dx in (-0.045, 0.045):
        uv_edge, _ = project(cam, centre + np.array([dx, 0.0, 0.0]))
        ue, ve = (round(float(c)) for c in uv_edge)
        assert frame.segmentation[ve, ue] == sponge_id
    if camera != "top":
        return  # a tilted camera sees the sponge's sides beyond the top face's edges
    for dx in (-0.056, 0.056):
        uv_out, _ = project(cam, centre + np.array([dx, 0.0, 0.0]))
        uo, vo = (round(float(c)) for c in uv_out)
        assert frame.segmentation[vo, uo] != sponge_id


def test_top_camera_looks_straight_down_with_x_right_y_up(world: World) -> None:
    cam = world.camera_info("top", 640, 480)
    r = cam.world_from_camera[:3, :3]
    assert r[:, 2] == pytest.approx([0.0, 0.0, -1.0])  # optical axis down
    assert r[:, 0] == pytest.approx([1.0, 0.0, 0.0])  # image right = world +x
    assert r[:, 1] == pytest.approx([0.0, -1.0, 0.0])  # image down = towards the robot
    assert cam.cx == 319.5 and cam.cy == 239.5 and cam.fx == cam.fy
    # the table's near edge is in view
    uv, _ = project(cam, np.array([0.0, world.table.y_min, 0.0]))
    assert 0 <= uv[1] < 480


def test_segmentation_maps_to_the_right_labels(world: World) -> None:
    frame = world.render("top", width=320, height=240, rgb=False, depth=False)
    seg = frame.segmentation
    assert seg is not None
    present = set(np.unique(seg)) - {0}
    assert present == set(frame.labels)  # every object and part is visible
    bowl = world.built.object("bowl")
    rim = bowl.part_seg_ids["rim"]
    assert frame.labels[rim].part == "rim" and frame.labels[rim].object_name == "bowl"
    uv, _ = project(frame.camera, np.array([0.25, 0.65, 0.12]))  # top of the can
    assert frame.labels[int(seg[round(uv[1]), round(uv[0])])].object_name == "can"


def test_rgb_no_shadows_and_robot_visibility(world: World) -> None:
    assert world.model.vis.quality.shadowsize == 0
    assert not world.model.light_castshadow.any()
    top = world.render("top", width=160, height=120, depth=False, segmentation=False)
    top_robot = world.render(
        "top", width=160, height=120, depth=False, segmentation=False, show_robot=True
    )
    assert top.rgb is not None and top.rgb.shape == (120, 160, 3) and top.rgb.dtype == np.uint8
    assert top_robot.rgb is not None and (top.rgb != top_robot.rgb).any()
    front = world.render("front", width=160, height=120, rgb=False, segmentation=False)
    assert front.depth is not None and np.isnan(front.depth).any()  # sky: no surface
    assert not np.isnan(top.depth if top.depth is not None else np.zeros(1)).any()
