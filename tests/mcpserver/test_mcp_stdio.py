"""`trajgen mcp` over stdio, driven by the official MCP client: one server for the module.

One session: calls out of order and hostile arguments in a first episode (each compared
with what the loop's sandbox gives model code for the same call), reset_scene, then a
whole pick and place computed from the printed boxes, the verdict and its ground truth,
the resources, the prompt and the records on disk."""

from __future__ import annotations

import asyncio
import json
import math
from pathlib import Path
from typing import Any

import pytest
from mcp import ClientSession, MCPError
from mcp.client.stdio import stdio_client
from mcp_types import BlobResourceContents, CallToolResult, TextResourceContents

from fakes.mcp_client import pick_and_place, server_params, start_pose
from trajgen.agent.config import EpisodeConfig
from trajgen.agent.observer import SilentObserver
from trajgen.agent.record import load_record
from trajgen.llm import ScriptedLLM
from trajgen.mcpserver.stdio import MAX_MESSAGE_BYTES
from trajgen.wiring import RunOptions, run_episode

DETECT = "object_or_object_part"


def _nested(depth: int) -> Any:
    x: Any = 0.0
    for _ in range(depth):
        x = [x]
    return x


HOSTILE: list[tuple[str, str, dict[str, Any], str]] = [
    ("number as name", "detect_object", {DETECT: 5}, "detect_object(5)"),
    ("empty name", "detect_object", {DETECT: ""}, 'detect_object("")'),
    ("list as name", "detect_object", {DETECT: ["apple"]}, 'detect_object(["apple"])'),
    (
        "text as trajectory",
        "execute_trajectory",
        {"trajectory": "abc"},
        'execute_trajectory("abc")',
    ),
    (
        "dict as trajectory",
        "execute_trajectory",
        {"trajectory": {"a": 1}},
        'execute_trajectory({"a": 1})',
    ),
    (
        "NaN",
        "execute_trajectory",
        {"trajectory": [[math.nan, 0.3, 0.2, 0.0]]},
        "execute_trajectory([[None, 0.3, 0.2, 0.0]])",
    ),
    (
        "inf",
        "execute_trajectory",
        {"trajectory": [[0.0, math.inf, 0.2, 0.0]]},
        "execute_trajectory([[0.0, None, 0.2, 0.0]])",
    ),
    (
        "short pose",
        "execute_trajectory",
        {"trajectory": [[0.0, 0.3]]},
        "execute_trajectory([[0.0, 0.3]])",
    ),
    (
        "outside the workspace",
        "execute_trajectory",
        {"trajectory": [[5.0, 0.3, 0.2, 0.0]]},
        "execute_trajectory([[5.0, 0.3, 0.2, 0.0]])",
    ),
    (
        "huge",
        "execute_trajectory",
        {"trajectory": [[0.0, 0.35, 0.4, 0.0]] * 30_000},
        "execute_trajectory([[0.0, 0.35, 0.4, 0.0]] * 30000)",
    ),
    (
        "deeply nested",
        "execute_trajectory",
        {"trajectory": _nested(40)},
        "x = 0.0\nfor _ in range(40):\n    x = [x]\nexecute_trajectory(x)",
    ),
]
"""(case, tool, MCP arguments, the same call as model code). The official client sends NaN
and inf as JSON null (JSON has neither), so model code passing None is the same call."""
ESCAPE = "\x1b[2J\x1b]0;owned\x07"
OVERSIZED = MAX_MESSAGE_BYTES + 1000
"""chars of a name whose message is over the server's bound."""


def _text(result: CallToolResult) -> str:
    return "".join(getattr(c, "text", "") for c in result.content)


async def _call(s: ClientSession, name: str, args: dict[str, Any] | None = None) -> CallToolResult:
    result = await s.call_tool(name, args or {}, read_timeout_seconds=120)
    assert isinstance(result, CallToolResult)
    return result


async def _drive(out: Path, errlog: Any) -> dict[str, Any]:
    seen: dict[str, Any] = {}
    params = server_params("--out-dir", str(out), "--video", "none")
    async with (
        stdio_client(params, errlog=errlog) as (read, write),
        ClientSession(read, write, read_timeout_seconds=120) as s,
    ):
        await s.initialize()
        seen["tools"] = {t.name: t for t in (await s.list_tools()).tools}
        seen["tasks"] = await _call(s, "list_tasks", {"tag": "pick"})
        seen["prompt before"] = await s.get_prompt("system_prompt")
        seen["early"] = await _call(s, "execute_trajectory", {"trajectory": [[0, 0.3, 0.2, 0]]})
        seen["unknown task"] = await _call(s, "start_task", {"task": "no_such_task"})
        seen["bad seed"] = await _call(
            s, "start_task", {"task": "place_apple_in_bowl", "seed": "abc"}
        )
        seen["no goal"] = await _call(s, "start_task", {})
        seen["started"] = await _call(s, "start_task", {"task": "place_apple_in_bowl"})
        seen["hostile"] = {c: await _call(s, n, a) for c, n, a, _ in HOSTILE}
        seen["escape"] = await _call(s, "detect_object", {DETECT: ESCAPE})
        try:
            await s.call_tool("detect_object", {DETECT: "x" * OVERSIZED}, read_timeout_seconds=60)
            seen["oversized"] = None
        except MCPError as exc:
            seen["oversized"] = exc
        seen["verdict too early"] = await _call(s, "task_failed")
        seen["reset"] = await _call(s, "reset_scene")
        prompt = await s.get_prompt("system_prompt")
        seen["prompt"] = prompt
        start = start_pose(prompt.messages[0].content.text)  # type: ignore[union-attr]
        apple = await _call(s, "detect_object", {DETECT: "apple"})
        bowl = await _call(s, "detect_object", {DETECT: "bowl"})
        seen["apple"], seen["bowl"] = apple, bowl
        seen["image"] = await s.read_resource("trajgen://camera/top.png")
        boxes = [r.structured_content["detections"][0]["box"] for r in (apple, bowl)]
        seen["motion"] = []
        for step in pick_and_place(start, *boxes):
            if isinstance(step, str):
                seen["motion"].append(await _call(s, f"{step}_gripper"))
            else:
                seen["motion"].append(await _call(s, "execute_trajectory", {"trajectory": step}))
        seen["completed"] = await _call(s, "task_completed")
        seen["after completed"] = await _call(s, "open_gripper")
        seen["tracks"] = await s.read_resource("trajgen://episode/tracks")
        seen["verdict"] = await _call(s, "task_completed")
        seen["after verdict"] = await _call(s, "detect_object", {DETECT: "apple"})
        seen["record"] = await s.read_resource("trajgen://episode/record.json")
        seen["unfinished"] = await _call(
            s, "start_task", {"task": "place_apple_in_bowl", "seed": 1}
        )
        await _call(s, "detect_object", {DETECT: "bowl"})
    return seen


@pytest.fixture(scope="module")
def session(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    out = tmp_path_factory.mktemp("mcp")
    with (out / "stderr.txt").open("w+", encoding="utf-8") as errlog:
        seen = asyncio.run(_drive(out / "runs", errlog))
        errlog.seek(0)
        seen["stderr"] = errlog.read()
    seen["records"] = sorted((out / "runs").glob("*.json"))
    return seen


@pytest.fixture(scope="module")
def loop_errors() -> dict[str, str]:
    """The error each hostile call gives model code in the real loop (sandbox worker,
    proxies, handlers), by case; and what open_gripper() after task_completed() gives."""
    replies = [f"```python\n{code}\n```" for _, _, _, code in HOSTILE]
    replies += ["```python\ntask_completed()\nopen_gripper()\n```", "```python\ntask_failed()\n```"]
    n = len(replies)
    config = EpisodeConfig(video="none", max_attempts=1, max_turns=n, max_corrections=n)
    record = run_episode(
        "place_apple_in_bowl", ScriptedLLM(replies), config=config, run=RunOptions(SilentObserver())
    )
    blocks = [t.blocks[0] for t in record.attempts[0].turns]
    errors = {case: b.error or "" for (case, *_), b in zip(HOSTILE, blocks, strict=False)}
    errors["after completed"] = blocks[len(HOSTILE)].error or ""
    return errors


def _last_line(text: str) -> str:
    return text.strip().splitlines()[-1]


def test_the_tools_are_the_prompts_functions_with_typed_schemas(session: dict[str, Any]) -> None:
    tools = session["tools"]
    assert {
        "detect_object",
        "execute_trajectory",
        "open_gripper",
        "close_gripper",
        "task_completed",
        "task_failed",
        "start_task",
        "reset_scene",
        "list_tasks",
    } <= set(tools)
    traj = tools["execute_trajectory"].input_schema["properties"]["trajectory"]
    assert traj["type"] == "array" and traj["items"]["items"] == {"type": "number"}
    assert tools["detect_object"].input_schema["properties"][DETECT]["type"] == "string"
    assert "Move the end effector" in (tools["execute_trajectory"].description or "")
    assert tools["start_task"].input_schema["properties"]["seed"]["type"] == "integer"


def test_calls_out_of_order_and_bad_goals_are_typed_errors(session: dict[str, Any]) -> None:
    early = session["early"]
    assert early.is_error and "call start_task first" in _text(early)
    unknown = session["unknown task"]
    assert (
        unknown.is_error
        and "no_such_task" in _text(unknown)
        and "place_apple_in_bowl" in _text(unknown)
    )
    assert session["bad seed"].is_error and "seed" in _text(session["bad seed"])
    no_goal = session["no goal"]
    assert no_goal.is_error and "needs a task id" in _text(no_goal)
    too_early = session["verdict too early"]
    assert too_early.is_error and "after task_completed()" in _text(too_early)
    after = session["after verdict"]
    assert (
        after.is_error and "reset_scene" in _text(after) and "model_judged_success" in _text(after)
    )


@pytest.mark.parametrize("case", [c for c, *_ in HOSTILE])
def test_hostile_arguments_get_the_loops_error(
    session: dict[str, Any], loop_errors: dict[str, str], case: str
) -> None:
    result = session["hostile"][case]
    assert result.is_error, case
    assert "Traceback" not in _text(result)
    assert _last_line(loop_errors[case]) == _last_line(_text(result))


def test_a_call_after_task_completed_is_refused_as_in_the_loop(
    session: dict[str, Any], loop_errors: dict[str, str]
) -> None:
    result = session["after completed"]
    assert result.is_error
    assert _last_line(loop_errors["after completed"]) == _last_line(_text(result))


def test_a_message_over_the_size_bound_fails_at_once_and_the_server_goes_on(
    session: dict[str, Any],
) -> None:
    refused = session["oversized"]
    assert isinstance(refused, MCPError) and "Invalid request" in str(refused)
    assert (
        f"a message of {OVERSIZED + 60}" in session["stderr"] or "was refused" in session["stderr"]
    )
    assert not session["reset"].is_error  # the next call is served


def test_client_text_never_reaches_stderr_as_control_characters(session: dict[str, Any]) -> None:
    assert "\x1b" not in session["stderr"] and "\x07" not in session["stderr"]
    assert not session["escape"].is_error  # a name like any other: nothing matches it
    assert "Traceback" not in session["stderr"]


def test_a_whole_pick_and_place_succeeds_by_the_ground_truth(session: dict[str, Any]) -> None:
    started = session["started"]
    assert not started.is_error and started.structured_content["task"] == "place_apple_in_bowl"
    assert "apple: position" in _text(session["apple"])
    assert session["bowl"].structured_content["detections"][0]["name"] == "bowl"
    assert not any(r.is_error for r in session["motion"]), [_text(r) for r in session["motion"]]
    judging = _text(session["completed"])
    assert "apple" in judging and "task_failed()" in judging  # the loop's judge message
    verdict = session["verdict"]
    truth = verdict.structured_content["ground_truth"]
    assert not verdict.is_error and truth["success"] is True, truth
    assert "ground truth" in _text(verdict).lower()


def test_the_resources_and_the_prompt(session: dict[str, Any]) -> None:
    (image,) = session["image"].contents
    assert isinstance(image, BlobResourceContents) and image.mime_type == "image/png"
    import base64

    assert base64.b64decode(image.blob)[:8] == b"\x89PNG\r\n\x1a\n"
    (tracks,) = session["tracks"].contents
    assert isinstance(tracks, TextResourceContents) and "apple" in tracks.text
    before = session["prompt before"].messages
    assert len(before) == 1 and "execute_trajectory" in before[0].content.text
    after = [m.content.text for m in session["prompt"].messages]
    assert after[0] == before[0].content.text
    assert "place the apple in the bowl" in after[-1]


def test_every_episode_is_recorded_as_the_loop_records_one(session: dict[str, Any]) -> None:
    records = [load_record(p) for p in session["records"]]
    assert sorted((r.seed, r.end_reason, len(r.attempts[0].turns)) for r in records) == [
        (0, "model_judged_success", 10),
        (0, "stopped", len(HOSTILE) + 2),
        (1, "stopped", 1),  # recorded when the server ended with the client
    ]
    done = next(r for r in records if r.end_reason == "model_judged_success")
    assert done.backend == "client" and not done.counts_as_model
    assert done.llm.startswith("mcp:") and done.success_ground_truth is True
    assert done.success_model is True and done.spec is not None
    assert done.spec.goal.task == "place_apple_in_bowl"
    calls = [t.blocks[0].code.partition("(")[0] for t in done.attempts[0].turns]
    assert calls[:2] == ["detect_object", "detect_object"] and calls[-1] == "task_completed"
    assert done.attempts[0].judgement is not None and done.attempts[0].tracks
    (served,) = session["record"].contents
    assert json.loads(served.text)["end_reason"] == "model_judged_success"
