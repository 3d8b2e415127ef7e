"""Realistic model code through the real worker: helpers across blocks, numpy
and math, hundreds of poses through the execute_trajectory proxy, printed
detections in order, errors pointing at the model's lines."""

from __future__ import annotations

import time
from typing import Any

import pytest

from trajgen.sandbox import Reply, Sandbox, SandboxLimits

HELPERS = '''
import math
import numpy as np

def circle(center, radius, n, z=0.1):
    """n poses on a circle around center, gripper yaw following the tangent."""
    poses = []
    for i in range(n):
        a = 2 * math.pi * i / (n - 1)
        x = center[0] + radius * math.cos(a)
        y = center[1] + radius * math.sin(a)
        poses.append([x, y, z, 0.0])
    return poses

def line(start, end, n):
    s, e = np.asarray(start, dtype=float), np.asarray(end, dtype=float)
    t = np.linspace(0.0, 1.0, n)[:, None]
    return s + t * (e - s)
'''


def test_helpers_defined_in_one_block_are_used_in_the_next(sandbox: Sandbox, robot: Any) -> None:
    first = sandbox.run(HELPERS)
    assert first.ok, first.error
    second = sandbox.run(
        "detect_object('can')\n"
        "poses = circle([0.0, 0.5], 0.1, 500)\n"
        "print(len(poses), 'poses')\n"
        "execute_trajectory(poses)\n"
    )
    assert second.ok, second.error
    assert second.output.splitlines() == [
        "can: center [0.100, 0.500, 0.030] m, size [0.060, 0.060, 0.060] m",
        "500 poses",
    ]
    (received,) = robot.trajectories
    assert len(received) == 500
    assert all(isinstance(v, float) for pose in received for v in pose)
    assert received[0] == pytest.approx([0.1, 0.5, 0.1, 0.0])
    assert [c.name for c in second.calls] == ["detect_object", "execute_trajectory"]
    assert second.calls[1].args[0] == received


def test_numpy_arrays_arrive_as_lists_of_floats(sandbox: Sandbox, robot: Any) -> None:
    sandbox.run(HELPERS)
    result = sandbox.run(
        "p = line([0.0, 0.4, 0.2, 0.0], [0.2, 0.6, 0.05, math.pi / 2], 100)\n"
        "execute_trajectory(p)\n"
        "print(p.shape, np.round(np.linalg.norm(p[-1, :3] - p[0, :3]), 3))\n"
    )
    assert result.ok, result.error
    assert result.output == "(100, 4) 0.32\n"
    (received,) = robot.trajectories
    assert type(received) is list and type(received[0]) is list
    assert received[-1] == pytest.approx([0.2, 0.6, 0.05, 1.5707963267948966])


def test_prints_and_handler_text_keep_their_order(sandbox: Sandbox) -> None:
    result = sandbox.run(
        "print('before')\ndetect_object('cup')\nprint('between')\n"
        "done = task_completed()\nprint('after', done)\n"
    )
    assert result.ok, result.error
    assert result.output.splitlines() == [
        "before",
        "cup: center [0.100, 0.500, 0.030] m, size [0.060, 0.060, 0.060] m",
        "between",
        "task_completed: checking the object tracks",
        "after True",
    ]


def test_trajectory_error_reaches_the_model_as_a_catchable_value_error(
    sandbox: Sandbox, robot: Any
) -> None:
    result = sandbox.run(
        "try:\n"
        "    execute_trajectory([[0.0, 0.5, 0.1, 0.0], [0.5, 0.5, 0.1, 0.0]])\n"
        "except ValueError as e:\n"
        "    print('robot refused:', e)\n"
    )
    assert result.ok, result.error
    assert "robot refused: pose 1 is 0.500 m from pose 0" in result.output
    assert result.calls[0].error is not None and result.calls[0].error.startswith(
        "TrajectoryError: pose 1"
    )
    assert robot.trajectories == []


def test_traceback_points_at_the_models_lines_across_blocks(sandbox: Sandbox) -> None:
    assert sandbox.run("def lift(h):\n    execute_trajectory([[0.0, 0.5, h, 0.0]])\n").ok
    result = sandbox.run("x = 1\nlift(-0.05)\n")
    assert result.error_type == "TrajectoryError"
    assert result.error is not None
    lines = result.error.splitlines()
    assert lines[0] == "Traceback (most recent call last):"
    assert '  File "<block 2>", line 2, in <module>' in lines
    assert '  File "<block 1>", line 2, in lift' in lines
    assert "    execute_trajectory([[0.0, 0.5, h, 0.0]])" in lines
    assert lines[-1].startswith("TrajectoryError: pose 0 has z = -0.050 m, below the table")
    assert ".py" not in result.error


def test_gripper_and_keyword_arguments(sandbox: Sandbox, robot: Any) -> None:
    code = (
        "from math import *\n"
        "import random, itertools, functools, collections\n"
        "random.seed(3)\n"
        "class Waypoint:\n"
        "    def __init__(self, x, y, z):\n"
        "        self._xyz = (x, y, z)\n"
        "    def pose(self, yaw=0.0):\n"
        "        return [*self._xyz, yaw]\n"
        "wps = [Waypoint(0.0, 0.5, z) for z in (0.20, 0.15, 0.10)]\n"
        "open_gripper()\n"
        "execute_trajectory(poses=[w.pose(yaw=radians(30)) for w in wps])\n"
        "close_gripper()\n"
        "print(functools.reduce(lambda a, b: a + b, itertools.repeat(1, 3)))\n"
    )
    result = sandbox.run(code)
    assert result.ok, result.error
    assert robot.gripper == ["open", "close"]
    assert robot.trajectories[0][2] == pytest.approx([0.0, 0.5, 0.1, 0.5235987755982988])
    assert result.calls[1].kwargs.keys() == {"poses"}
    assert result.output == "3\n"


def test_timeout_restarts_the_worker_and_the_episode_continues(sandbox: Sandbox) -> None:
    assert sandbox.run("helper = lambda: 1").ok
    stuck = sandbox.run("print('working')\ndetect_object('can')\nwhile True:\n    pass\n")
    assert stuck.restarted and stuck.error_type == "TimeoutError"
    assert "every variable, function and import from earlier blocks is gone" in (stuck.error or "")
    assert stuck.output.startswith("working\ncan: center")  # output up to the last call
    lost = sandbox.run("helper()")
    assert lost.error_type == "NameError"
    assert sandbox.run("import numpy as np\nprint(np.arange(3).sum())").output == "3\n"


def test_time_inside_handlers_is_not_counted_against_the_block() -> None:
    def slow_execute(poses: list[list[float]]) -> str:
        time.sleep(0.6)
        return f"executed {len(poses)}"

    limits = SandboxLimits(timeout_s=0.5)
    with Sandbox({"execute_trajectory": slow_execute}, limits) as sb:
        result = sb.run(
            "for i in range(2):\n    print(execute_trajectory([[0.0, 0.5, 0.1, 0.0]] * 10))"
        )
    assert result.ok, result.error
    assert result.output == "executed 10\nexecuted 10\n"
    assert result.duration_s > 1.2 > limits.timeout_s


def test_output_is_bounded_with_a_note(sandbox: Sandbox) -> None:
    result = sandbox.run("for i in range(3000):\n    print('line', i)\n")
    assert result.truncated
    body, note = result.output[:4000], result.output[4000:]
    assert body.startswith("line 0\nline 1\n")
    assert "[output truncated:" in note and "at most 4000 are shown per block" in note


def test_handler_results_and_reply_values_come_back_as_plain_data() -> None:
    import numpy as np

    api = {
        "get_boxes": lambda: {"can": np.array([0.1, 0.5, 0.03]), "n": np.int64(1)},
        "shout": lambda text: Reply(value=len(text), text=text.upper()),
    }
    with Sandbox(api) as sb:
        result = sb.run("b = get_boxes()\nprint(b)\nprint(shout('hi'))\n")
    assert result.ok, result.error
    assert result.output == "{'can': [0.1, 0.5, 0.03], 'n': 1}\nHI\n2\n"


def test_api_names_are_validated() -> None:
    with pytest.raises(ValueError, match="API name '_secret'"):
        Sandbox({"_secret": print})
    with pytest.raises(ValueError, match="API name 'eval'"):
        Sandbox({"eval": print})
    with pytest.raises(TypeError, match="not callable"):
        Sandbox({"move_to": 3})  # type: ignore[dict-item]


def test_a_baseline_can_pass_other_primitives(robot: Any) -> None:
    moved: list[Any] = []
    api = {"move_to": lambda xyz, yaw=0.0: moved.append((xyz, yaw)), "pick": lambda n: n == "can"}
    with Sandbox(api) as sb:
        result = sb.run("move_to([0.1, 0.5, 0.2], yaw=0.3)\nprint(pick('can'), pick('cup'))")
    assert result.ok, result.error
    assert moved == [([0.1, 0.5, 0.2], 0.3)]
    assert result.output == "True False\n"


def test_numpy_surface_used_by_typical_model_code(sandbox: Sandbox) -> None:
    code = (
        "import numpy as np\nfrom numpy import linalg as LA\n"
        "rng = np.random.default_rng(0)\n"
        "a = np.linspace(0, 1, 5)\n"
        "m = np.column_stack([np.cos(a), np.sin(a), np.full_like(a, 0.1), np.zeros(5)])\n"
        "print(m.round(2)[:2])\n"
        "print(np.float64(1.23456), f'{LA.norm(m[0, :2]):.3f}', np.allclose(m, m))\n"
        "with np.errstate(divide='ignore'):\n    r = np.ones(2) / 0\n"
        "print(r, np.isfinite(r).all(), int(np.argmax(a)), rng.uniform(size=2).shape)\n"
        "print(np.polyfit(a, 2 * a + 1, 1).round(3), np.interp(0.5, a, a), np.unique([2, 1, 2]))\n"
        "print(np.degrees(np.arctan2(1.0, 1.0)), np.cross([1, 0, 0], [0, 1, 0]))\n"
    )
    result = sandbox.run(code)
    assert result.ok, result.error
    assert result.output.splitlines() == [
        "[[1.   0.   0.1  0.  ]",
        " [0.97 0.25 0.1  0.  ]]",
        "1.23456 1.000 True",
        "[inf inf] False 4 (2,)",
        "[2. 1.] 0.5 [1 2]",
        "45.0 [0 0 1]",
    ]


def test_np_math_and_pi_are_in_scope_without_an_import(sandbox: Sandbox, robot: Any) -> None:
    result = sandbox.run(
        "t = np.linspace(0.0, 1.0, 5)\n"
        "poses = [[0.1 * math.sin(pi * s), 0.5, 0.1, 0.0] for s in t]\n"
        "execute_trajectory(poses)\n"
        "print(round(math.sin(pi / 2), 3), np.pi == pi, len(poses))\n"
    )
    assert result.ok, result.error
    assert result.output == "1.0 True 5\n"
    assert robot.trajectories[0][2] == pytest.approx([0.1, 0.5, 0.1, 0.0])
    imported = sandbox.run("import numpy as np\nimport math\nfrom math import pi\nprint(pi)")
    assert imported.output == "3.141592653589793\n"


def test_exceptions_read_like_python(sandbox: Sandbox) -> None:
    result = sandbox.run(
        "try:\n    execute_trajectory([[0.0, 0.5, -1.0, 0.0]])\n"
        "except ValueError as e:\n    print(type(e).__name__)\n"
        "try:\n    raise FileNotFoundError('no file')\nexcept OSError as e:\n"
        "    print(type(e).__name__, isinstance(e, OSError), type(e) is FileNotFoundError)\n"
        "print(isinstance(np.zeros(2), np.ndarray), type(np.zeros(2)) is np.ndarray)\n"
        "print(type(int).__name__, isinstance(int, type))\n"
    )
    assert result.ok, result.error
    assert result.output.splitlines() == [
        "TrajectoryError",
        "FileNotFoundError True True",
        "True True",
        "type True",
    ]
