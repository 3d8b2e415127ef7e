"""The official MCP client launching `trajgen mcp` from this checkout, and a pick and place
computed from the printed boxes, as a client would."""

from __future__ import annotations

import math
import os
import re
import sys
from pathlib import Path
from typing import Any

from mcp.client.stdio import StdioServerParameters

import trajgen

SRC = Path(trajgen.__file__).parents[1]
LAUNCH = "from trajgen.cli import main; main()"


def server_params(*args: str) -> StdioServerParameters:
    """`trajgen mcp ARGS` with this checkout's package, headless rendering, nothing else
    of the environment (no API key reaches it)."""
    env = {
        "PYTHONPATH": str(SRC),
        "MUJOCO_GL": "egl",
        "PYOPENGL_PLATFORM": "egl",
        "PATH": os.environ.get("PATH", "/usr/bin:/bin"),
    }
    return StdioServerParameters(command=sys.executable, args=["-c", LAUNCH, "mcp", *args], env=env)


def start_pose(prompt: str) -> list[float]:
    """[x, y, z, yaw] where the prompt says the end effector starts."""
    m = re.search(r"At the start the end effector is at \[([^\]]+)\] with yaw ([-\d.]+)", prompt)
    assert m is not None, prompt[:500]
    return [*(float(v) for v in m.group(1).split(",")), float(m.group(2))]


def line(a: list[float], b: list[float], step: float = 0.01) -> list[list[float]]:
    """Poses from a (excluded) to b (included), at most step m apart, yaw interpolated."""
    n = max(1, math.ceil(math.dist(a[:3], b[:3]) / step))
    return [[a[i] + (b[i] - a[i]) * k / n for i in range(4)] for k in range(1, n + 1)]


def top(box: dict[str, Any]) -> float:
    return float(box["center"][2] + box["height"] / 2)


def pick_and_place(start: list[float], item: dict[str, Any], into: dict[str, Any]) -> list[Any]:
    """[trajectory, "close", trajectory, "open", trajectory]: above the item, down to 3 cm
    below its top, grasp across its width, lift, carry over the container, lower just
    inside, release, rise."""
    x, y = item["center"][:2]
    yaw = math.atan2(math.sin(item["yaw_width"]), math.cos(item["yaw_width"]))
    grasp = max(0.012, top(item) - min(0.03, top(item) / 2))
    above = [x, y, top(item) + 0.1, yaw]
    down = [x, y, grasp, yaw]
    lifted = [x, y, 0.2, yaw]
    bx, by = into["center"][:2]
    over = [bx, by, 0.2, yaw]
    low = [bx, by, top(into) + 0.035, yaw]
    clear = [bx, by, 0.3, yaw]
    return [
        line(start, above) + line(above, down),
        "close",
        line(down, lifted) + line(lifted, over) + line(over, low),
        "open",
        line(low, clear),
    ]
