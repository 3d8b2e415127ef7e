"""Fixtures shared by the agent tests."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from fakes.world import GOAL, FakeEnvironment, PointRobot
from trajgen.agent import SandboxJudge, SandboxRunner
from trajgen.prompts import MAIN_TOOLS, bind

Parts = tuple[FakeEnvironment, SandboxRunner, SandboxJudge]


@pytest.fixture
def parts() -> Iterator[Parts]:
    """A fake world with one cube, the real sandbox runner and judge over it."""
    env = FakeEnvironment(PointRobot(), {"cube": GOAL}, GOAL)
    runner = SandboxRunner(bind(MAIN_TOOLS, env))
    judge = SandboxJudge()
    yield env, runner, judge
    runner.close()
    judge.close()
