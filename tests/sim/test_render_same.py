"""The scene's GL contexts give the pixels of one mujoco.Renderer per image size on the
full model, and depth and segmentation from one render equal those of two. Neither the
context of the cameras that hide the robot (its model has no robot meshes) nor depth and
segmentation rendered without multisampling change a pixel.

The reference is the way frames were rendered before: a mujoco.Renderer made for the
image's size, three renders (RGB, depth, segmentation). Both run on the same state of
real task scenes, at the detection and tracking sizes and one larger than any camera's
(a context's buffer is as large as the images asked of it), with and without the robot.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from trajgen.cli.demo import line
from trajgen.robots import SimPanda
from trajgen.sim import World
from trajgen.sim.cameras import ROBOT_GROUP
from trajgen.sim.scene import HIDDEN_GROUP
from trajgen.tasks import episode_rng, get_task


def _reference(world: World, camera: str, width: int, height: int, robot: bool) -> dict:
    m = world.model
    r = mujoco.Renderer(m, height=height, width=width)
    try:
        opt = mujoco.MjvOption()
        opt.geomgroup[ROBOT_GROUP] = 1 if robot else 0
        opt.geomgroup[HIDDEN_GROUP] = 0
        r.update_scene(world.data, camera=camera, scene_option=opt)
        rgb = np.array(r.render(), dtype=np.uint8)
        r.enable_depth_rendering()
        depth = np.array(r.render(), dtype=np.float32)
        r.disable_depth_rendering()
        far = m.vis.map.zfar * m.stat.extent
        depth[depth >= far * 0.999] = np.nan
        r.enable_segmentation_rendering()
        ids = r.render()
        r.disable_segmentation_rendering()
    finally:
        r.close()
    lut = np.concatenate([[0], world.built.geom_seg]).astype(np.int32)
    is_geom = ids[..., 1] == int(mujoco.mjtObj.mjOBJ_GEOM)
    seg = np.where(is_geom, lut[ids[..., 0] + 1], 0).astype(np.int32)
    return {"rgb": rgb, "depth": depth, "segmentation": seg}


@pytest.mark.parametrize(
    "task_id",
    [
        "pick_rightmost_can",
        "place_apple_in_bowl",
        "insert_bread_into_toaster",
        "hang_towel_on_rack",
    ],
)
def test_frames_equal_the_per_size_renderers(task_id: str) -> None:
    task = get_task(task_id)
    world = World(task.build_scene(episode_rng(task_id, 0, 0)))
    robot = SimPanda(world)
    start = robot.ee_pose().to_list()
    robot.execute(line(start, [0.05, 0.45, 0.12, 0.4], 20))  # the arm over the table
    try:
        for camera, width, height, show in [
            ("top", 320, 240, None),
            ("top", 640, 480, None),
            ("top", 320, 240, True),
            ("front", 320, 240, None),
            ("top", 1000, 750, None),  # larger than any camera's: the buffer grows
            ("top", 320, 240, None),
        ]:
            frame = world.render(camera, width=width, height=height, show_robot=show)
            spec = world.cameras[camera]
            ref = _reference(
                world, camera, width, height, spec.show_robot if show is None else show
            )
            assert frame.rgb is not None and frame.depth is not None
            assert frame.segmentation is not None
            np.testing.assert_array_equal(frame.rgb, ref["rgb"])
            np.testing.assert_array_equal(frame.depth, ref["depth"])  # NaN where NaN
            np.testing.assert_array_equal(frame.segmentation, ref["segmentation"])
            assert len(np.unique(frame.segmentation)) > 2  # objects are in view
            only = world.render(camera, width=width, height=height, rgb=False, depth=False,
                                show_robot=show)  # fmt: skip
            assert only.rgb is None and only.depth is None
            np.testing.assert_array_equal(only.segmentation, ref["segmentation"])
    finally:
        world.close()


def test_a_frame_rendered_later_shows_the_state_it_was_asked_at() -> None:
    task = get_task("pick_rightmost_can")
    world = World(task.build_scene(episode_rng(task.id, 0, 0)))
    robot = SimPanda(world)
    start = robot.ee_pose().to_list()
    try:
        robot.execute(line(start, [0.05, 0.45, 0.12, 0.4], 10))
        now = world.render("front", width=320, height=240)
        later = world.render_later("front", width=320, height=240)
        robot.execute(line(robot.ee_pose().to_list(), [-0.1, 0.5, 0.2, 0.0], 10))  # moves on
        moved = world.render("front", width=320, height=240)
        frame = later.result()
        assert frame.time == now.time < moved.time
        for a, b, c in ((frame.rgb, now.rgb, moved.rgb), (frame.depth, now.depth, moved.depth)):
            np.testing.assert_array_equal(a, b)
            assert not np.array_equal(b, c)
        np.testing.assert_array_equal(frame.segmentation, now.segmentation)
        np.testing.assert_array_equal(frame.camera.world_from_camera, now.camera.world_from_camera)
    finally:
        world.close()


def test_frames_rendered_later_from_reused_state_copies_each_show_their_own_state() -> None:
    task = get_task("pick_rightmost_can")
    world = World(task.build_scene(episode_rng(task.id, 0, 0)))
    robot = SimPanda(world)
    start = robot.ee_pose().to_list()
    try:
        for end in ([0.05, 0.45, 0.12, 0.4], [-0.1, 0.5, 0.2, 0.0], [0.1, 0.4, 0.25, -0.5]):
            now = world.render("front", width=160, height=120)
            later = world.render_later("front", width=160, height=120)
            robot.execute(line(start, end, 5))  # the copy comes back once rendered
            frame = later.result()
            assert frame.time == now.time
            np.testing.assert_array_equal(frame.rgb, now.rgb)
            np.testing.assert_array_equal(frame.depth, now.depth)
            np.testing.assert_array_equal(frame.segmentation, now.segmentation)
            start = end
    finally:
        world.close()
