"""Worlds the episode loop acts in: a task's simulated world (SimEnvironment), a real
robot with a camera (RealEnvironment over a trajgen.perception FrameSource; HoldLastFrame
keeps a recording's last frame), and the protocol a method's
API handlers reach a simulated one through (ToolEnvironment).

One module per job: handlers (the main prompt's tools over a Robot and a detector, shared
by both environments), block_guard (a code block's bound on simulated time), tracking (an
attempt's track table and ground truth), model_images (the images sent to the model),
video (overlays and the mp4); sim and real compose them."""

from trajgen.environments.detections import detected_box
from trajgen.environments.protocols import ToolEnvironment
from trajgen.environments.real import HoldLastFrame, RealEnvironment, TrackerFactory
from trajgen.environments.sim import (
    DETECTION_SIZE,
    MAX_BLOCK_SIM_S,
    TRACKING_SIZE,
    HoldingRobot,
    SimEnvironment,
)

__all__ = [
    "DETECTION_SIZE",
    "MAX_BLOCK_SIM_S",
    "TRACKING_SIZE",
    "HoldLastFrame",
    "HoldingRobot",
    "RealEnvironment",
    "SimEnvironment",
    "ToolEnvironment",
    "TrackerFactory",
    "detected_box",
]
