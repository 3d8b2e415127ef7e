"""One episode driven by an MCP client's tool calls, recorded as the loop records one.

The episode is the spec's (assembled once, trajgen.wiring.assemble): its scene, world,
robot, prompt variant and handlers are the loop's. The client's calls stand for the
model's code: each call is one turn of the record (the call as its reply, what it printed
or raised as the feedback). One attempt per episode, as the loop's: acting until
task_completed(), then the success detection (the loop's judge message with the track
table) answered by task_completed() or task_failed(); the ground truth is computed then
and the record is written. reset_scene or start_task end an unfinished episode as
"stopped" (its record is written too).
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any, Literal

from trajgen.agent.loop import EpisodeOutcome
from trajgen.agent.modes import loop_mode
from trajgen.agent.record import (
    AttemptRecord,
    BlockRecord,
    EndReason,
    EpisodeRecord,
    MessageRecord,
    ModelJudgement,
    TokenCount,
    TurnRecord,
)
from trajgen.agent.spec import EpisodeSpec
from trajgen.errors import UsageError
from trajgen.llm import BackendKind, Completion, GenerationParams, Message
from trajgen.llm.images import ImageSupport, encode_png
from trajgen.mcpserver.calls import call_text, run_call
from trajgen.prompts import JUDGE_COMPLETED, JUDGE_FAILED, TASK_COMPLETED
from trajgen.sandbox import CallBudget, SandboxLimits
from trajgen.tasks import episode_rng
from trajgen.wiring.assemble import EpisodeParts, assemble
from trajgen.wiring.episode import (
    episode_record,
    new_run_id,
    record_name,
    sim_environment,
    verdict_lines,
)
from trajgen.wiring.robots import robot_facts

__all__ = ["McpClient", "McpEpisode", "OutOfOrderError", "Phase", "start_episode"]

Phase = Literal["acting", "judging", "ended"]
"""acting: the API calls run; judging: task_completed() was called and the verdict is
due; ended: the verdict was given (or the episode was stopped), the record written."""

VERDICTS: dict[str, Literal["completed", "failed"]] = {
    JUDGE_COMPLETED.name: "completed",
    JUDGE_FAILED.name: "failed",
}
_END: dict[str, EndReason] = {
    "completed": "model_judged_success",
    "failed": "model_judged_failure",
}
TOP_IMAGE_SIZE = (640, 480)
"""px of the top-down image resource (the image detect_object measures in)."""


class OutOfOrderError(UsageError):
    """A tool called when the episode cannot take it (no task started, the episode over,
    a verdict before task_completed()); the message says what would be valid."""


class McpClient:
    """Who answers an MCP episode, as the LLM interface names it: the client whose tool
    calls are the episode's turns (kind "client": an agent, a script or a person; never
    counted as a language model's result). It is never asked anything by the server."""

    kind: BackendKind = "client"
    image_support = ImageSupport("yes")
    provider = "mcp"

    def __init__(self, client: str) -> None:
        self.model = client

    @property
    def name(self) -> str:
        return f"mcp:{self.model} (an MCP client's tool calls, not known to be a language model)"

    def complete(self, messages: Sequence[Message], *, params: GenerationParams) -> Completion:
        raise RuntimeError("an MCP client answers through its tool calls; the server asks nothing")


class McpEpisode:
    """The world of one assembled spec and what the client's calls did in it."""

    def __init__(self, parts: EpisodeParts, client: McpClient, run_id: str | None = None) -> None:
        t0 = time.perf_counter()
        self.parts, self.client = parts, client
        spec, task, config = parts.spec, parts.task, parts.spec.config
        self.out_dir: Path | None = spec.output.out_dir if spec.output.keep_files else None
        trial, seed = spec.goal.trial, spec.goal.seed
        self.scene = task.build_scene(episode_rng(task.id, trial, seed))
        self.ident = record_name(task.id, trial, seed, config.robot, run_id or new_run_id())
        video = self.out_dir / f"{self.ident}.mp4" if self.out_dir is not None else None
        self.env = sim_environment(
            task,
            self.scene,
            config,
            segmenter=parts.segmenter,
            video_path=video,
            defer_video=config.video == "failures",
        )
        self.prompts = parts.method.prompts(parts.variant, robot_facts(self.env.robot))
        self.api: Mapping[str, Callable[..., Any]] = parts.method.api(self.env, parts.variant)
        self.mode = loop_mode(config)
        self.env.begin_attempt(0)
        self.messages = self.mode.opening(self.prompts, task.instruction, None, ())
        self.turns: list[TurnRecord] = []
        self.phase: Phase = "acting"
        self.detection_prompt: str | None = None
        self.tracks: str | None = None
        self.judgement: ModelJudgement | None = None
        self.record: EpisodeRecord | None = None
        self._limits = SandboxLimits()
        self._t0 = t0
        self._build_s = time.perf_counter() - t0

    @property
    def instruction(self) -> str:
        return self.parts.task.instruction

    def system_messages(self) -> list[MessageRecord]:
        """The attempt's first messages as the loop mode opens it (system prompt, task)."""
        return self.mode.opening(self.prompts, self.instruction, None, ())

    # --- the API --------------------------------------------------------------------
    def call(self, name: str, args: list[Any]) -> BlockRecord:
        """The API function name called with args: run as from model code (acting), the
        verdict (judging: task_completed or task_failed), refused when the episode is
        over. The call is a turn of the record."""
        if self.phase == "ended":
            raise OutOfOrderError(
                f"{name}() was refused: this episode has ended ({self._ended_how()}); "
                "reset_scene starts it again, start_task starts another"
            )
        verdict = self.phase == "judging" and name in VERDICTS
        if name == JUDGE_FAILED.name and self.phase == "acting":
            block = self._refused(
                name,
                args,
                "NameError: name 'task_failed' is not defined: it is the verdict's "
                "function, called after task_completed() has shown the track table\n",
            )
        elif verdict:
            block = self._refused(name, args, None)
        else:
            budget = CallBudget(id(self), len(self.turns) + 1)
            block = run_call(self.api, name, args, budget=budget, limits=self._limits)
        shown = self._shown(block)
        if name == TASK_COMPLETED.name and self.phase == "acting" and block.error is None:
            shown = self._to_judging()
        self._turn(block, shown)
        if verdict:
            self._finish(_END[VERDICTS[name]])
        return block

    def _refused(self, name: str, args: list[Any], error: str | None) -> BlockRecord:
        """A call answered here without a handler (a verdict, or a refusal: error)."""
        kind = None if error is None else error.partition(":")[0]
        return BlockRecord(
            kind="action",
            code=call_text(name, args),
            output="",
            error=error,
            calls=[],
            duration_s=0.0,
            error_type=kind,
        )

    @staticmethod
    def _shown(block: BlockRecord) -> str:
        """What the call printed, then what it raised: the text model code would see."""
        return block.output + (block.error or "")

    def _turn(self, block: BlockRecord, shown: str) -> None:
        self.messages.append(MessageRecord(role="assistant", content=block.code))
        self.messages.append(MessageRecord(role="user", content=shown))
        self.turns.append(
            TurnRecord(
                index=len(self.turns),
                reply=block.code,
                tokens=TokenCount(),
                llm_latency_s=0.0,
                from_cache=False,
                blocks=[block],
                feedback=shown,
            )
        )

    def _to_judging(self) -> str:
        """task_completed() in the acting phase: the track table and the loop's success
        detection message, which the verdict answers."""
        self.tracks = self.env.tracks()
        messages = self.mode.detection(self.prompts, self.instruction, self.tracks)
        self.detection_prompt = "\n\n".join(m.content for m in messages)
        self.phase = "judging"
        return self.detection_prompt

    # --- the end --------------------------------------------------------------------
    def _ended_how(self) -> str:
        record = self.record
        return "stopped" if record is None else record.end_reason

    def stop(self) -> EpisodeRecord | None:
        """End an unfinished episode as "stopped" (its record written); None when it had
        already ended."""
        if self.phase == "ended":
            return None
        return self._finish("stopped")

    def _finish(self, end: EndReason) -> EpisodeRecord:
        env = self.env
        env.take_completed()
        if self.judgement is None and end in ("model_judged_success", "model_judged_failure"):
            said = "task_completed()" if end == "model_judged_success" else "task_failed()"
            self.judgement = ModelJudgement(
                prompt=self.detection_prompt or "",
                reply=said,
                verdict="completed" if end == "model_judged_success" else "failed",
                tokens=TokenCount(),
            )
        truth = env.ground_truth()
        tracks = (
            self.tracks if self.tracks is not None else (env.tracks() if env.detected() else None)
        )
        attempt = AttemptRecord(
            index=0,
            messages=self.messages,
            turns=self.turns,
            detected=env.detected(),
            tracks=tracks,
            judgement=self.judgement,
            ground_truth=truth,
            summary=None,
            end_reason=end,
            sim_time_s=env.sim_time(),
            detections=env.detections(),
        )
        config = self.parts.spec.config
        env.show_verdicts(verdict_lines(attempt))
        succeeded = truth is not None and truth.success
        try:
            video = env.finish_video(keep=not (config.video == "failures" and succeeded))
        finally:
            env.close()
        outcome = EpisodeOutcome(
            attempts=[attempt],
            end_reason=end,
            tokens=TokenCount(),
            turns=len(self.turns),
            llm_s=0.0,
        )
        spec, task = self.parts.spec, self.parts.task
        record = episode_record(
            task,
            task.instruction,
            self.client,
            outcome,
            spec,
            video=video,
            wall_s=time.perf_counter() - self._t0,
            build_s=self._build_s,
        )
        if self.out_dir is not None:
            record.save(self.out_dir / f"{self.ident}.json")
        self.record, self.phase = record, "ended"
        return record

    @property
    def record_path(self) -> Path | None:
        """Where the record was written (None: not yet, or files are not kept)."""
        if self.record is None or self.out_dir is None:
            return None
        return self.out_dir / f"{self.ident}.json"

    # --- what the resources show ----------------------------------------------------
    def top_png(self) -> bytes:
        """The top-down camera's image of the scene now, PNG (TOP_IMAGE_SIZE)."""
        if self.phase == "ended":
            raise OutOfOrderError("this episode has ended: reset_scene or start_task first")
        w, h = TOP_IMAGE_SIZE
        frame = self.env.world.render("top", width=w, height=h, depth=False, segmentation=False)
        assert frame.rgb is not None
        return encode_png(frame.rgb, "top-down camera").png

    def record_json(self) -> str:
        """The episode's record once it has ended; before, its turns so far (JSON)."""
        if self.record is not None:
            return self.record.to_json()
        turns = [t.model_dump(mode="json") for t in self.turns]
        return json.dumps({"phase": self.phase, "turns": turns}, indent=2)

    def track_table(self) -> str:
        """The track table of the attempt so far, as the success detection prints it."""
        if self.phase == "ended":
            return self.tracks or "the episode has ended and no object was detected"
        return self.env.tracks()


def start_episode(spec: EpisodeSpec, client: McpClient) -> McpEpisode:
    """The episode of spec, assembled once (its errors name what would be valid)."""
    return McpEpisode(assemble(spec, llm=client), client)
