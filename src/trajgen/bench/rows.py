"""One row per finished episode: what the results database stores and reports read."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["FAILURE_CATEGORIES", "EpisodeRow", "allowed_attempts", "not_run", "success_within"]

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
"""The paper's five failure modes plus ours, assigned by trajgen.bench.failures's rules
(the paper's were assigned by people watching the episodes: the shares are not comparable)."""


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
    (trajgen.robots.catalog; added later, default "panda"). attempt_truths: the ground
    truth of each attempt in order, one character each ("T" success, "F" failure, "-" no
    check); max_attempts: the attempts the variant allowed; loop, track, between_attempts:
    the episode's modes (trajgen.agent.config). These five were added later: older rows
    load with "" and 0 (not stored) and the modes they ran with (trajgen, dense,
    scene-reset). stills_path: the folder of the episode's stills (trajgen.environments.stills,
    relative to the database's directory; added later, None in older rows and for an
    episode that kept none).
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
    attempt_truths: str = ""
    max_attempts: int = 0
    loop: str = "trajgen"
    track: str = "dense"
    between_attempts: str = "scene-reset"
    stills_path: str | None = None


def not_run(row: EpisodeRow) -> bool:
    """The episode ended before the model answered once (its backend unreachable, or the
    harness crashed first): not run, rather than a failure of the model."""
    return row.turns == 0 and (row.end_reason == "llm_error" or row.error_class is not None)


def allowed_attempts(row: EpisodeRow) -> int:
    """The attempts the row's variant allowed (for rows stored before max_attempts, what
    its name says: replanN, or 1)."""
    if row.max_attempts:
        return row.max_attempts
    for part in row.variant.split("|"):
        if part.startswith("replan") and part[6:].isdigit():
            return int(part[6:])
    return 1


def success_within(row: EpisodeRow, k: int) -> bool | None:
    """Whether the episode succeeded had it been allowed only k attempts: the ground truth
    of attempt min(k, attempts used); k = 1 is the first-try result. None where it is not
    known (no check, or an older row that re-planned and kept only its last verdict)."""
    truths = row.attempt_truths
    if not truths:
        if row.attempts <= 1 or k >= row.attempts:
            return row.success_ground_truth
        return None
    return {"T": True, "F": False}.get(truths[min(k, len(truths)) - 1])
