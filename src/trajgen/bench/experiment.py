"""An experiment: tasks x trials x variants, expanded into one BenchEpisode per episode,
each of which is an EpisodeSpec (the variant's fields over the run's base spec)."""

from __future__ import annotations

import hashlib
import re
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Any

from trajgen.agent.config import (
    PERCEPTION_MODES,
    VIDEO_POLICIES,
)
from trajgen.agent.spec import EpisodeSpec
from trajgen.errors import InvalidValueError, one_of
from trajgen.llm import parse_spec

__all__ = [
    "DEFAULT_ATTEMPTS",
    "EPISODE_FIELDS",
    "PAPER_PROTOCOL",
    "PERCEPTION_MODES",
    "VARIANT_FIELDS",
    "VIDEO_POLICIES",
    "BenchEpisode",
    "Experiment",
    "Figure",
    "Variant",
    "episode_key",
    "paper_protocol",
    "with_settings",
]

DEFAULT_ATTEMPTS = 3
"""Attempts per episode with re-planning on (the first plus two re-plans)."""

PAPER_PROTOCOL: dict[str, str] = {
    "loop": "paper",
    "track": "paper",
    "between_attempts": "arm-home",
}
"""The Variant fields of the paper's protocol (the authors' loop, their judge's table,
the arm sent home between attempts); every preset sets them (paper_protocol). A
Variant's own defaults are this project's loop, dense table and scene reset, which every
row stored before these fields existed ran with."""


@dataclass(frozen=True)
class Variant:
    """One column of an experiment: everything that changes how the model is run.

    llm: a backend spec ("reference", "openai:gpt-4o", "ollama:llama3.1", ...).
    prompt_variant: a key of trajgen.prompts.VARIANTS (it sets the output and gripper
    modes too). method: a key of trajgen.wiring.METHODS. replanning: more than
    one attempt (max_attempts = attempts) or exactly one. perception: one of
    trajgen.agent.config.PERCEPTION_MODES (how detect_object, and the baseline's object
    queries, measure objects). vision, judge: one of trajgen.agent.config.VISION_MODES /
    JUDGE_MODES (images for planning; what the success judge sees). robot: the catalogue
    robot (trajgen.robots.catalog.ROBOTS) the episodes run on. label: a short name for
    tables; the variant's identity is `name`.
    """

    llm: str = "reference"
    prompt_variant: str = "main"
    method: str = "zero_shot"
    replanning: bool = True
    perception: str = "camera"
    attempts: int = DEFAULT_ATTEMPTS
    label: str = ""
    vision: str = "none"
    judge: str = "tracks"
    robot: str = "panda"
    loop: str = "trajgen"
    track: str = "dense"
    between_attempts: str = "scene-reset"
    settings: tuple[tuple[str, Any], ...] = ()

    def __post_init__(self) -> None:
        if self.attempts < 1:
            raise InvalidValueError(f"attempts must be >= 1; got {self.attempts}")
        names = [k for k, _ in self.settings]
        own = [k for k in names if k in VARIANT_FIELDS or k in EPISODE_FIELDS]
        if own:
            raise InvalidValueError(
                f"variant settings {own} are the variant's own fields or each episode's; "
                "settings are other spec fields"
            )
        EpisodeSpec.from_fields(task="_", **self.fields())  # SpecError naming the field

    @property
    def max_attempts(self) -> int:
        return self.attempts if self.replanning else 1

    @property
    def name(self) -> str:
        """The variant's identity in the database: every field that changes a result."""
        replan = f"replan{self.max_attempts}" if self.replanning else "noreplan"
        llm = parse_spec(self.llm).text
        name = f"{llm}|{self.prompt_variant}|{self.method}|{replan}|{self.perception}"
        # the paper's settings add nothing, so names (and stored rows) from before stay valid
        name += "" if self.vision == "none" else f"|vision={self.vision}"
        name += "" if self.judge == "tracks" else f"|judge={self.judge}"
        name += "" if self.robot == "panda" else f"|robot={self.robot}"
        name += "" if self.loop == "trajgen" else f"|loop={self.loop}"
        name += "" if self.track == "dense" else f"|track={self.track}"
        # with one attempt nothing happens between attempts: the same episode either way
        if self.max_attempts > 1 and self.between_attempts != "scene-reset":
            name += f"|between={self.between_attempts}"
        for key, value in sorted(self.settings):
            shown = ",".join(value) if isinstance(value, tuple) else value
            name += f"|{key}={shown}"
        return name

    @property
    def slug(self) -> str:
        """A directory name for the variant's artifacts (readable part + hash of the name)."""
        readable = re.sub(r"[^A-Za-z0-9._-]+", "_", self.name)[:80]
        digest = hashlib.sha256(self.name.encode()).hexdigest()[:8]
        return f"{readable}-{digest}"

    def fields(self) -> dict[str, Any]:
        """The variant as EpisodeSpec leaf fields: what it sets over a run's base spec."""
        return {
            "llm": self.llm, "prompt_variant": self.prompt_variant, "method": self.method,
            "max_attempts": self.max_attempts, "perception": self.perception,
            "vision": self.vision, "judge": self.judge, "robot": self.robot, "loop": self.loop,
            "track": self.track, "between_attempts": self.between_attempts,
            **dict(self.settings),
        }  # fmt: skip


VARIANT_FIELDS = (
    "llm", "prompt_variant", "method", "max_attempts", "perception", "vision", "judge",
    "robot", "loop", "track", "between_attempts",
)  # fmt: skip
"""The EpisodeSpec fields a Variant sets itself (Variant.fields)."""
EPISODE_FIELDS = ("task", "instruction", "scene", "scene_from", "trial", "seed", "video")
"""The EpisodeSpec fields each episode of an experiment sets (BenchEpisode.spec)."""


def with_settings(exp: Experiment, settings: tuple[tuple[str, Any], ...]) -> Experiment:
    """exp with settings added to every variant (the figures and task lists follow the
    variants' new names)."""
    if not settings:
        return exp
    renamed = {v.name: replace(v, settings=(*v.settings, *settings)) for v in exp.variants}
    new = {old: v.name for old, v in renamed.items()}
    return replace(
        exp,
        variants=tuple(renamed.values()),
        tasks_of=tuple((new[n], t) for n, t in exp.tasks_of),
        figures=tuple(replace(f, variants=tuple(new[n] for n in f.variants)) for f in exp.figures),
    )


def paper_protocol(variant: Variant) -> Variant:
    """variant with the paper's loop, track and between-attempts modes (PAPER_PROTOCOL)."""
    return replace(
        variant,
        loop=PAPER_PROTOCOL["loop"],
        track=PAPER_PROTOCOL["track"],
        between_attempts=PAPER_PROTOCOL["between_attempts"],
    )


@dataclass(frozen=True)
class Figure:
    """One of the paper's figures inside a combined experiment (preset "paper"): its
    preset's name, the variants (by name) and tasks it reads. Episodes whose settings two
    figures share are stored once and read by both."""

    name: str
    variants: tuple[str, ...]
    task_ids: tuple[str, ...]
    paper: str = ""


@dataclass(frozen=True)
class BenchEpisode:
    """One episode of an experiment: which experiment and variant, which scene, which
    video policy (trajgen.agent.config.VIDEO_POLICIES).

    The scene is episode_rng(task_id, trial, seed): the same for every variant, and the
    one `trajgen run --task T --trial N --seed S` shows.
    """

    experiment: str
    variant: Variant
    task_id: str
    trial: int
    seed: int
    video: str = "none"

    @property
    def key(self) -> tuple[str, str, str, int, int]:
        return episode_key(self.experiment, self.variant.name, self.task_id, self.trial, self.seed)

    def spec(self, base: EpisodeSpec | None = None) -> EpisodeSpec:
        """This episode's EpisodeSpec: the variant's fields, the task, trial, seed and video
        over base (a run's shared settings: endpoint, cache, call limits, segmenter; default
        every default), its output the variant's folder of the experiment."""
        return EpisodeSpec.from_fields(
            base,
            task=self.task_id,
            instruction=None,
            scene=None,
            scene_from=None,
            trial=self.trial,
            seed=self.seed,
            video=self.video,
            **self.variant.fields(),
        )


def episode_key(
    experiment: str, variant: str, task_id: str, trial: int, seed: int
) -> tuple[str, str, str, int, int]:
    """The unique key of an episode in the results database."""
    return (experiment, variant, task_id, trial, seed)


@dataclass(frozen=True)
class Experiment:
    """tasks x trials x variants. name: the experiment's key in the database.

    task_ids: registered task ids, in order. missing_tasks: tasks the experiment asks
    for that are not implemented (shown, never dropped silently). missing_methods:
    methods named by variants that are not registered; those variants are not run.
    seed: the experiment seed (scenes are episode_rng(task, trial, seed)).
    tasks_of: (variant name, its task ids) for variants that run only some of task_ids
    (a combined experiment's figures use different tasks); a variant not listed runs
    them all. figures: the paper's figures the experiment holds (preset "paper").
    notes: what a reader of its results must know (e.g. attempts set by --attempts).
    """

    name: str
    task_ids: tuple[str, ...]
    trials: int
    variants: tuple[Variant, ...]
    seed: int = 0
    missing_tasks: tuple[str, ...] = ()
    missing_methods: tuple[str, ...] = ()
    description: str = ""
    video: str = "none"
    notes: tuple[str, ...] = field(default_factory=tuple)
    tasks_of: tuple[tuple[str, tuple[str, ...]], ...] = ()
    figures: tuple[Figure, ...] = ()

    def __post_init__(self) -> None:
        if self.trials < 1:
            raise InvalidValueError(f"trials must be >= 1; got {self.trials}")
        names = [v.name for v in self.variants]
        if len(set(names)) != len(names):
            raise InvalidValueError(f"two variants of {self.name!r} are the same: {names}")
        one_of("video policy", self.video, VIDEO_POLICIES)
        if not self.name or "/" in self.name:
            raise InvalidValueError(
                f"an experiment name is non-empty without '/'; got {self.name!r}"
            )
        unknown = [v for v, _ in self.tasks_of if v not in names]
        if unknown:
            raise InvalidValueError(f"tasks_of names variants {unknown} not in {self.name!r}")

    def tasks_for(self, variant: Variant) -> tuple[str, ...]:
        """The task ids variant runs (all task_ids unless tasks_of narrows them)."""
        narrowed = dict(self.tasks_of).get(variant.name)
        return self.task_ids if narrowed is None else narrowed

    @property
    def runnable_variants(self) -> tuple[Variant, ...]:
        return tuple(v for v in self.variants if v.method not in self.missing_methods)

    def episodes(self) -> list[BenchEpisode]:
        """Every episode, trial-major so a partial run covers all tasks evenly."""
        return [
            BenchEpisode(self.name, v, task_id, trial, self.seed, self.video)
            for trial in range(self.trials)
            for task_id in self.task_ids
            for v in self.runnable_variants
            if task_id in self.tasks_for(v)
        ]


def unique(items: Sequence[str]) -> tuple[str, ...]:
    """items without repeats, first occurrence kept."""
    return tuple(dict.fromkeys(items))
