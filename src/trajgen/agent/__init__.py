"""The episode loop (the paper's Algorithm 1) over protocols only: model replies ->
code run apart from the main process -> the environment's API -> tracked objects -> the
model's verdict -> summary, reset and re-plan; one record per episode. What it runs on
(world, robot, sandbox, backend, method) is assembled by trajgen.wiring."""

from trajgen.agent.config import BETWEEN_ATTEMPTS, LOOP_MODES, TRACK_MODES, EpisodeConfig
from trajgen.agent.loop import (
    EpisodeAbortedError,
    EpisodeOutcome,
    History,
    Models,
    Stage,
    run_attempts,
)
from trajgen.agent.observer import ConsoleObserver, EpisodeObserver, SilentObserver
from trajgen.agent.protocols import CodeRunner, Environment, LoopPrompts
from trajgen.agent.record import EpisodeRecord, RecordError, load_record
from trajgen.agent.runner import SandboxJudge, SandboxRunner
from trajgen.agent.spec import EpisodeSpec, SpecError

__all__ = [
    "BETWEEN_ATTEMPTS",
    "LOOP_MODES",
    "TRACK_MODES",
    "CodeRunner",
    "ConsoleObserver",
    "Environment",
    "EpisodeAbortedError",
    "EpisodeConfig",
    "EpisodeObserver",
    "EpisodeOutcome",
    "EpisodeRecord",
    "EpisodeSpec",
    "History",
    "LoopPrompts",
    "Models",
    "RecordError",
    "SandboxJudge",
    "SandboxRunner",
    "SilentObserver",
    "SpecError",
    "Stage",
    "load_record",
    "run_attempts",
]
