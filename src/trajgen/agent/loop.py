"""The episode loop: the paper's Algorithm 1, with error correction and re-planning.

One attempt: prompt = task-agnostic prompt + instruction (+ the previous
attempt's summary). Each reply's parts run in order; printed output and errors
go back as the next message; after an error the reply's remaining parts are
skipped. task_completed() -> tracked boxes -> the model judges with
task_completed() or task_failed() -> on failure a summary, a reset and a
re-plan, up to the configured number of attempts. Budgets end an episode with
a recorded reason. The ground-truth check is computed at the end of every
attempt and never shown to the model.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Literal, Protocol

from trajgen.agent.config import EpisodeConfig
from trajgen.agent.observer import EpisodeObserver, SilentObserver
from trajgen.agent.protocols import CodeRunner, Environment
from trajgen.agent.record import (
    AttemptRecord,
    BlockRecord,
    EndReason,
    GroundTruth,
    MessageRecord,
    ModelJudgement,
    TokenCount,
    TurnRecord,
)
from trajgen.agent.replies import TrajectoryParseError, parse_number_trajectory, split_reply
from trajgen.llm import LLM, GenerationParams, LLMError, Message

__all__ = ["EpisodeOutcome", "Judge", "LoopPrompts", "run_attempts"]


class LoopPrompts(Protocol):
    """The texts the loop sends; built from the prompt package for one variant."""

    def system(self) -> str: ...
    def instruction(self, instruction: str, summary: str | None) -> str: ...
    def feedback(self, output: str, error: str | None, tries_left: int) -> str: ...
    def no_code(self) -> str: ...
    def detection(self, instruction: str, tracks: str) -> list[MessageRecord]: ...
    def summary_request(self, tracks: str | None) -> str: ...


class Judge(Protocol):
    """Runs the model's success-detection reply; returns which of the two functions it called."""

    def verdict(self, reply: str) -> Literal["completed", "failed", "unclear"]: ...


@dataclass(frozen=True)
class EpisodeOutcome:
    """What run_attempts returns: the attempts, why the episode ended, totals."""

    attempts: list[AttemptRecord]
    end_reason: EndReason
    tokens: TokenCount
    turns: int
    llm_s: float


class _Budget:
    def __init__(self, config: EpisodeConfig, seed: int | None) -> None:
        self.config = config
        self.seed = seed
        self.started = time.perf_counter()
        self.tokens = TokenCount()
        self.llm_s = 0.0
        self.turns = 0

    def exhausted(self, turns_this_attempt: int) -> EndReason | None:
        if turns_this_attempt >= self.config.max_turns:
            return "budget_turns"
        if self.tokens.total >= self.config.max_tokens:
            return "budget_tokens"
        if time.perf_counter() - self.started >= self.config.max_wall_s:
            return "budget_wall_time"
        return None


def _ask(
    llm: LLM, messages: list[MessageRecord], config: EpisodeConfig, budget: _Budget
) -> tuple[str, TokenCount, float, bool]:
    params = GenerationParams(
        temperature=config.temperature, max_tokens=config.max_reply_tokens, seed=budget.seed
    )
    completion = llm.complete([Message(m.role, m.content) for m in messages], params=params)
    usage = completion.usage
    tokens = TokenCount(
        prompt=usage.prompt_tokens, cached=usage.cached_tokens, completion=usage.completion_tokens
    )
    budget.tokens = budget.tokens + tokens
    budget.llm_s += completion.latency_s
    return completion.text, tokens, completion.latency_s, completion.cached


def _run_parts(
    reply: str, runner: CodeRunner, config: EpisodeConfig, env: Environment, obs: EpisodeObserver
) -> list[BlockRecord]:
    variant = config.variant()
    width = 5 if variant.with_gripper_value else 4
    blocks: list[BlockRecord] = []
    for part in split_reply(reply, code=True, trajectories=variant.output == "numbers"):
        if part.kind == "code":
            block = runner.run_code(part.text)
        else:
            try:
                poses = parse_number_trajectory(part.text, width)
            except TrajectoryParseError as exc:
                block = BlockRecord(
                    kind="trajectory",
                    code=part.text,
                    output="",
                    error=str(exc),
                    calls=[],
                    duration_s=0.0,
                )
            else:
                block = runner.run_trajectory(poses)
        blocks.append(block)
        obs.block(block)
        if block.error is not None or env.completed_called:
            break
    return blocks


def _judge(
    llm: LLM,
    prompts: LoopPrompts,
    judge: Judge,
    instruction: str,
    tracks: str,
    config: EpisodeConfig,
    budget: _Budget,
) -> ModelJudgement:
    messages = prompts.detection(instruction, tracks)
    reply, tokens, _, _ = _ask(llm, messages, config, budget)
    prompt = "\n\n".join(m.content for m in messages)
    return ModelJudgement(prompt=prompt, reply=reply, verdict=judge.verdict(reply), tokens=tokens)


def run_attempts(
    *,
    instruction: str,
    llm: LLM,
    judge_llm: LLM | None = None,
    env: Environment,
    runner: CodeRunner,
    prompts: LoopPrompts,
    judge: Judge,
    config: EpisodeConfig,
    observer: EpisodeObserver | None = None,
    sampling_seed: int | None = None,
    context: Sequence[MessageRecord] = (),
    should_stop: Callable[[], bool] | None = None,
) -> EpisodeOutcome:
    """Run attempts until the model judges success, attempts run out, or a budget ends it.

    judge_llm: who answers the success-detection prompt (default: llm).
    sampling_seed: sent with every request (where the API takes one) and part of
    the response-cache key, so each trial of an experiment has its own replies.
    context: the earlier conversation of a session (beginning with its system
    prompt); when given, each attempt continues it instead of starting from the
    system prompt. should_stop: polled before each model call and after each
    reply's code; True ends the episode as "stopped" (the user interrupted it).
    """
    stop = should_stop or (lambda: False)
    obs = observer or SilentObserver()
    budget = _Budget(config, sampling_seed)
    attempts: list[AttemptRecord] = []
    summary: str | None = None
    end: EndReason = "model_judged_failure"
    for index in range(config.max_attempts):
        env.begin_attempt(index)
        if index:
            runner.restart()
        obs.attempt_started(index, instruction, summary)
        head = list(context) or [MessageRecord(role="system", content=prompts.system())]
        messages = [
            *head,
            MessageRecord(role="user", content=prompts.instruction(instruction, summary)),
        ]
        turns: list[TurnRecord] = []
        failures = 0
        judgement: ModelJudgement | None = None
        attempt_end: EndReason | None = None
        while attempt_end is None:
            attempt_end = "stopped" if stop() else budget.exhausted(len(turns))
            if attempt_end is not None:
                break
            try:
                reply, tokens, latency, cached = _ask(llm, messages, config, budget)
            except LLMError as exc:
                obs.note(f"model call failed: {exc}")
                attempt_end = "llm_error"
                break
            budget.turns += 1
            messages.append(MessageRecord(role="assistant", content=reply))
            obs.reply(reply, len(turns))
            if stop():
                turns.append(
                    TurnRecord(
                        index=len(turns), reply=reply, tokens=tokens, llm_latency_s=latency,
                        from_cache=cached, blocks=[], feedback=None,
                    )
                )  # fmt: skip
                attempt_end = "stopped"
                break
            blocks = _run_parts(reply, runner, config, env, obs)
            error = next((b.error for b in blocks if b.error is not None), None)
            if error is not None:
                failures += 1
            elif blocks:
                failures = 0
            output = "".join(b.output for b in blocks)
            feedback: str | None
            if env.take_completed():
                feedback = None
                judgement = _judge(
                    judge_llm or llm, prompts, judge, instruction, env.tracks(), config, budget
                )
                obs.judgement(judgement)
                attempt_end = (
                    "model_judged_success"
                    if judgement.verdict == "completed"
                    else "model_judged_failure"
                )
            elif not blocks:
                feedback = prompts.no_code()
            else:
                feedback = prompts.feedback(output, error, config.max_corrections - failures)
            if failures > config.max_corrections and attempt_end is None:
                attempt_end = "non_executable"
                feedback = None
            if stop() and attempt_end is None:
                attempt_end, feedback = "stopped", None
            turns.append(
                TurnRecord(
                    index=len(turns),
                    reply=reply,
                    tokens=tokens,
                    llm_latency_s=latency,
                    from_cache=cached,
                    blocks=blocks,
                    feedback=feedback,
                )
            )
            if feedback is not None:
                messages.append(MessageRecord(role="user", content=feedback))
        verdict: GroundTruth | None = env.judge()
        if verdict is None:
            obs.note("no success check for this instruction: the model's verdict only")
        else:
            obs.ground_truth(verdict)
        tracks = env.tracks() if env.detected() else None
        replan = attempt_end == "model_judged_failure" and index + 1 < config.max_attempts
        if replan and budget.exhausted(0) is None:
            request = prompts.summary_request(tracks)
            ask = [*messages, MessageRecord(role="user", content=request)]
            try:
                summary, _, _, _ = _ask(llm, ask, config, budget)
            except LLMError as exc:
                obs.note(f"model call failed: {exc}")
                attempt_end, replan = "llm_error", False
        else:
            replan = False
        attempts.append(
            AttemptRecord(
                index=index,
                messages=messages,
                turns=turns,
                detected=env.detected(),
                tracks=tracks,
                judgement=judgement,
                ground_truth=verdict,
                summary=summary if replan else None,
                end_reason=attempt_end,
                sim_time_s=env.sim_time(),
            )
        )
        end = attempt_end
        if not replan:
            break
    return EpisodeOutcome(
        attempts=attempts,
        end_reason=end,
        tokens=budget.tokens,
        turns=budget.turns,
        llm_s=budget.llm_s,
    )
