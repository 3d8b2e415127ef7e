"""The MCP server: the robot's API as tools, its camera and track table as resources, the
main prompt as a prompt.

Tools: the functions the prompt variant documents (detect_object, execute_trajectory,
open_gripper, close_gripper, task_completed; their names, parameters and descriptions
read from the prompt's tools, trajgen.prompts.api_tools), task_failed (the verdict
after task_completed), and reset_scene, list_tasks, start_task. A call's result is the
text model code would have seen printed (or the error it would have raised: an isError
result), with structured content where it helps. Every call runs on one thread that owns
the episode (the simulator and its renderer are used from one thread, calls in order).
"""

from __future__ import annotations

import asyncio
import inspect
import logging
from collections.abc import Awaitable, Callable
from concurrent.futures import ThreadPoolExecutor
from typing import Annotated, Any, TypeVar

from mcp.server.mcpserver import Context, MCPServer
from mcp.server.mcpserver.prompts.base import Message, UserMessage
from mcp_types import CallToolResult, TextContent, ToolAnnotations
from pydantic import Field, WithJsonSchema

from trajgen import __version__
from trajgen.agent.spec import EpisodeSpec
from trajgen.errors import TrajgenError
from trajgen.mcpserver.episode import VERDICTS, McpClient, McpEpisode, OutOfOrderError
from trajgen.mcpserver.session import McpSession
from trajgen.prompts import DETECT_OBJECT, JUDGE_FAILED, RobotApi, Tool, api_tools
from trajgen.tasks import TASKS
from trajgen.text import shown
from trajgen.trajectory import DEFAULT_LIMITS
from trajgen.wiring.preview import first_messages

__all__ = ["build_server"]

_T = TypeVar("_T")
log = logging.getLogger("trajgen.mcp")

TOP_IMAGE_URI = "trajgen://camera/top.png"
TRACKS_URI = "trajgen://episode/tracks"
RECORD_URI = "trajgen://episode/record.json"
MAX_TEXT = 10_000
"""chars of a task id, instruction or scene text start_task takes."""
_NOTHING_STARTED = "no task is started: call start_task first (list_tasks names the tasks)"

_KIND = {"trajectory": "trajectory"}
"""The schema of a tool's parameter by its name (every other parameter is a name: text)."""
_Text = Annotated[str | None, Field(default=None, max_length=MAX_TEXT)]


def _any(schema: dict[str, Any]) -> Any:
    """An argument the schema documents but the handler checks (as it checks model code's
    arguments, with the same messages): any JSON value passes the SDK's validation."""
    return Annotated[Any, WithJsonSchema(schema)]


def _schemas(width: int) -> dict[str, Any]:
    pose = {"type": "array", "items": {"type": "number"}, "minItems": width, "maxItems": width}
    return {
        "str": _any({"type": "string", "minLength": 1, "maxLength": MAX_TEXT}),
        "trajectory": _any(
            {"type": "array", "items": pose, "minItems": 1, "maxItems": DEFAULT_LIMITS.max_poses}
        ),
    }


def _result(text: str, is_error: bool = False, **structured: Any) -> CallToolResult:
    return CallToolResult(
        content=[TextContent(type="text", text=text)],
        structured_content=structured or None,
        is_error=is_error,
    )


class _Server:
    """The tools' side of the server: one McpSession, used from one thread."""

    def __init__(self, session: McpSession) -> None:
        self.session = session
        self.pool = ThreadPoolExecutor(1, thread_name_prefix="trajgen-episode")

    async def on_thread(self, fn: Callable[..., _T], *args: Any) -> _T:
        return await asyncio.wrap_future(self.pool.submit(fn, *args))

    async def guarded(
        self, what: str, fn: Callable[[], Awaitable[CallToolResult]]
    ) -> CallToolResult:
        """fn's result; a refusal or bad input as an isError result naming what is valid;
        anything else as an internal error (its type only: never a traceback)."""
        try:
            return await fn()
        except (TrajgenError, ValueError) as exc:
            text = exc.args[0] if isinstance(exc, KeyError) and exc.args else str(exc)
            return _result(str(text), is_error=True)
        except Exception as exc:
            log.error("%s failed: %s: %s", what, type(exc).__name__, shown(str(exc))[:500])
            return _result(
                f"internal error of the server in {what}: {type(exc).__name__} (the server "
                "goes on; the episode may need reset_scene)",
                is_error=True,
            )

    # --- the API functions ------------------------------------------------------------
    async def api_call(self, name: str, args: list[Any]) -> CallToolResult:
        async def run() -> CallToolResult:
            return await self.on_thread(self._api_call, name, args)

        return await self.guarded(name, run)

    def _api_call(self, name: str, args: list[Any]) -> CallToolResult:
        episode = self.session.current
        if episode is None:
            raise OutOfOrderError(f"{name}() was refused: {_NOTHING_STARTED}")
        before = len(episode.env.detections())
        phase = episode.phase
        block = episode.call(name, args)
        text = episode.turns[-1].feedback or ""
        data: dict[str, Any] = {"printed": block.output, "error": block.error}
        if name == DETECT_OBJECT.name:
            found = episode.env.detections()[before:]
            data["detections"] = [d.model_dump(mode="json") for d in found]
        data["phase"] = episode.phase
        if phase == "judging" and name in VERDICTS and episode.record is not None:
            record = episode.record
            truth = record.attempts[-1].ground_truth
            data["ground_truth"] = None if truth is None else truth.model_dump(mode="json")
            data["record"] = None if episode.record_path is None else str(episode.record_path)
            text = _verdict_text(
                record.end_reason, truth.success if truth else None, truth.reason if truth else None
            )
        return _result(text or "(nothing printed)", is_error=block.error is not None, **data)

    # --- the session's own tools ------------------------------------------------------
    async def start_task(
        self,
        ctx: Context,
        task: str | None,
        instruction: str | None,
        scene: str | None,
        scene_from: str | None,
        trial: int,
        seed: int,
    ) -> CallToolResult:
        goal = {
            "task": task,
            "instruction": instruction,
            "scene": scene,
            "scene_from": scene_from,
            "trial": trial,
            "seed": seed,
        }

        async def run() -> CallToolResult:
            client = _client_name(ctx)
            episode = await self.on_thread(self.session.start, goal, McpClient(client))
            return _started(episode, "started")

        return await self.guarded("start_task", run)

    async def reset_scene(self, ctx: Context) -> CallToolResult:
        async def run() -> CallToolResult:
            episode = await self.on_thread(self.session.reset, McpClient(_client_name(ctx)))
            return _started(episode, "reset: a new episode of")

        return await self.guarded("reset_scene", run)

    async def list_tasks(self, tag: str | None) -> CallToolResult:
        rows = [
            {
                "id": t.id,
                "instruction": t.instruction,
                "tags": list(t.tags),
                "success_check": t.check is not None,
            }
            for t in TASKS.values()
            if tag is None or tag in t.tags
        ]
        if not rows:
            tags = sorted({g for t in TASKS.values() for g in t.tags})
            return _result(f"no task has the tag {tag!r}; tags: {', '.join(tags)}", is_error=True)
        text = "\n".join(f"{r['id']}: {r['instruction']}" for r in rows)
        return _result(text, tasks=rows)

    # --- resources and the prompt -----------------------------------------------------
    async def top_image(self) -> bytes:
        return await self.on_thread(self._episode_do, McpEpisode.top_png)

    async def tracks(self) -> str:
        return await self.on_thread(self._episode_do, McpEpisode.track_table)

    async def record(self) -> str:
        return await self.on_thread(self._episode_do, McpEpisode.record_json)

    def _episode_do(self, fn: Callable[[McpEpisode], _T]) -> _T:
        episode = self.session.current
        if episode is None:
            raise OutOfOrderError(_NOTHING_STARTED)
        return fn(episode)

    async def system_prompt(self) -> list[Message]:
        return await self.on_thread(self._system_prompt)

    def _system_prompt(self) -> list[Message]:
        episode = self.session.current
        if episode is None:
            config = self.session.base.config
            first = first_messages(
                config.prompt_variant, robot=config.robot, loop=config.loop, track=config.track
            )
            return [UserMessage(first.system)]
        return [UserMessage(m.content) for m in episode.system_messages()]

    def close(self) -> None:
        self.pool.submit(self.session.close).result()
        self.pool.shutdown()


def _client_name(ctx: Context) -> str:
    """The client's name and version as it introduced itself (escaped, at most 100 chars)."""
    try:
        params = ctx.session.client_params
        info = params.client_info if params is not None else None
    except (AttributeError, ValueError):
        info = None
    if info is None:
        return "unknown-client"
    return shown(f"{info.name}-{info.version}" if info.version else info.name)[:100]


def _started(episode: McpEpisode, how: str) -> CallToolResult:
    spec = episode.parts.spec
    names = [o.name for o in episode.scene.objects]
    text = (
        f"{how} {episode.parts.task.id} (trial {spec.goal.trial}, seed {spec.goal.seed}): "
        f"{episode.instruction}\nThe system prompt is the prompt 'system_prompt'; the top-down "
        f"camera image is {TOP_IMAGE_URI}, the track table {TRACKS_URI}."
    )
    return _result(
        text,
        task=episode.parts.task.id,
        instruction=episode.instruction,
        trial=spec.goal.trial,
        seed=spec.goal.seed,
        objects=len(names),
        success_check=episode.parts.task.check is not None,
    )


def _verdict_text(end: str, success: bool | None, reason: str | None) -> str:
    truth = "no success check" if success is None else ("success" if success else "failure")
    why = f" ({reason})" if reason else ""
    return f"verdict recorded: {end}. Ground truth (the benchmark's check): {truth}{why}"


def _api_tool(server: _Server, api: Tool[RobotApi], width: int) -> Callable[..., Any]:
    """An async tool of the API function api: its parameters, typed by the JSON schema of
    what the prompt describes, every value checked by the handler."""
    names = [p.name for p in api.params]
    schemas = _schemas(width)
    params = [
        inspect.Parameter(
            n, inspect.Parameter.KEYWORD_ONLY, annotation=schemas[_KIND.get(n, "str")]
        )
        for n in names
    ]

    async def tool(**values: Any) -> CallToolResult:
        return await server.api_call(api.name, [values[n] for n in names])

    tool.__signature__ = inspect.Signature(params, return_annotation=CallToolResult)  # type: ignore[attr-defined]
    tool.__annotations__ = {p.name: p.annotation for p in params} | {"return": CallToolResult}
    tool.__name__ = api.name
    return tool


def build_server(base: EpisodeSpec | None, fields: dict[str, Any]) -> tuple[MCPServer, _Server]:
    """The MCP server of a session whose episodes are spec fields (the command line's)
    with each start_task's goal; base: the spec of a goal given on the command line (its
    episode starts at once), else None."""
    session = McpSession(fields)
    state = _Server(session)
    if base is not None:
        state.pool.submit(session.start_spec, base, McpClient("unknown-client")).result()
    variant = session.base.config.variant()
    width = 5 if variant.with_gripper_value else 4
    mcp = MCPServer(
        "trajgen",
        version=__version__,
        log_level=None,
        instructions="A simulated robot arm with a camera above the table: start_task, then "
        "the API functions of the prompt 'system_prompt'. Every episode is recorded.",
    )
    for api in api_tools(variant):
        mcp.add_tool(
            _api_tool(state, api, width), name=api.name, description=inspect.cleandoc(api.doc)
        )

    async def task_failed() -> CallToolResult:
        """The verdict after task_completed(): the task failed. (task_completed() called
        again after the track table is the verdict that it succeeded.)"""
        return await state.api_call(JUDGE_FAILED.name, [])

    async def start_task(
        ctx: Context,
        task: _Text = None,
        instruction: _Text = None,
        scene: _Text = None,
        scene_from: _Text = None,
        trial: Annotated[int, Field(ge=0, le=1_000_000)] = 0,
        seed: Annotated[int, Field(ge=-(2**62), le=2**62)] = 0,
    ) -> CallToolResult:
        """Start an episode: a task id (list_tasks), or an instruction with a scene text
        ("red apple, bowl") or another task's scene (scene_from). trial and seed pick the
        scene. An unfinished episode is ended (as stopped) and recorded first."""
        return await state.start_task(ctx, task, instruction, scene, scene_from, trial, seed)

    async def reset_scene(ctx: Context) -> CallToolResult:
        """Start the current task again on its scene as first built (a new episode; an
        unfinished one is ended as stopped and recorded first)."""
        return await state.reset_scene(ctx)

    async def list_tasks(
        tag: Annotated[str | None, Field(max_length=100)] = None,
    ) -> CallToolResult:
        """The registered tasks: id and instruction (and tags, whether it has a success
        check); tag: only those with this tag."""
        return await state.list_tasks(tag)

    for fn in (task_failed, start_task, reset_scene, list_tasks):
        mcp.add_tool(fn, annotations=ToolAnnotations(read_only_hint=fn is list_tasks))
    mcp.resource(
        TOP_IMAGE_URI,
        name="top_image",
        mime_type="image/png",
        description="The top-down camera's image of the scene now (640x480).",
    )(state.top_image)
    mcp.resource(
        TRACKS_URI,
        name="tracks",
        mime_type="text/plain",
        description="The track table of the episode so far, as the success detection prints it.",
    )(state.tracks)
    mcp.resource(
        RECORD_URI,
        name="record",
        mime_type="application/json",
        description="The episode record so far (as the loop writes it).",
    )(state.record)
    mcp.prompt(
        "system_prompt",
        description="The task-agnostic main prompt the loop sends "
        "(with the task, once one is started).",
    )(state.system_prompt)
    return mcp, state
