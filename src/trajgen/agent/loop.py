"""The episode loop: the paper's Algorithm 1, with error correction and re-planning.

One attempt: prompt = task-agnostic prompt + instruction (+ the previous
attempt's summary). Each reply's parts (code blocks; in the numbers output mode
<trajectory> blocks and action tags instead) run in order; printed output and errors
go back as the next message; after an error (in the paper's loop mode also after a
block that printed) the reply's remaining parts are skipped. What the loop says back,
and when a turn ends, is the loop mode's (agent.modes: the authors' loop or this
project's). task_completed() -> tracked boxes -> the model judges with
task_completed() or task_failed() -> on failure a summary, a reset (or the arm sent
home: EpisodeConfig.between_attempts) and a re-plan, up to the configured number of
attempts. A verdict reply that calls
neither (or both) ends the episode as "model_no_verdict", without re-planning.
Budgets end an episode with a recorded reason; a model call that fails for good
(after its HTTP retries) ends it as "llm_error". The ground-truth check is
computed at the end of every attempt and never shown to the model. Anything else that
stops the loop (an error of the harness, Ctrl-C) comes out as EpisodeAbortedError, carrying
what had happened so far, so that the record is always written.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Literal, cast

from trajgen.agent.config import EpisodeConfig
from trajgen.agent.modes import LoopMode, loop_mode
from trajgen.agent.observer import EpisodeObserver, SilentObserver
from trajgen.agent.protocols import CodeRunner, Environment, Judge, LoopPrompts
from trajgen.agent.record import (
    AttemptRecord,
    BlockRecord,
    EndReason,
    GroundTruth,
    ImageRecord,
    MessageRecord,
    ModelJudgement,
    TokenCount,
    TurnRecord,
)
from trajgen.agent.replies import (
    ReplyPart,
    TrajectoryParseError,
    cap_reply,
    parse_number_trajectory,
    split_reply,
)
from trajgen.agent.vision import (
    VisionSource,
    fit_for,
    image_record,
    to_message,
)
from trajgen.errors import HarnessError
from trajgen.llm import LLM, Detail, GenerationParams, ImagePart, LLMError
from trajgen.prompts import (
    CODE_NOT_RUN,
    FRAMES_INSTEAD_OF_TRACKS,
    PromptVariant,
    api_tools,
    render_frames_text,
)

__all__ = [
    "EpisodeAbortedError",
    "EpisodeOutcome",
    "History",
    "Models",
    "Stage",
    "run_attempts",
]


@dataclass(frozen=True)
class EpisodeOutcome:
    """What run_attempts returns: the attempts, why the episode ended, totals.

    llm_retries: HTTP retries over every model call of the episode. images: every image
    sent, by sha256 (the records' ImageRecord entries name them)."""

    attempts: list[AttemptRecord]
    end_reason: EndReason
    tokens: TokenCount
    turns: int
    llm_s: float
    llm_retries: int = 0
    images: dict[str, ImagePart] | None = None


@dataclass(frozen=True)
class _Answer:
    text: str
    tokens: TokenCount
    latency_s: float
    cached: bool
    retries: int


class _Budget:
    def __init__(self, config: EpisodeConfig, seed: int | None, obs: EpisodeObserver) -> None:
        self.config = config
        self.seed = seed
        self.obs = obs
        self.tokens = TokenCount()
        self.llm_s = 0.0
        self.code_s = 0.0
        self.turns = 0
        self.retries = 0
        self.images: dict[str, ImagePart] = {}

    def attach(self, llm: LLM, images: list[ImagePart]) -> list[ImageRecord]:
        """images fitted to llm's limits, kept for sending, as record entries; a
        downscaled image's note also goes to the observer."""
        fitted = fit_for(llm, images)
        for image in fitted:
            self.images[image.sha256] = image
            if image.note is not None:
                self.obs.note(f"{image.label}: {image.note}")
        return [image_record(i) for i in fitted]

    def exhausted(self, turns_this_attempt: int) -> EndReason | None:
        if turns_this_attempt >= self.config.max_turns:
            return "budget_turns"
        if self.tokens.total >= self.config.max_tokens:
            return "budget_tokens"
        if self.out_of_time():
            return "budget_model_time"
        return None

    def ran(self, block: BlockRecord) -> None:
        """Count a block's own time: its duration less the time inside its API calls."""
        in_calls = sum(call.duration_s or 0.0 for call in block.calls)
        self.code_s += max(block.duration_s - in_calls, 0.0)

    def out_of_time(self) -> bool:
        """Whether the model's time (replies' latency + its code's own time) is spent; the
        simulator's work and trajgen's own do not count, so a busy machine ends no episode."""
        return self.llm_s + self.code_s >= self.config.max_model_s


def _ask(
    llm: LLM, messages: list[MessageRecord], config: EpisodeConfig, budget: _Budget, purpose: str
) -> _Answer:
    """One model call; raises LLMError (with its retries counted) when it fails for good.

    purpose: what the console's waiting line says ("the model", "the model's verdict")."""
    params = GenerationParams(
        temperature=config.temperature, max_tokens=config.max_reply_tokens, seed=budget.seed
    )
    try:
        with budget.obs.waiting(purpose):
            completion = llm.complete(
                [to_message(m, budget.images) for m in messages], params=params
            )
    except LLMError as exc:
        budget.retries += exc.retries
        raise
    usage = completion.usage
    tokens = TokenCount(
        prompt=usage.prompt_tokens, cached=usage.cached_tokens, completion=usage.completion_tokens
    )
    budget.tokens = budget.tokens + tokens
    budget.llm_s += completion.latency_s
    budget.retries += completion.retries
    return _Answer(
        cap_reply(completion.text),
        tokens,
        completion.latency_s,
        completion.cached,
        completion.retries,
    )


def _refused(kind: Literal["code", "trajectory", "action"], text: str, error: str) -> BlockRecord:
    return BlockRecord(kind=kind, code=text, output="", error=error, calls=[], duration_s=0.0)


def _run_part(part: ReplyPart, runner: CodeRunner, variant: PromptVariant) -> BlockRecord:
    numbers = variant.output == "numbers"
    if part.kind == "code":
        return _refused("code", part.text, CODE_NOT_RUN) if numbers else runner.run_code(part.text)
    if part.kind == "trajectory":
        try:
            poses = parse_number_trajectory(part.text, 5 if variant.with_gripper_value else 4)
        except TrajectoryParseError as exc:
            return _refused("trajectory", part.text, str(exc))
        return runner.run_trajectory(poses)
    tag = part.kind
    tool = next((t for t in api_tools(variant) if t.tag == tag), None)
    if tool is None:
        return _refused("action", f"<{tag}>", f"this prompt has no <{tag}> action")
    if tool.params:
        return runner.run_action(tool, [part.text], f"<{tag}>{part.text}</{tag}>")
    return runner.run_action(tool, [], f"<{tag}/>")


def _run_parts(
    reply: str,
    runner: CodeRunner,
    config: EpisodeConfig,
    env: Environment,
    obs: EpisodeObserver,
    budget: _Budget,
    mode: LoopMode,
) -> list[BlockRecord]:
    """Run a reply's parts in order; stop where the loop mode ends the turn (at the first
    error; in the paper's mode also at the first output) or at task completion.
    In numbers output the parts are <trajectory> blocks and action tags; a code block
    there is refused with an error (it counts as an output that could not be executed)."""
    variant = config.variant()
    numbers = variant.output == "numbers"
    blocks: list[BlockRecord] = []
    for part in split_reply(reply, code=True, trajectories=numbers, actions=numbers):
        if budget.out_of_time():
            break  # the episode's time budget is spent: no further block starts
        block = _run_part(part, runner, variant)
        budget.ran(block)
        blocks.append(block)
        obs.block(block)
        if mode.ends_turn(block) or env.completed_called:
            break
    return blocks


def _judge(s: _Setting, tracks: str) -> ModelJudgement:
    """The success-detection call, in a conversation of its own as the loop mode opens it.
    In judge modes frames and both, time-stamped frames of the attempt go with its user
    message (frames: in place of the track table)."""
    llm, config, budget, vision = s.judge_llm, s.config, s.budget, s.vision
    frames: list[ImagePart] = []
    if config.judge != "tracks" and vision is not None:
        frames = vision.judge_frames(config.judge_frames, config.judge_size, _detail(config))
    shown = FRAMES_INSTEAD_OF_TRACKS if config.judge == "frames" else tracks
    messages = s.mode.detection(s.prompts, s.instruction, shown)
    refs: list[ImageRecord] = []
    if frames:
        refs = budget.attach(llm, frames)
        said = render_frames_text([f.label for f in frames])
        last = messages[-1]
        if last.role == "user":
            content = f"{last.content}\n\n{said}"
            messages[-1] = MessageRecord(role="user", content=content, images=refs)
        else:
            messages.append(MessageRecord(role="user", content=said, images=refs))
    answer = _ask(llm, messages, config, budget, "the model's verdict")
    prompt = "\n\n".join(m.content for m in messages)
    return ModelJudgement(
        prompt=prompt,
        reply=answer.text,
        verdict=s.judge.verdict(answer.text),
        tokens=answer.tokens,
        llm_retries=answer.retries,
        images=refs,
    )


def _detail(config: EpisodeConfig) -> Detail:
    return cast(Detail, config.vision_detail)  # validated by EpisodeConfig against DETAILS


NO_VERDICT_WARNING = (
    "the model's success-detection reply called neither task_completed() nor task_failed() "
    "(or both): no verdict. The episode ends here (model_no_verdict), without re-planning."
)
_VERDICT_END: dict[str, EndReason] = {
    "completed": "model_judged_success",
    "failed": "model_judged_failure",
    "unclear": "model_no_verdict",
}


@dataclass(frozen=True)
class _Setting:
    """What stays fixed over an episode's attempts."""

    instruction: str
    llm: LLM
    judge_llm: LLM
    env: Environment
    runner: CodeRunner
    prompts: LoopPrompts
    judge: Judge
    config: EpisodeConfig
    obs: EpisodeObserver
    budget: _Budget
    stop: Callable[[], bool]
    vision: VisionSource | None
    context: Sequence[MessageRecord]
    mode: LoopMode


@dataclass
class _Attempt:
    """One attempt as it runs: its conversation, turns, error count, verdict and end."""

    index: int
    messages: list[MessageRecord]
    turns: list[TurnRecord] = field(default_factory=list)
    failures: int = 0
    judgement: ModelJudgement | None = None
    end: EndReason | None = None


def _begin(s: _Setting, index: int, summary: str | None) -> _Attempt:
    """Reset the world for attempt index and open its conversation as the loop mode does
    (after the session's context, if any); start images go with the opening's user message,
    or in one of their own where the opening has none."""
    s.env.begin_attempt(index)
    if index:
        s.runner.restart()
    s.obs.attempt_started(index, s.instruction, summary)
    messages = s.mode.opening(s.prompts, s.instruction, summary, s.context)
    config = s.config
    if config.vision == "start" and s.vision is not None:
        shots = s.vision.start_images(config.vision_size, config.vision_front, _detail(config))
        start = s.budget.attach(s.llm, shots)
        last = messages[-1]
        if last.role == "user":
            messages[-1] = MessageRecord(role="user", content=last.content, images=start)
        else:
            messages.append(MessageRecord(role="user", content="", images=start))
    return _Attempt(index=index, messages=messages)


def _turn_record(
    attempt: _Attempt, reply: str, answer: _Answer, blocks: list[BlockRecord], feedback: str | None
) -> TurnRecord:
    return TurnRecord(
        index=len(attempt.turns),
        reply=reply,
        tokens=answer.tokens,
        llm_latency_s=answer.latency_s,
        from_cache=answer.cached,
        blocks=blocks,
        feedback=feedback,
        llm_retries=answer.retries,
    )


def _count_failures(attempt: _Attempt, blocks: list[BlockRecord]) -> None:
    """Consecutive failing replies are counted; a reply that ran cleanly resets the count
    (one that ran nothing keeps it)."""
    if any(b.error is not None for b in blocks):
        attempt.failures += 1
    elif blocks:
        attempt.failures = 0


def _feedback(s: _Setting, attempt: _Attempt, blocks: list[BlockRecord]) -> str | None:
    """What goes back to the model after a reply ran: nothing when it called
    task_completed() (the success-detection call follows and may end the attempt), else
    the loop mode's message for a reply that ran nothing or for what its blocks printed
    and raised. Ends the attempt when the corrections run out or the user stops it."""
    _count_failures(attempt, blocks)
    feedback: str | None
    if s.env.take_completed():
        feedback = None
        attempt.judgement = _judge(s, s.env.tracks())
        s.obs.judgement(attempt.judgement)
        attempt.end = _VERDICT_END[attempt.judgement.verdict]
        if attempt.end == "model_no_verdict":
            s.obs.warning(NO_VERDICT_WARNING)
    elif not blocks:
        feedback = s.mode.after_no_code(s.prompts)
        shown = feedback or "(an empty message)"
        s.obs.warning(f"no code in the reply, nothing ran. Sent to the model:\n{shown}")
    else:
        tries_left = s.config.max_corrections - attempt.failures
        feedback = s.mode.after_blocks(s.prompts, blocks, tries_left)
    if attempt.failures > s.config.max_corrections and attempt.end is None:
        attempt.end, feedback = "non_executable", None
    if s.stop() and attempt.end is None:
        attempt.end, feedback = "stopped", None
    return feedback


def _step(s: _Setting, attempt: _Attempt) -> None:
    """One turn: ask the model, run its reply's parts, judge or answer with feedback.
    Sets attempt.end when the turn ends the attempt."""
    attempt.end = "stopped" if s.stop() else s.budget.exhausted(len(attempt.turns))
    if attempt.end is not None:
        return
    try:
        answer = _ask(s.llm, attempt.messages, s.config, s.budget, "the model")
    except LLMError as exc:
        s.obs.warning(f"the model call failed: {exc}")
        attempt.end = "llm_error"
        return
    reply = answer.text
    s.budget.turns += 1
    attempt.messages.append(MessageRecord(role="assistant", content=reply))
    s.obs.reply(reply, len(attempt.turns))
    if s.stop():
        attempt.turns.append(_turn_record(attempt, reply, answer, [], None))
        attempt.end = "stopped"
        return
    blocks = _run_parts(reply, s.runner, s.config, s.env, s.obs, s.budget, s.mode)
    seen = s.vision.take_detection_images() if s.vision is not None else []
    feedback = _feedback(s, attempt, blocks)
    attempt.turns.append(_turn_record(attempt, reply, answer, blocks, feedback))
    if feedback is not None:
        refs = s.budget.attach(s.llm, seen) if seen else []
        attempt.messages.append(MessageRecord(role="user", content=feedback, images=refs))


def _ground_truth(s: _Setting) -> GroundTruth | None:
    """The task's own check of the attempt (never shown to the model)."""
    verdict = s.env.ground_truth()
    if verdict is None:
        s.obs.note("no success check for this instruction: the model's verdict only")
    else:
        s.obs.ground_truth(verdict)
    return verdict


def _summary(s: _Setting, attempt: _Attempt, tracks: str | None) -> str | None:
    """The model's summary of a failed attempt, for the re-plan; None when there is no
    re-plan (the attempt did not fail by the model's verdict, attempts or budget ran out,
    or the summary call failed, which ends the episode as llm_error)."""
    replan = attempt.end == "model_judged_failure" and attempt.index + 1 < s.config.max_attempts
    if not replan or s.budget.exhausted(0) is not None:
        return None
    request = s.mode.summary_request(s.prompts, tracks)
    ask = [*attempt.messages, MessageRecord(role="user", content=request)]
    try:
        return _ask(s.llm, ask, s.config, s.budget, "the model's summary").text
    except LLMError as exc:
        s.obs.warning(f"the model call failed: {exc}")
        attempt.end = "llm_error"
        return None


def _attempt_record(
    s: _Setting,
    attempt: _Attempt,
    end: EndReason,
    verdict: GroundTruth | None,
    tracks: str | None,
    summary: str | None,
) -> AttemptRecord:
    return AttemptRecord(
        index=attempt.index,
        messages=attempt.messages,
        turns=attempt.turns,
        detected=s.env.detected(),
        tracks=tracks,
        judgement=attempt.judgement,
        ground_truth=verdict,
        summary=summary,
        end_reason=end,
        sim_time_s=s.env.sim_time(),
        detections=s.env.detections(),
    )


@dataclass(frozen=True)
class Models:
    """Who answers an episode: llm its turns and summaries, judge (default: llm) its
    success-detection prompt. seed: sent with every request (where the API takes one)
    and part of the response-cache key, so each trial of an experiment has its own
    replies."""

    llm: LLM
    judge: LLM | None = None
    seed: int | None = None


@dataclass(frozen=True)
class Stage:
    """What the model's output acts on: env the world, runner its code and actions,
    judge its verdict replies; vision renders the images config.vision and config.judge
    send (None: none are sent)."""

    env: Environment
    runner: CodeRunner
    judge: Judge
    vision: VisionSource | None = None


@dataclass(frozen=True)
class History:
    """A session's earlier conversation: its messages (beginning with its system prompt)
    and the images they name, by sha256."""

    messages: Sequence[MessageRecord] = ()
    images: Mapping[str, ImagePart] = field(default_factory=dict)


def run_attempts(
    *,
    instruction: str,
    models: Models,
    stage: Stage,
    prompts: LoopPrompts,
    config: EpisodeConfig,
    observer: EpisodeObserver | None = None,
    should_stop: Callable[[], bool] | None = None,
    history: History | None = None,
) -> EpisodeOutcome:
    """Run attempts until the model judges success, attempts run out, or a budget ends it.

    history: the earlier conversation of a session; when given, each attempt continues
    it instead of starting from the system prompt. should_stop: polled before each model
    call and after each reply's code; True ends the episode as "stopped" (the user
    interrupted it).
    """
    earlier = history or History()
    obs = observer or SilentObserver()
    budget = _Budget(config, models.seed, obs)
    budget.images.update(earlier.images)
    s = _Setting(
        instruction=instruction,
        llm=models.llm,
        judge_llm=models.judge or models.llm,
        env=stage.env,
        runner=stage.runner,
        prompts=prompts,
        judge=stage.judge,
        config=config,
        obs=obs,
        budget=budget,
        stop=should_stop or (lambda: False),
        vision=stage.vision,
        context=earlier.messages,
        mode=loop_mode(config),
    )
    attempts: list[AttemptRecord] = []
    summary: str | None = None
    current: _Attempt | None = None
    try:
        for index in range(config.max_attempts):
            attempt = current = _begin(s, index, summary)
            while attempt.end is None:
                _step(s, attempt)
            verdict = _ground_truth(s)
            tracks = s.env.tracks() if s.env.detected() else None
            summary = _summary(s, attempt, tracks)
            assert attempt.end is not None  # the turn loop ran until an end was set
            attempts.append(_attempt_record(s, attempt, attempt.end, verdict, tracks, summary))
            current = None
            if summary is None:
                break
    except BaseException as exc:  # the record of what ran is written by the caller
        raise EpisodeAbortedError(_outcome(s, _so_far(s, attempts, current, exc)), exc) from exc
    return _outcome(s, attempts)


def _outcome(s: _Setting, attempts: list[AttemptRecord]) -> EpisodeOutcome:
    budget = s.budget
    return EpisodeOutcome(
        attempts=attempts,
        end_reason=attempts[-1].end_reason,
        tokens=budget.tokens,
        turns=budget.turns,
        llm_s=budget.llm_s,
        llm_retries=budget.retries,
        images=budget.images,
    )


def _so_far(
    s: _Setting, attempts: list[AttemptRecord], current: _Attempt | None, exc: BaseException
) -> list[AttemptRecord]:
    """The attempts of an episode the harness could not finish, the unfinished one last
    (ended "interrupted" on Ctrl-C or SIGTERM, else "harness_error"; no verdicts)."""
    end: EndReason = "interrupted" if isinstance(exc, KeyboardInterrupt) else "harness_error"
    unfinished = current or _Attempt(index=len(attempts), messages=[])
    try:  # the environment itself may be what failed
        detected, sim_time, detections = s.env.detected(), s.env.sim_time(), s.env.detections()
    except Exception:
        detected, sim_time, detections = [], 0.0, []
    return [
        *attempts,
        AttemptRecord(
            index=unfinished.index, messages=unfinished.messages, turns=unfinished.turns,
            detected=detected, tracks=None, judgement=unfinished.judgement,
            ground_truth=None, summary=None, end_reason=end, sim_time_s=sim_time,
            detections=detections,
        ),
    ]  # fmt: skip


class EpisodeAbortedError(HarnessError):
    """run_attempts stopped by an error of the harness or by an interrupt (cause: the
    exception, KeyboardInterrupt included). outcome: what had happened so far, its last
    attempt ended "harness_error" or "interrupted", for the record the caller writes
    before it raises cause again."""

    def __init__(self, outcome: EpisodeOutcome, cause: BaseException) -> None:
        super().__init__(f"the episode stopped: {type(cause).__name__}: {cause}")
        self.outcome = outcome
        self.cause = cause
