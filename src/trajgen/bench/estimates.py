"""What an experiment will cost before it runs: episodes, model requests and tokens per
backend, wall time at a concurrency (`trajgen bench --dry-run`).

The prompt's size is measured: the first two messages of each variant, rendered for its
robot and counted as trajgen.llm.tokens.estimate_tokens counts (about 4 characters a
token). The rest are the per-episode figures of EpisodeFigures, each with where it comes
from (measured from the results database's model episodes where it has some); every
allowed attempt is assumed used, so a variant with re-planning is an upper
bound. Wall time is the largest of three bounds: waiting for replies at the chosen
concurrency, the CPU of the episodes on the machine's cores, and each backend's default
requests and tokens per minute (trajgen.llm.providers; --rpm/--tpm change them). Images
sent to the model (--vision, --judge frames) are not counted.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cache

from trajgen.bench.experiment import Experiment, Variant
from trajgen.bench.rows import EpisodeRow, not_run
from trajgen.cpus import usable_cpus
from trajgen.llm import PROVIDERS, parse_spec
from trajgen.llm.tokens import estimate_tokens
from trajgen.prompts import get_variant
from trajgen.tasks import TASKS
from trajgen.wiring import spec_kind
from trajgen.wiring.methods import get_method
from trajgen.wiring.preview import declared_facts

__all__ = ["BackendEstimate", "EpisodeFigures", "Estimate", "estimate"]


JUDGE_REPLY_TOKENS = 100
"""Completion tokens of a success-detection reply (a few sentences and one call)."""


@dataclass(frozen=True)
class EpisodeFigures:
    """Per-episode figures the estimate multiplies out.

    turns_per_attempt: model replies per attempt; turn_s: s per reply (both the figures
    of the paper-sized sweep in docs/benchmarks.md: ~4 turns of ~10 s). cpu_s: s of CPU
    per episode (a reference episode without video, measured by benchmarks/episode.py: 1.1-1.2 s in
    its process plus 0.27 s in its sandbox workers). reply_tokens, feedback_tokens:
    tokens of one reply and of the message that answers it; judge_tokens: the
    success-detection message (its track table); summary_tokens: a re-plan's summary.
    These four are assumptions. from_rows measures turns_per_attempt, turn_s (the
    episode's wall time per reply, simulation included) and reply_tokens from the model
    episodes a results database holds, where it holds some."""

    turns_per_attempt: float = 4.0
    turn_s: float = 10.0
    cpu_s: float = 1.4
    reply_tokens: int = 600
    feedback_tokens: int = 200
    judge_tokens: int = 1500
    summary_tokens: int = 300
    measured_from: int = 0

    @classmethod
    def from_rows(cls, rows: Sequence[EpisodeRow]) -> EpisodeFigures:
        """The figures measured from stored model episodes where there are any (turns per
        attempt, wall s per turn, completion tokens per turn; the rest as assumed);
        measured_from: how many episodes they come from (0: all assumed)."""
        ran = [r for r in rows if not r.scripted_reference and not not_run(r) and r.turns]
        if not ran:
            return cls()
        turns = sum(r.turns for r in ran)
        return cls(
            turns_per_attempt=round(turns / sum(max(1, r.attempts) for r in ran), 2),
            turn_s=round(sum(r.wall_s for r in ran) / turns, 2),
            reply_tokens=round(sum(r.completion_tokens for r in ran) / turns),
            measured_from=len(ran),
        )


@dataclass(frozen=True)
class BackendEstimate:
    """One backend's share: episodes, requests, prompt and completion tokens, and the
    minutes its default rate limits need for them (None: no limit known)."""

    backend: str
    episodes: int
    requests: int
    prompt_tokens: int
    completion_tokens: int
    limit_min: float | None

    def as_json(self) -> dict[str, object]:
        return {
            "backend": self.backend,
            "episodes": self.episodes,
            "requests": self.requests,
            "prompt_tokens": self.prompt_tokens,
            "completion_tokens": self.completion_tokens,
            "rate_limit_minutes": None if self.limit_min is None else round(self.limit_min, 1),
        }


@dataclass(frozen=True)
class Estimate:
    """The whole experiment: episodes, per backend, the bounds on wall time (h) and the
    concurrency (episodes at once) and cores they assume."""

    episodes: int
    backends: tuple[BackendEstimate, ...]
    concurrency: int
    cores: int
    waiting_h: float
    cpu_h: float
    rate_limit_h: float
    figures: EpisodeFigures

    @property
    def wall_h(self) -> float:
        return max(self.waiting_h, self.cpu_h, self.rate_limit_h)

    def as_json(self) -> dict[str, object]:
        return {
            "episodes": self.episodes,
            "backends": [b.as_json() for b in self.backends],
            "concurrency": self.concurrency,
            "cores": self.cores,
            "wall_h": round(self.wall_h, 2),
            "bounds_h": {
                "waiting_for_replies": round(self.waiting_h, 2),
                "cpu": round(self.cpu_h, 2),
                "rate_limits": round(self.rate_limit_h, 2),
            },
            "assumed": {
                "turns_per_attempt": self.figures.turns_per_attempt,
                "s_per_turn": self.figures.turn_s,
                "cpu_s_per_episode": self.figures.cpu_s,
                "reply_tokens": self.figures.reply_tokens,
                "feedback_tokens": self.figures.feedback_tokens,
                "judge_tokens": self.figures.judge_tokens,
                "all_attempts_used": True,
                "measured_from_episodes": self.figures.measured_from,
            },
        }


@cache
@cache
def _prompt_tokens(method: str, prompt_variant: str, robot: str, instruction: str) -> int:
    """Tokens of a variant's first two messages (system prompt and instruction)."""
    prompts = get_method(method).prompts(get_variant(prompt_variant), declared_facts(robot))
    return estimate_tokens(prompts.system()) + estimate_tokens(
        prompts.instruction(instruction, None)
    )


def _episode(v: Variant, task_id: str, f: EpisodeFigures) -> tuple[float, float, float]:
    """(requests, prompt tokens, completion tokens) of one episode, every attempt used."""
    n = f.turns_per_attempt
    turn = f.reply_tokens + f.feedback_tokens
    first = _prompt_tokens(v.method, v.prompt_variant, v.robot, TASKS[task_id].instruction)
    # request i of an attempt re-sends the prompt and the i earlier turns
    planning = n * first + turn * n * (n - 1) / 2
    a = v.max_attempts
    replans = a - 1
    judged = get_method(v.method).success_detection  # CaP, as the paper ran it: no judge
    summary = replans * (first + turn * n + f.summary_tokens)
    requests = a * (n + judged) + replans
    prompt = a * (planning + judged * f.judge_tokens) + summary
    completion = a * (n * f.reply_tokens + judged * JUDGE_REPLY_TOKENS) + replans * f.summary_tokens
    return requests, prompt, completion


def _limit_minutes(backend: str, requests: float, tokens: float) -> float | None:
    provider = PROVIDERS.get(parse_spec(backend).provider)
    if provider is None or provider.limits.unlimited:
        return None
    limits = provider.limits
    bounds = [
        requests / limits.requests_per_minute if limits.requests_per_minute else 0.0,
        tokens / limits.tokens_per_minute if limits.tokens_per_minute else 0.0,
    ]
    return max(bounds)


def estimate(
    experiment: Experiment,
    *,
    concurrency: int,
    cores: int | None = None,
    figures: EpisodeFigures | None = None,
) -> Estimate:
    """The estimate of experiment's runnable episodes at `concurrency` episodes at once
    on `cores` cores (default: this machine's)."""
    f = figures or EpisodeFigures()
    cores = cores or usable_cpus()
    totals: Mapping[str, list[float]] = defaultdict(lambda: [0, 0.0, 0.0, 0.0])
    waiting_s = 0.0
    episodes = experiment.episodes()
    for spec in episodes:
        v = spec.variant
        if spec_kind(v.llm) != "model":
            continue
        requests, prompt, completion = _episode(v, spec.task_id, f)
        t = totals[parse_spec(v.llm).text]
        t[0] += 1
        t[1] += requests
        t[2] += prompt
        t[3] += completion
        waiting_s += v.max_attempts * f.turns_per_attempt * f.turn_s
    backends = tuple(
        BackendEstimate(
            name,
            int(t[0]),
            round(t[1]),
            round(t[2]),
            round(t[3]),
            _limit_minutes(name, t[1], t[2] + t[3]),
        )
        for name, t in totals.items()
    )
    limit_min = max((b.limit_min or 0.0 for b in backends), default=0.0)
    return Estimate(
        episodes=len(episodes),
        backends=backends,
        concurrency=concurrency,
        cores=cores,
        waiting_h=waiting_s / max(1, concurrency) / 3600,
        cpu_h=len(episodes) * f.cpu_s / cores / 3600,
        rate_limit_h=limit_min / 60,
        figures=f,
    )
