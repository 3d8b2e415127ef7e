"""The simulated tabletop world: scene building, stepping, cameras, recording."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("PYOPENGL_PLATFORM", "egl")

from trajgen.sim.assets import AssetError
from trajgen.sim.cameras import RenderError, camera_info
from trajgen.sim.contacts import TOUCH_DISTANCE
from trajgen.sim.objects import (
    COLOURS,
    OBJECT_KINDS,
    GeomShape,
    ObjectKind,
    UnknownObjectError,
    get_kind,
)
from trajgen.sim.recording import FrameStream, Recording, write_video
from trajgen.sim.robot_models import (
    PANDA,
    ROBOT_MODELS,
    RobotModel,
    UnknownRobotModelError,
    get_robot_model,
)
from trajgen.sim.scene import (
    CAMERAS,
    PHYSICS_TIMESTEP,
    TABLE,
    BuiltScene,
    CameraSpec,
    SceneError,
    SceneObject,
    TableSpec,
    build_scene,
)
from trajgen.sim.types import (
    CameraInfo,
    Frame,
    ObjectSpec,
    SceneSpec,
    SegmentLabel,
    Trace,
)
from trajgen.sim.video import Panel, VideoWriter
from trajgen.sim.world import CONTROL_TICK_STEPS, ObjectPose, StepCallback, World

__all__ = [
    "CAMERAS",
    "COLOURS",
    "CONTROL_TICK_STEPS",
    "OBJECT_KINDS",
    "PANDA",
    "PHYSICS_TIMESTEP",
    "ROBOT_MODELS",
    "TABLE",
    "TOUCH_DISTANCE",
    "AssetError",
    "BuiltScene",
    "CameraInfo",
    "CameraSpec",
    "Frame",
    "FrameStream",
    "GeomShape",
    "ObjectKind",
    "ObjectPose",
    "ObjectSpec",
    "Panel",
    "Recording",
    "RenderError",
    "RobotModel",
    "SceneError",
    "SceneObject",
    "SceneSpec",
    "SegmentLabel",
    "StepCallback",
    "TableSpec",
    "Trace",
    "UnknownObjectError",
    "UnknownRobotModelError",
    "VideoWriter",
    "World",
    "build_scene",
    "camera_info",
    "get_kind",
    "get_robot_model",
    "write_video",
]
