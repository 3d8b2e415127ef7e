"""One row per finished episode: what the results database stores and reports read."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["FAILURE_CATEGORIES", "EpisodeRow"]

FAILURE_CATEGORIES = (
    "gripper_pose",
    "task_planning",
    "trajectory_function",
    "detection",
    "calibration",
    "non_executable",
    "budget_exhausted",
    "unclassifiable",
)
"""The paper's five failure modes plus two of ours; see trajgen.bench.failures for the rules."""


@dataclass(frozen=True)
class EpisodeRow:
    """One episode of an experiment.

    experiment: the experiment's name (a preset or a user's). variant: the name
    of the variant (backend + model, prompt variant, method, re-planning, ...)
    this episode belongs to. task_id, trial, seed: which scene.
    llm: "<provider>:<model>"; scripted_reference: True for the scripted
    reference policy (never mixed into a model's rows). method: "zero_shot" or
    a baseline. prompt_variant: a trajgen.prompts variant name. replanning:
    more than one attempt allowed. success_ground_truth: the task's check on
    the last attempt (None when the episode crashed). success_model: the
    model's own verdict (None when it never judged or was unclear).
    executable: no attempt ended as non-executable. failure_category: one of
    FAILURE_CATEGORIES for a failed episode, else None. end_reason: the
    record's. prompt_tokens / cached_tokens / completion_tokens: totals.
    cost_usd: estimate where a price is known, else None. wall_s: s.
    error_class: the exception class when the episode crashed, else None.
    git_commit / git_dirty: the code that ran. record_path / video_path:
    relative to the database's directory, or None. perception: how objects
    were perceived ("camera" = detect_object over the simulated camera,
    "ground-truth" = the simulator's true geometry, as the paper's CaP comparison);
    added after the first version, with a default, so older rows still load.
    llm_retries: HTTP retries over the episode's model calls (added later, default 0).
    vision, judge: the episode's image settings (trajgen.agent.config.VISION_MODES,
    JUDGE_MODES; added later, defaults the paper's). robot: the catalogue robot it ran on
    (trajgen.robots.catalog; added later, default "panda").
    """

    experiment: str
    variant: str
    task_id: str
    trial: int
    seed: int
    llm: str
    scripted_reference: bool
    method: str
    prompt_variant: str
    replanning: bool
    success_ground_truth: bool | None
    success_model: bool | None
    executable: bool
    failure_category: str | None
    end_reason: str
    attempts: int
    turns: int
    prompt_tokens: int
    cached_tokens: int
    completion_tokens: int
    cost_usd: float | None
    wall_s: float
    error_class: str | None
    git_commit: str | None
    git_dirty: bool | None
    record_path: str | None
    video_path: str | None
    perception: str = "camera"
    llm_retries: int = 0
    vision: str = "none"
    judge: str = "tracks"
    robot: str = "panda"
