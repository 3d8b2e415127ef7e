"""franky-sim for the tests, started as a subprocess (franky_sim_server.py: franky-sim
with a cube, its O_T_EE defect corrected) and stopped by its pid, also when a test fails.
The `server` fixture (tests/robots/conftest.py) starts one per test module; a robot takes
one client at a time. It skips only when the franky extra is not installed."""

from __future__ import annotations

import math
import os
import queue
import signal
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from multiprocessing.connection import Client
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from trajgen.robots.franky import FRANKY_INSTALL, from_base, to_base

SERVER = Path(__file__).with_name("franky_sim_server.py")
AUTHKEY = b"trajgen-franky-sim"
CUBE = (0.0, 0.5)  # trajgen's x, y (m) of the cube's centre; 4 cm cube on the floor
TCP_IN_HAND = 0.1029  # m, the controlled point below the hand body (the Panda's)
START_WAIT = 60.0  # s, bound on the server's start under a loaded machine
SKIP_REASON = f"the franky extra is not installed: {FRANKY_INSTALL}"


@dataclass
class SimServer:
    host: str
    query_port: int
    pid: int

    def ask(self, what: str) -> Any:
        with Client(("127.0.0.1", self.query_port), authkey=AUTHKEY) as conn:
            conn.send(what)
            return conn.recv()

    def cube(self) -> np.ndarray:
        return np.array(from_base(*self.ask("cube")))

    def true_pose(self) -> np.ndarray:
        """The controlled point [x, y, z, yaw] from MuJoCo's hand body, in trajgen's frame."""
        pos, mat = self.ask("hand")
        r = np.array(mat).reshape(3, 3)
        tcp = np.array(pos) + r[:, 2] * TCP_IN_HAND
        return np.array([*from_base(*tcp), math.atan2(r[1, 0], r[0, 0])])


def _read_lines(proc: subprocess.Popen[str], out: queue.Queue[str]) -> None:
    assert proc.stdout is not None
    for line in proc.stdout:
        out.put(line.strip())


def _stop(proc: subprocess.Popen[str]) -> None:
    if proc.poll() is None:
        os.kill(proc.pid, signal.SIGTERM)
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            os.kill(proc.pid, signal.SIGKILL)
            proc.wait(timeout=10)


@contextmanager
def franky_sim(cube: tuple[float, float] = CUBE) -> Iterator[SimServer]:
    """A franky-sim server with a 4 cm cube at trajgen's (x, y) = cube (m), ready for a
    client; stopped by its pid on exit."""
    pytest.importorskip("franky", reason=SKIP_REASON)
    bx, by, _ = to_base(*cube, 0.0)
    proc = subprocess.Popen(
        [sys.executable, str(SERVER), "--cube", str(bx), str(by)],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    try:
        lines: queue.Queue[str] = queue.Queue()
        threading.Thread(target=_read_lines, args=(proc, lines), daemon=True).start()
        found: dict[str, str] = {}
        seen: list[str] = []
        deadline = time.monotonic() + START_WAIT
        while len(found) < 2:
            left = deadline - time.monotonic()
            if left <= 0 or proc.poll() is not None:
                pytest.fail(f"franky-sim did not start within {START_WAIT:g} s: {seen}")
            try:
                line = lines.get(timeout=min(left, 1.0))
            except queue.Empty:
                continue
            seen.append(line)
            key, _, value = line.partition(" ")
            if key in ("robot", "query"):
                found[key] = value
        host = found["robot"]
        while True:  # ready when the robot's command port accepts
            try:
                socket.create_connection((host, 1337), timeout=1.0).close()
                break
            except OSError:
                if time.monotonic() > deadline:
                    pytest.fail(f"franky-sim's port {host}:1337 did not open")
                time.sleep(0.05)
        yield SimServer(host, int(found["query"]), proc.pid)
    finally:
        _stop(proc)
