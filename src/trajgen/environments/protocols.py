"""What a method's API (the functions its prompt offers the model) may reach of a
simulated environment: the world, the robot through its protocol, the episode's
settings, detection and measurement, the gripper and task completion. It implements
the main prompt's tools (trajgen.prompts.RobotApi: one method per tool).

The Code-as-Policies-style baseline builds its motion primitives on this protocol
(never on SimEnvironment itself), so baselines depend on the protocol only.
"""

from __future__ import annotations

from typing import Protocol

from trajgen.agent.config import EpisodeConfig
from trajgen.perception import Box3D
from trajgen.robots import Robot
from trajgen.sandbox import Reply
from trajgen.sim import World

__all__ = ["ToolEnvironment"]


class ToolEnvironment(Protocol):
    """A simulated episode's world as a method's API handlers use it (a RobotApi).

    world: the simulated world (the baseline reads scene names and ground-truth
    geometry from it). robot: the robot, through the Robot protocol. config: the
    episode's settings (e.g. its perception mode).
    """

    @property
    def world(self) -> World: ...

    @property
    def robot(self) -> Robot: ...

    @property
    def config(self) -> EpisodeConfig: ...

    def detect_object(self, object_name: object) -> Reply:
        """detect_object as the model calls it: the printout of the detected boxes."""
        ...

    def execute_trajectory(self, trajectory: object) -> None: ...

    def detected(self) -> list[str]:
        """The queries detect_object was called with in this attempt, in order."""
        ...

    def measure(self, object_name: str, part: str | None = None) -> Box3D | None:
        """The box of a scene object (or its part) now, as the perception mode measures."""
        ...

    def open_gripper(self) -> None: ...

    def close_gripper(self) -> None: ...

    def task_completed(self) -> None: ...
