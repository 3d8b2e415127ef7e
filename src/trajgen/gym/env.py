"""TrajgenEnv: one trajgen episode as a Gymnasium environment with text actions.

The observation is the conversation the loop would send a model (trajgen.gym.observation),
the action is the model's reply, and step() runs it through the same loop as `trajgen
run` (sandbox, safety checks, perception, judge): the episode runs unchanged in a thread
(trajgen.gym.handover) and step() returns when it next asks the policy or ends. The
reward is the ground truth's success at the end (1.0 or 0.0).
"""

from __future__ import annotations

import weakref
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

from trajgen.agent import EpisodeConfig, EpisodeSpec
from trajgen.agent.replies import REPLY_LIMITS
from trajgen.agent.spec import ModelSpec
from trajgen.bench.failures import classify_failure
from trajgen.errors import HarnessError, InvalidValueError, UsageError
from trajgen.gym.handover import (
    Ended,
    EpisodeThread,
    Failed,
    Handover,
    HandoverTimeoutError,
    PolicyLLM,
    Request,
    Stopped,
    policy_identity,
)
from trajgen.gym.observation import (
    CHARSET,
    OBSERVATION_CHARSET,
    OBSERVATION_MAX_CHARS,
    conversation_text,
    image_array,
)
from trajgen.llm import Message
from trajgen.robots.catalog import ROBOTS
from trajgen.tasks import episode_rng
from trajgen.wiring import assemble, goal_task, new_run_id, record_name

__all__ = ["BUDGET_ENDS", "GRACE_S", "MODEL_CALL_FIELDS", "EpisodeOverError", "TrajgenEnv"]

GRACE_S = 300.0
"""s an environment waits for its episode beyond the episode's remaining time budget (the
simulator and the video, which that budget does not count, run within it) before it stops
the episode and raises HandoverTimeoutError; also the longest it waits for a stopped
episode to end."""

BUDGET_ENDS = frozenset({"budget_turns", "budget_tokens", "budget_model_time"})
"""End reasons that truncate an episode (a budget ended it); every other end terminates it."""

MODEL_CALL_FIELDS = tuple(n for n in ModelSpec.model_fields if n != "llm")
"""Spec fields of how trajgen calls a model; an environment calls none (its policy
answers), so it refuses them set."""

_GOAL_FIELDS = {"task", "instruction", "scene", "scene_from"}


class EpisodeOverError(UsageError):
    """step() without a running episode (before reset, after the end, after close)."""


def environment_spec(spec: EpisodeSpec | Path | str | None, fields: dict[str, Any]) -> EpisodeSpec:
    """The EpisodeSpec of an environment's keyword arguments: spec (a spec, or a spec
    file) with the fields replaced (their names as trajgen.run takes them; a goal field
    replaces the spec's whole goal). InvalidValueError for what an environment cannot run:
    a field of how a model is called, a real robot, a scene without a task or instruction."""
    base = EpisodeSpec.load(Path(spec)) if isinstance(spec, str | Path) else spec
    if base is not None and _GOAL_FIELDS & set(fields):
        fields = {name: None for name in _GOAL_FIELDS} | fields
    the_spec = EpisodeSpec.from_names(base, **fields)
    defaults = ModelSpec()
    given = [n for n in MODEL_CALL_FIELDS if getattr(the_spec.model, n) != getattr(defaults, n)]
    if given:
        raise InvalidValueError(
            f"an environment calls no model (the policy that calls step() answers), so "
            f"{', '.join(given)} cannot apply: leave {'them' if len(given) > 1 else 'it'} "
            "unset. llm= names the policy in the records (e.g. llm='vllm:qwen2.5-7b'); a "
            "response cache is the policy's own (trajgen.llm.CachedLLM around it)"
        )
    robot = ROBOTS[the_spec.config.robot]
    if robot.runs != "simulation" or the_spec.real.robot_host or the_spec.real.camera:
        sims = [n for n, e in ROBOTS.items() if e.runs == "simulation"]
        raise InvalidValueError(
            f"an environment runs a seeded simulated scene; robot {robot.name!r} (with "
            f"robot_host and camera) is not one. Valid robots: {', '.join(sims)}"
        )
    goal = the_spec.goal
    if goal.task is None and goal.instruction is None:
        raise InvalidValueError(
            "an environment's episode needs task= (see `trajgen tasks`) or instruction= "
            "with scene= or scene_from=; a scene alone is a chat's"
        )
    return the_spec


def _image_side(config: EpisodeConfig) -> int | None:
    """px of the square each observation image is placed in (None: no images are sent)."""
    sizes = [config.vision_size] * (config.vision != "none")
    sizes += [config.judge_size] * (config.judge != "tracks")
    return max(sizes) if sizes else None


class _Running:
    """What an environment must stop when it is closed or collected."""

    def __init__(self) -> None:
        self.episodes = EpisodeThread()
        self.handover: Handover | None = None

    def shutdown(self) -> None:
        if self.handover is not None:
            self.handover.cancel()
        self.episodes.stop(timeout_s=5.0)


class TrajgenEnv(gymnasium.Env[Any, str]):
    """One trajgen episode per reset(), driven by the replies step() is given.

    Keyword arguments are EpisodeSpec fields (as trajgen.run takes them: task=,
    instruction=, scene=, scene_from=, seed=, max_attempts=, vision=, out_dir=,
    keep_files=, video=, ...) or spec= (a spec or spec file they replace fields of). llm=
    names the policy in the records (default "gym:policy", a model; "reference" for
    replies of the scripted reference, labelled as such); nothing is called.

    Observation: the conversation's text view (a str in a Text space); with images on
    (vision, or a judge that sees frames) a dict of it ("text") and the images
    ("images", (S, S, 3) uint8 each, S the largest image size). Action: the reply (str).
    reset(seed=s): the scene of seed s (the spec's trial); reset() the spec's seed the
    first time, then seeds drawn from the environment's generator. info: phase ("plan",
    "judge" or "summary"), attempt, request, messages (exactly what a model would be
    sent), params, trial, seed; at the end phase "ended", messages with the last reply,
    success (ground truth), verdict (the model's), end_reason, failure and failure_rule,
    record_path and record.
    """

    metadata: dict[str, Any] = {"render_modes": []}  # noqa: RUF012 (Gymnasium's class attribute)

    def __init__(
        self,
        render_mode: str | None = None,
        *,
        spec: EpisodeSpec | Path | str | None = None,
        **fields: Any,
    ) -> None:
        if render_mode is not None:
            raise InvalidValueError(
                f"render_mode {render_mode!r}: this environment renders nothing (valid: None); "
                "its record and video are written as the spec's output says"
            )
        self.episode_spec = environment_spec(spec, fields)
        config = self.episode_spec.config
        self._task = goal_task(self.episode_spec.goal)
        self._identity = policy_identity(self.episode_spec.model.llm, self._task, config.method)
        self.action_space = spaces.Text(
            max_length=REPLY_LIMITS.reply_chars, min_length=0, charset=CHARSET
        )
        text = spaces.Text(
            max_length=OBSERVATION_MAX_CHARS, min_length=1, charset=OBSERVATION_CHARSET
        )
        self._side = _image_side(config)
        if self._side is None:
            self.observation_space: spaces.Space[Any] = text
        else:
            frame = spaces.Box(0, 255, (self._side, self._side, 3), np.uint8)
            self.observation_space = spaces.Dict(
                {"text": text, "images": spaces.Sequence(frame, stack=False)}
            )
        self._running = _Running()
        self._finalizer = weakref.finalize(self, self._running.shutdown)
        self._asked: Request | None = None
        self._seed = self.episode_spec.goal.seed

    # --- Gymnasium's API ----------------------------------------------------------------
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        if options:
            raise InvalidValueError(
                f"reset takes no options (got {', '.join(map(str, options))}); the episode "
                "is set by the environment's keyword arguments"
            )
        if seed is None and self._np_random is None:
            seed = self.episode_spec.goal.seed  # the spec's own episode comes first
        super().reset(seed=seed)
        seed = int(self.np_random.integers(0, 2**31 - 1)) if seed is None else int(seed)
        self._stop_episode()
        spec = self.episode_spec.with_fields(seed=seed)
        handover = Handover(spec.config.max_model_s)
        parts = assemble(
            spec,
            task=self._task,
            llm=PolicyLLM(self._identity, handover, "plan"),
            judge_llm=PolicyLLM(self._identity, handover, "judge"),
        )
        run_id = new_run_id()
        path = None
        if parts.spec.output.keep_files:
            g = parts.spec.goal
            name = record_name(self._task.id, g.trial, g.seed, parts.spec.config.robot, run_id)
            path = parts.spec.output.out_dir / f"{name}.json"
        self._running.handover, self._seed = handover, seed
        self._running.episodes.submit(parts, handover, run_id, path)
        event = self._next(handover)
        if not isinstance(event, Request):
            raise HarnessError(f"the episode ended before it asked the policy anything ({event})")
        self._asked = event
        return self._observe(event.messages), self._info(event)

    def step(self, action: str) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        handover, asked = self._running.handover, self._asked
        if handover is None or asked is None:
            raise EpisodeOverError("no episode is running: call reset() (again) first")
        if not isinstance(action, str):
            raise InvalidValueError(
                f"the action is the policy's reply as text (a str); got {type(action).__name__}"
            )
        handover.answer(action)
        event = self._next(handover)
        if isinstance(event, Request):
            self._asked = event
            return self._observe(event.messages), 0.0, False, False, self._info(event)
        self._asked = None
        self._running.handover = None
        if not isinstance(event, Ended):
            raise HarnessError(f"the episode stopped unasked ({event})")
        record = event.record
        final = (*asked.messages, Message("assistant", action))
        truncated = event.policy_timed_out or record.end_reason in BUDGET_ENDS
        reward = 1.0 if record.success_ground_truth else 0.0
        info = self._info(asked) | self._end_info(event) | {"messages": final}
        return self._observe(final), reward, not truncated, truncated, info

    def close(self) -> None:
        self._stop_episode()
        if not self._running.episodes.stop(GRACE_S):
            raise HandoverTimeoutError(f"the episode thread did not end within {GRACE_S:.0f} s")
        super().close()

    # --- the pieces -----------------------------------------------------------------------
    def _next(self, handover: Handover) -> Request | Ended | Stopped:
        """The episode's next event, bounded; its error raised (Failed)."""
        try:
            event = handover.next_event(handover.remaining_s() + GRACE_S)
        except HandoverTimeoutError:
            self._stop_episode()
            raise
        if isinstance(event, Failed):
            self._asked, self._running.handover = None, None
            raise event.error
        return event

    def _stop_episode(self) -> None:
        """Interrupt the running episode (its record says so) and wait until it ended."""
        handover, self._running.handover, self._asked = self._running.handover, None, None
        if handover is None:
            return
        handover.cancel()
        while True:  # each wait bounded; the stopped episode sends no further request
            event = handover.next_event(GRACE_S)
            if isinstance(event, Ended | Failed | Stopped):
                return

    def _observe(self, messages: tuple[Message, ...]) -> Any:
        text, images = conversation_text(messages)
        if self._side is None:
            return text
        return {"text": text, "images": tuple(image_array(i, self._side) for i in images)}

    def _info(self, asked: Request) -> dict[str, Any]:
        return {
            "phase": asked.phase,
            "attempt": asked.attempt,
            "request": asked.index,
            "messages": asked.messages,
            "params": asked.params,
            "trial": self.episode_spec.goal.trial,
            "seed": self._seed,
        }

    def _end_info(self, ended: Ended) -> dict[str, Any]:
        record = ended.record
        scene = None
        if self._task.check is not None:
            scene = self._task.build_scene(episode_rng(self._task.id, record.trial, record.seed))
        failure = classify_failure(record, scene)
        return {
            "phase": "ended",
            "success": record.success_ground_truth,
            "verdict": record.success_model,
            "end_reason": record.end_reason,
            "failure": failure.category,
            "failure_rule": failure.rule,
            "record_path": None if ended.record_path is None else str(ended.record_path),
            "record": record,
        }
