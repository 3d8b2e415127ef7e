"""How the options of `trajgen bench` become an experiment and the run's settings: the
variants a preset or tasks x trials x backends make, the settings every episode of a run
shares, and the checks of what the options combine. The command itself (its checks
before anything runs, the console, the exit codes) is trajgen.cli.bench."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from trajgen.agent.spec import EpisodeSpec
from trajgen.bench.experiment import (
    EPISODE_FIELDS,
    VARIANT_FIELDS,
    Experiment,
    Variant,
    with_settings,
)
from trajgen.bench.presets import build_experiment, select_tasks
from trajgen.bench.runner import RunSettings
from trajgen.errors import InvalidValueError
from trajgen.llm import LLMConfigError, parse_spec
from trajgen.llm.providers import model_image_support
from trajgen.wiring import spec_kind

__all__ = [
    "BENCH_VIDEO",
    "DEFAULT_TRIALS",
    "RUN_FIELDS",
    "check_variant_images",
    "make_experiment",
    "run_settings",
]

DEFAULT_TRIALS = 5


def _split(values: Sequence[str]) -> list[str]:
    return [p.strip() for v in values for p in v.split(",") if p.strip()]


RUN_FIELDS = (
    "base_url", "cache", "cache_mode", "timeout_s", "max_concurrent", "requests_per_minute",
    "tokens_per_minute", "max_retries", "detector", "weights", "robot_host",
)  # fmt: skip
"""The spec fields every episode of a run shares (RunSettings), set once for the run."""
BENCH_VIDEO = "failures"
"""bench's video policy unless --video is given: every episode recorded, a success's
video dropped (the spec's own default, all, keeps every video)."""


def _refuse_what_presets_set(preset: str, fields: Mapping[str, Any]) -> None:
    """ValueError naming the options a preset sets itself, when any of them is given."""

    def flags(*names: str) -> list[str]:
        return [f"--{n.replace('_', '-')}" for n in names if n in fields]

    if images := flags("vision", "judge"):
        raise InvalidValueError(
            f"preset {preset!r} sets its own image settings; {', '.join(images)} are for runs "
            "without a preset (see the vision-planning and vision-judging presets)"
        )
    if flags("perception"):
        raise InvalidValueError(
            f"preset {preset!r} sets its own perception; --perception is for runs without a preset"
        )
    if given := flags("prompt_variant", "method"):
        raise InvalidValueError(
            f"preset {preset!r} sets its own prompt variants and methods; {', '.join(given)} "
            f"{'is' if len(given) == 1 else 'are'} for runs without a preset"
        )
    if given := flags("loop", "track", "between_attempts"):
        raise InvalidValueError(
            f"preset {preset!r} runs the paper's protocol (loop paper, track paper, between "
            f"attempts arm-home); {', '.join(given)} {'is' if len(given) == 1 else 'are'} for "
            "runs without a preset"
        )


def make_experiment(
    fields: Mapping[str, Any],
    *,
    tasks: str,
    trials: int | None,
    llms: Sequence[str],
    preset: str | None,
    experiment: str | None,
) -> Experiment:
    """The experiment the options describe: a preset (its protocol, attempts and robot
    unless --max-attempts / --robot override them), or tasks x trials x llms (attempts
    default 1, robot panda, the spec's defaults for the rest). fields: the EpisodeSpec
    fields given; those that are neither a variant's own, each episode's nor the run's
    become every variant's settings. ValueError / KeyError say what contradicts what and
    name the valid values."""
    specs = _split(llms)
    attempts = fields.get("max_attempts")
    seed, video = fields.get("seed", 0), fields.get("video", BENCH_VIDEO)
    settings = tuple(
        (k, v)
        for k, v in fields.items()
        if k not in VARIANT_FIELDS and k not in EPISODE_FIELDS and k not in RUN_FIELDS
    )
    if attempts is not None and attempts < 1:
        raise InvalidValueError(
            f"--attempts must be 1 or more (1 = first try, no re-planning); got {attempts}"
        )
    if preset is not None:
        _refuse_what_presets_set(preset, fields)
        subset = None if tasks == "all" else select_tasks(tasks)
        exp = build_experiment(
            preset,
            llms=specs,
            trials=trials,
            seed=seed,
            name=experiment,
            video=video,
            tasks=subset,
            attempts=attempts,
            robot=fields.get("robot"),
        )
        return with_settings(exp, settings)
    n = 1 if attempts is None else attempts
    own = {k: fields[k] for k in VARIANT_FIELDS if k in fields and k not in ("llm", "max_attempts")}
    variants = tuple(
        Variant(llm=s, replanning=n > 1, attempts=n, settings=settings, **own)
        for s in specs or ["reference"]
    )
    return Experiment(
        name=experiment or "sweep",
        task_ids=select_tasks(tasks),
        trials=DEFAULT_TRIALS if trials is None else trials,
        variants=variants,
        seed=seed,
        video=video,
    )


def run_settings(fields: Mapping[str, Any]) -> RunSettings:
    """The RunSettings of the run fields given (RUN_FIELDS); SpecError for a value the
    spec refuses."""
    given = {k: fields[k] for k in RUN_FIELDS if k in fields}
    spec = EpisodeSpec.from_fields(task="_", **given)  # validated as every episode's
    m = spec.model
    return RunSettings(
        cache_dir=m.cache,
        cache_mode=m.cache_mode,
        base_url=m.base_url,
        calls=m.calls(),
        detector=spec.segmenter.detector,
        weights=spec.segmenter.weights,
        robot_host=spec.real.robot_host,
    )


def check_variant_images(variants: Sequence[Variant]) -> None:
    """LLMConfigError before any episode when a variant sends images to a backend that
    takes none (the scripted reference and the controls ignore them)."""
    for v in variants:
        if (v.vision, v.judge) == ("none", "tracks"):
            continue
        if spec_kind(v.llm) != "model":
            continue
        spec = parse_spec(v.llm)
        support = model_image_support(spec.provider, spec.model)
        if support.accepts == "no":
            raise LLMConfigError(f"variant {v.name} sends camera images, but {support.reason}")
