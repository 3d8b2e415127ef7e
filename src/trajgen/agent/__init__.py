"""The episode loop (the paper's Algorithm 1): model replies -> sandboxed code -> robot ->
tracked objects -> the model's verdict -> summary, reset and re-plan; one record per episode."""

from trajgen.agent.config import EpisodeConfig
from trajgen.agent.environment import SimEnvironment
from trajgen.agent.episode import (
    REFERENCE_JUDGE_REPLY,
    TABLE_JUDGE_LABEL,
    control_llm,
    episode_id,
    provenance,
    reference_llm,
    robot_facts,
    run_episode,
    table_judge_llm,
)
from trajgen.agent.loop import EpisodeOutcome, run_attempts
from trajgen.agent.observer import ConsoleObserver, EpisodeObserver, SilentObserver
from trajgen.agent.record import EpisodeRecord, load_record
from trajgen.agent.runner import SandboxJudge, SandboxRunner

__all__ = [
    "REFERENCE_JUDGE_REPLY",
    "TABLE_JUDGE_LABEL",
    "ConsoleObserver",
    "EpisodeConfig",
    "EpisodeObserver",
    "EpisodeOutcome",
    "EpisodeRecord",
    "SandboxJudge",
    "SandboxRunner",
    "SilentObserver",
    "SimEnvironment",
    "control_llm",
    "episode_id",
    "load_record",
    "provenance",
    "reference_llm",
    "robot_facts",
    "run_attempts",
    "run_episode",
    "table_judge_llm",
]
