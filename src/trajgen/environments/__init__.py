"""Worlds the episode loop acts in: a task's simulated world (SimEnvironment), and the
protocol a method's API handlers reach it through (ToolEnvironment)."""

from trajgen.environments.protocols import ToolEnvironment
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
    "HoldingRobot",
    "SimEnvironment",
    "ToolEnvironment",
]
