"""Shared fixtures for the sandbox tests: real worker processes, no mocks.

The suite proves the OS layers separately when run four ways: as root (workers
drop to nobody) and as an unprivileged user (workers keep the user's uid, as on
a desktop), each with Landlock on and with TRAJGEN_SANDBOX_LANDLOCK=off, e.g.
`setpriv --reuid=nobody --regid=nogroup --clear-groups env TRAJGEN_SANDBOX_LANDLOCK=off
python -m pytest tests/sandbox`. The OS probe of test_sandbox_confine.py runs
its unprivileged and Landlock-off modes in every one of them. Workers are forked from
the template process unless TRAJGEN_SANDBOX_TEMPLATE=off; the confinement, limits and
parent tests run both ways regardless (the worker_start fixture).
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from trajgen.sandbox import Reply, Sandbox, SandboxLimits, discard_spare
from trajgen.sandbox.sandbox import TEMPLATE_SWITCH
from trajgen.trajectory import validate_trajectory

SECRET = "trajgen-test-secret-7f3a9c"

FAST_LIMITS = SandboxLimits(timeout_s=1.0, cpu_s=3, memory_bytes=768 << 20, max_output_chars=4000)


class RobotStub:
    """Handlers shaped like the agent's: they record what they were given."""

    def __init__(self) -> None:
        self.trajectories: list[list[list[float]]] = []
        self.gripper: list[str] = []

    def detect_object(self, name: str) -> None:
        print(f"{name}: center [0.100, 0.500, 0.030] m, size [0.060, 0.060, 0.060] m")

    def execute_trajectory(self, poses: Any) -> None:
        validate_trajectory(poses)
        self.trajectories.append(poses)

    def open_gripper(self) -> None:
        self.gripper.append("open")

    def close_gripper(self) -> None:
        self.gripper.append("close")

    def task_completed(self) -> Reply:
        return Reply(value=True, text="task_completed: checking the object tracks")

    def api(self) -> dict[str, Any]:
        return {
            "detect_object": self.detect_object,
            "execute_trajectory": self.execute_trajectory,
            "open_gripper": self.open_gripper,
            "close_gripper": self.close_gripper,
            "task_completed": self.task_completed,
        }


@pytest.fixture(params=["template", "cold"])
def worker_start(request: pytest.FixtureRequest, monkeypatch: pytest.MonkeyPatch) -> Iterator[str]:
    """Workers forked from the template, or each started cold (a fresh interpreter)."""
    monkeypatch.setenv(TEMPLATE_SWITCH, "on" if request.param == "template" else "off")
    discard_spare()  # a spare of the other kind would be taken first
    yield str(request.param)
    discard_spare()


@pytest.fixture
def secret() -> str:
    """The value of an API-key-like variable set in the parent for sandbox tests."""
    return SECRET


@pytest.fixture
def robot() -> RobotStub:
    return RobotStub()


@pytest.fixture
def sandbox(robot: RobotStub, monkeypatch: pytest.MonkeyPatch) -> Iterator[Sandbox]:
    monkeypatch.setenv("TRAJGEN_SECRET_API_KEY", SECRET)
    with Sandbox(robot.api(), FAST_LIMITS) as sb:
        yield sb


@pytest.fixture
def sentinel(tmp_path: Path) -> Path:
    path = tmp_path / "sentinel.txt"
    path.write_text("untouched")
    return path
