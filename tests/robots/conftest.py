"""Fixtures of the robot tests: franky-sim, one server per test module."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from robots.franky_server import SimServer, franky_sim


@pytest.fixture(scope="module")
def server() -> Iterator[SimServer]:
    """franky-sim with a cube at franky_server.CUBE (skips without the franky extra)."""
    with franky_sim() as running:
        yield running
