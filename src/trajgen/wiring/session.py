"""Several commands in one scene: each starts where the last one left the world.

A SessionRunner builds one world (a task's scene or a scene text) and runs each typed
command as an episode of the same loop as `trajgen run` (detect, plan, execute,
judge, re-plan), without resetting between commands. A re-plan resets the world
to the state the command began in, not to the scene's first state (with
between_attempts "arm-home" it sends the arm home and leaves the objects as they are).

By default the commands form one conversation, as in the paper's own program: a
command goes to the model as the next user message after the previous command's
messages, stating the arm's current pose and how the previous command ended;
the model code's namespace persists too. fresh_context starts every command
from the main prompt instead (and a fresh namespace).

The conversation is kept within max_context_tokens (estimated as characters / 4,
the common rule of thumb for English and code): when the whole history would
exceed it, the oldest commands' turns are replaced by a two-message digest (the
command, and what ran and how it ended) until it fits; the system prompt and the
newest command are always kept whole.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict

from trajgen.agent.config import EpisodeConfig
from trajgen.agent.loop import (
    EpisodeAbortedError,
    EpisodeOutcome,
    History,
    Models,
    Stage,
    run_attempts,
)
from trajgen.agent.nomodel import NoModelError, no_model_help
from trajgen.agent.observer import EpisodeObserver
from trajgen.agent.prompting import CappedFeedback
from trajgen.agent.protocols import LoopPrompts
from trajgen.agent.record import EpisodeRecord, MessageRecord, model_json, read_model_json
from trajgen.agent.runner import SandboxJudge, SandboxRunner
from trajgen.agent.spec import EpisodeSpec, Goal, ModelSpec, OutputSpec, RealRobotSpec
from trajgen.agent.vision import check_image_support
from trajgen.environments import SimEnvironment
from trajgen.errors import ModelCodeError
from trajgen.llm import LLM, ImagePart
from trajgen.llm.tokens import estimate_conversation_tokens
from trajgen.perception import Segmenter
from trajgen.prompts import (
    render_session_digest,
    render_session_state,
    render_task_message,
)
from trajgen.robots import Pose
from trajgen.sim import SceneSpec, World
from trajgen.tasks import TASKS, Task, episode_rng
from trajgen.tasks.freeform import freeform_task
from trajgen.viz.viewer import LiveViewer
from trajgen.wiring.assemble import EpisodeParts, assemble
from trajgen.wiring.backends import reference_llm, table_judge_llm
from trajgen.wiring.episode import episode_record, new_run_id, save_images
from trajgen.wiring.provenance import provenance
from trajgen.wiring.robots import RobotSetupError, build_sim_robot, robot_facts

__all__ = [
    "CommandEntry",
    "MotionStoppedError",
    "NoModelError",
    "SessionOptions",
    "SessionRecord",
    "SessionRunner",
    "conversation_tokens",
    "load_session",
    "no_model_help",
]

DEFAULT_CONTEXT_TOKENS = 60_000
"""Estimated tokens a session's conversation is kept under (models of 2024 take 128k)."""


def conversation_tokens(messages: list[MessageRecord]) -> int:
    """Estimated tokens of a conversation (trajgen.llm.tokens.estimate_conversation_tokens)."""
    return estimate_conversation_tokens(m.content for m in messages)


class MotionStoppedError(ModelCodeError, RuntimeError):
    """Raised inside a motion the user stopped; the model's code sees it as an error."""


class CommandEntry(BaseModel):
    """One command of a session and its episode record. video: file name, or None."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    index: int
    instruction: str
    record: EpisodeRecord


class SessionRecord(BaseModel):
    """Every command of a session, in order, in one JSON file.

    kind: always "session" (tells it apart from an episode record). scene: the
    objects as placed (name, kind, x, y, yaw, colour, ...). scene_source: the
    task whose scene it is, or the scene text. fresh_context: whether each
    command started from the main prompt (always, for the scripted reference).
    resets: command indices before which the scene was reset (/reset).
    """

    model_config = ConfigDict(frozen=True, extra="forbid")

    kind: Literal["session"] = "session"
    scene_source: str
    scene: list[dict[str, Any]]
    llm: str
    fresh_context: bool
    max_context_tokens: int
    commands: list[CommandEntry]
    resets: list[int]
    git_commit: str | None
    git_dirty: bool | None

    def save(self, path: Path) -> Path:
        """Write (or rewrite: a session's record grows with each command) the record."""
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(path.suffix + ".tmp")
        tmp.write_text(model_json(self), encoding="utf-8")
        tmp.replace(path)
        return path


def load_session(path: Path) -> SessionRecord:
    """Read a session record written by SessionRunner.save."""
    return read_model_json(SessionRecord, path.read_text(encoding="utf-8"))


@dataclass(frozen=True)
class _Turns:
    """One command's share of the conversation: its full messages and a short digest."""

    full: list[MessageRecord]
    digest: list[MessageRecord]


class _CommandPrompts:
    """The method's prompts, with the session's state said before the instruction."""

    def __init__(self, inner: LoopPrompts, preamble: str) -> None:
        self._inner = inner
        self._preamble = preamble

    def system(self) -> str:
        return self._inner.system()

    def opening(self, instruction: str) -> str:
        told = f"{self._preamble}\n\n{instruction}" if self._preamble else instruction
        return self._inner.opening(told)

    def instruction(self, instruction: str, summary: str | None) -> str:
        text = self._inner.instruction(instruction, summary)
        return f"{self._preamble}\n\n{text}" if self._preamble else text

    def feedback(self, output: str, error: str | None, tries_left: int) -> str:
        return self._inner.feedback(output, error, tries_left)

    def no_code(self) -> str:
        return self._inner.no_code()

    def detection(self, instruction: str, tracks: str) -> list[MessageRecord]:
        return self._inner.detection(instruction, tracks)

    def summary_request(self, tracks: str | None) -> str:
        return self._inner.summary_request(tracks)


_VERDICT_WORDS = {True: "success", False: "failure", None: "no verdict"}


@dataclass(frozen=True)
class SessionOptions:
    """How a session runs, beside its spec. observer: who is told of each step (None:
    nobody). fresh_context: each command starts a fresh conversation (default: the
    conversation goes on, see the module docstring). max_context_tokens: see the module
    docstring. viewer_speed: open MuJoCo's viewer following the session at this multiple
    of real time (None: no viewer; needs a display)."""

    observer: EpisodeObserver | None = None
    fresh_context: bool = False
    max_context_tokens: int = DEFAULT_CONTEXT_TOKENS
    viewer_speed: float | None = None


class SessionRunner:
    """One scene, many commands, from parts already resolved (the Task, the LLM, the
    EpisodeConfig); trajgen.Session is the public view that takes names.

    scene_task: the task whose scene is built (a benchmark task, or a free-form one
    from trajgen.tasks.freeform); llm: the model (None = the scripted reference, which
    answers benchmark instructions only).

    The scripted reference reads its start pose from the main prompt: each of its
    commands starts a fresh conversation whose prompt states the arm's pose now.

    trial, seed: choose the scene as in `trajgen run`. out_dir: where each command's
    record and video go (None keeps nothing on disk). segmenter: what detect_object
    segments with (default: the simulated camera's segmentation). robot_host: refused
    (a session runs on a simulated robot). options: SessionOptions.
    """

    def __init__(
        self,
        scene_task: Task,
        llm: LLM | None = None,
        *,
        trial: int = 0,
        seed: int = 0,
        config: EpisodeConfig | None = None,
        out_dir: Path | None = None,
        segmenter: Segmenter | None = None,
        robot_host: str | None = None,
        options: SessionOptions = SessionOptions(),
    ) -> None:
        spec = EpisodeSpec(
            goal=Goal(scene_from=scene_task.id, trial=trial, seed=seed),
            model=ModelSpec(llm="reference" if llm is None else None),
            config=config or EpisodeConfig(),
            real=RealRobotSpec(robot_host=robot_host),
            output=OutputSpec(
                out_dir=out_dir or OutputSpec().out_dir, keep_files=out_dir is not None
            ),
        )
        self._begin(assemble(spec, task=scene_task, llm=llm, segmenter=segmenter), options)

    @classmethod
    def from_parts(
        cls,
        parts: EpisodeParts,
        *,
        observer: EpisodeObserver | None = None,
        fresh_context: bool = False,
        max_context_tokens: int = DEFAULT_CONTEXT_TOKENS,
        viewer_speed: float | None = None,
    ) -> SessionRunner:
        """The session of an assembled spec (trajgen.wiring.assemble) whose goal is its
        scene: task, scene or scene_from (the commands are typed)."""
        session = cls.__new__(cls)
        session._begin(
            parts, SessionOptions(observer, fresh_context, max_context_tokens, viewer_speed)
        )
        return session

    def _begin(self, parts: EpisodeParts, options: SessionOptions) -> None:
        spec = parts.spec
        if parts.robot.runs != "simulation":
            raise RobotSetupError(
                f"robot {parts.robot.name!r} is a real robot: a chat session resets and "
                "stops a simulated world, so it runs on simulated robots only"
            )
        self.task = scene_task = parts.task
        self.llm = None if parts.llm is None or parts.llm.kind == "reference" else parts.llm
        self.trial, self.seed = spec.goal.trial, spec.goal.seed
        self._images: dict[str, ImagePart] = {}
        self.out_dir = spec.output.out_dir if spec.output.keep_files else None
        self.spec = spec
        self.config = spec.config
        self.id = f"session-{scene_task.id}-{self.config.robot}-{new_run_id()}"
        self.observer = options.observer
        self.fresh_context = options.fresh_context
        self.max_context_tokens = options.max_context_tokens
        goal = spec.goal
        self.scene_source = goal.scene or goal.scene_from or scene_task.id
        self.scene: SceneSpec = scene_task.build_scene(
            episode_rng(scene_task.id, self.trial, self.seed)
        )
        self._method = parts.method
        self._variant = parts.variant
        world, robot = build_sim_robot(self.config.robot, self.scene)
        self.env = SimEnvironment(
            scene_task, self.scene, world, robot, self.config, segmenter=parts.segmenter
        )
        self.viewer: LiveViewer | None = None
        if options.viewer_speed is not None:
            self.viewer = LiveViewer(
                self.env.world.model, self.env.overlays, speed=options.viewer_speed
            )
            self.env.attach_viewer(self.viewer)
        self.runner = SandboxRunner(
            self._method.api(self.env, self._variant),
            trajectory_handler=self.env.execute_trajectory,
        )
        self.judge = SandboxJudge()
        self._prompts = self._method.prompts(self._variant, robot_facts(self.env.robot))
        self._history: list[_Turns] = []
        self._previous: EpisodeRecord | None = None
        self.commands: list[CommandEntry] = []
        self.resets: list[int] = []
        self.last_video: Path | None = None
        self._stop = False
        self._stopped_motion = False
        self.env.world.add_step_callback(self._stop_check)

    # --- stopping (safe to call from a signal handler) ---------------------------------
    def request_stop(self) -> None:
        """Stop the current motion as soon as the next physics step begins, and end the
        command after the model's code returns (no further model call)."""
        self._stop = True

    def _stop_check(self, world: World) -> None:
        if self._stop:
            self._stopped_motion = True
            self.env.hold()
            raise MotionStoppedError("the user stopped the motion; the arm holds where it is")

    @property
    def stopped(self) -> bool:
        """Whether the last command's motion was stopped by request_stop."""
        return self._stopped_motion

    # --- state --------------------------------------------------------------------------
    @property
    def pose(self) -> Pose:
        """The arm's controlled point now ([x, y, z] m, yaw rad)."""
        return self.env.robot.ee_pose()

    def _state_text(self) -> str:
        p = self.pose
        grip = self.env.robot.gripper_state()
        prev = self._previous
        before = None
        if prev is not None:
            before = (prev.instruction, prev.end_reason, _VERDICT_WORDS[prev.success_model])
        return render_session_state(
            (p.x, p.y, p.z, p.yaw), closed=grip.closed, holding=grip.holding, previous=before
        )

    def context(self) -> list[MessageRecord]:
        """The conversation the next command continues (empty with fresh_context): the
        system prompt, then each earlier command whole or as its digest, within
        max_context_tokens."""
        if self.fresh_context or not self._history:
            return []
        system = MessageRecord(role="system", content=self._prompts.system())
        parts = [h.full for h in self._history]
        i = 0
        while (
            conversation_tokens([system, *(m for p in parts for m in p)]) > self.max_context_tokens
        ):
            if i >= len(parts) - 1:
                break
            parts[i] = self._history[i].digest
            i += 1
        return [system, *(m for p in parts for m in p)]

    def reset(self) -> None:
        """Put the scene back as it was first built and forget the conversation."""
        self.env.world.reset()
        self.env.hold()
        self.env.world.mark_initial_state()
        self.runner.restart()
        self._history = []
        self._previous = None
        self.resets.append(len(self.commands))

    # --- one command ----------------------------------------------------------------------
    def _command_task(self, instruction: str) -> Task:
        """The task whose success check applies: the scene's own task for its instruction,
        else none (the model's verdict only)."""
        if instruction == self.task.instruction:
            return self.task
        return freeform_task(instruction, self.task)

    def _model(self, instruction: str) -> tuple[LLM, LLM]:
        if self.llm is not None:
            return self.llm, self.llm
        bench = next((t for t in TASKS.values() if t.instruction == instruction), None)
        if bench is None or bench.reference is None:
            raise NoModelError(no_model_help(instruction))
        return reference_llm(bench, self._method), table_judge_llm(bench, self.config.judge)

    def run(self, instruction: str) -> EpisodeRecord:
        """Run one command from the state the last one left; returns its episode record.

        Raises ValueError for an empty instruction and NoModelError when the scripted
        reference cannot answer it.
        """
        text = " ".join(instruction.split())
        if not text:
            raise ValueError("the instruction is empty: type what the robot should do")
        model, judge_model = self._model(text)
        check_image_support(model, judge_model, self.config)
        t0 = time.perf_counter()
        task = self._command_task(text)
        self.env.task = task
        self.env.world.mark_initial_state()
        self._stop = self._stopped_motion = False
        prompts = self._prompts
        context = self.context()
        if self.llm is None:
            # the scripted reference plans from the start pose its prompt states: state the
            # pose the arm is at now, in a fresh conversation
            prompts = self._method.prompts(self._variant, robot_facts(self.env.robot))
            context = []
        if self.fresh_context or self.llm is None:
            self.runner.restart()
        preamble = self._state_text() if self.commands or self.resets else ""
        index = len(self.commands)
        ident = f"{self.id}-c{index:02d}"
        if self.out_dir is not None:
            self.env.start_video(self.out_dir / f"{ident}.mp4")
        aborted: EpisodeAbortedError | None = None
        try:
            outcome = self._attempts(text, model, judge_model, prompts, preamble, context, index)
        except EpisodeAbortedError as stopped:
            aborted = stopped
            self.env.finish_video(keep=False)  # no partial video under the record's name
            outcome, error = aborted.outcome, f"{type(stopped.cause).__name__}: {stopped.cause}"
            outcome = replace(outcome, end_reason=outcome.attempts[-1].end_reason)
        self._images.update(outcome.images or {})
        video = None if aborted else self.env.finish_video()
        self.last_video = video
        record = self._record(text, task, model, outcome, video, time.perf_counter() - t0)
        if aborted is not None:
            record = record.model_copy(update={"error": error})
        if self.out_dir is not None:
            if outcome.images:
                folder = save_images(self.out_dir, ident, outcome)
                record = record.model_copy(update={"images": folder})
            record.save(self.out_dir / f"{ident}.json")
        if aborted is not None:
            self._previous = record
            self.commands.append(CommandEntry(index=index, instruction=text, record=record))
            raise aborted.cause
        return self._remember(text, index, context, outcome, record)

    def _attempts(
        self,
        text: str,
        model: LLM,
        judge_model: LLM,
        prompts: LoopPrompts,
        preamble: str,
        context: list[MessageRecord],
        index: int,
    ) -> EpisodeOutcome:
        seed = self.seed * 1_000_003 + self.trial + 7919 * index
        vision = self.env if self.config.images_to_model else None
        return run_attempts(
            instruction=text,
            models=Models(model, judge_model, seed=seed),
            stage=Stage(self.env, self.runner, self.judge, vision=vision),
            prompts=CappedFeedback(_CommandPrompts(prompts, preamble)),
            config=self.config,
            observer=self.observer,
            should_stop=lambda: self._stop,
            history=History(context, self._images),
        )

    def _remember(
        self,
        text: str,
        index: int,
        context: list[MessageRecord],
        outcome: EpisodeOutcome,
        record: EpisodeRecord,
    ) -> EpisodeRecord:
        """Keep a finished command in the session's history and its list of commands."""
        last = outcome.attempts[-1]
        own = last.messages[len(context) or 1 :]
        if not context and own and own[0].role != "user":
            # the paper loop opened with the task inside its system message; the later
            # commands' context keeps it as the user turn it stands for
            own = [MessageRecord(role="user", content=render_task_message(text)), *own]
        digest = [
            own[0],
            MessageRecord(
                role="assistant",
                content=render_session_digest(len(last.turns), outcome.end_reason),
            ),
        ]
        self._history.append(_Turns(own, digest))
        self._previous = record
        self.commands.append(CommandEntry(index=index, instruction=text, record=record))
        return record

    def _record(
        self,
        text: str,
        task: Task,
        model: LLM,
        outcome: EpisodeOutcome,
        video: Path | None,
        wall: float,
    ) -> EpisodeRecord:
        return episode_record(
            task, text, model, outcome, self.command_spec(text), video=video, wall_s=wall
        )

    def command_spec(self, instruction: str) -> EpisodeSpec:
        """The spec of one command: its instruction on the session's scene (run from the
        scene's first state, it is that command alone)."""
        goal = self.spec.goal
        scene_from = goal.scene_from or goal.task
        return self.spec.with_fields(
            task=None,
            instruction=instruction,
            scene=None if scene_from else goal.scene,
            scene_from=scene_from,
        )

    # --- the whole session --------------------------------------------------------------
    def record(self) -> SessionRecord:
        """Every command so far, as one record."""
        prov = provenance()
        llm = "reference" if self.llm is None else f"{self.llm.provider}:{self.llm.model}"
        return SessionRecord(
            scene_source=self.scene_source,
            scene=[vars(o) for o in self.scene.objects],
            llm=llm,
            fresh_context=self.fresh_context or self.llm is None,
            max_context_tokens=self.max_context_tokens,
            commands=list(self.commands),
            resets=list(self.resets),
            git_commit=prov.commit,
            git_dirty=prov.dirty,
        )

    def save(self, path: Path) -> Path:
        """Write the session record (every command and its episode record) to path."""
        return self.record().save(path)

    def close(self) -> None:
        if self.viewer is not None:
            self.viewer.close()
        self.runner.close()
        self.judge.close()
        self.env.close()

    def __enter__(self) -> SessionRunner:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
