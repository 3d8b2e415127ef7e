"""One episode of an experiment, as a worker runs it: spec in, finished result out.

The worker keeps nothing on disk: the record (JSON), the optional video and the stills
(trajgen.environments.stills, kept whatever the video setting) come back as bytes with
the row, and the process that owns the database writes them (so the same code serves
local processes and Ray nodes without a shared filesystem).

Crash policy: an exception raised while running the episode (a harness bug, a backend
that cannot be built, ...) becomes a row with error_class set, success None and
failure category "unclassifiable"; it counts as a failed episode, or as not run when
it crashed before the model's first reply (bench.rows.not_run), and is skipped on
rerun like any finished one (the same inputs raise again). `--retry-errors` deletes
such rows so they run again. A worker process that dies (killed, out of memory)
leaves no row: the episode is retried (see trajgen.bench.executors).
"""

from __future__ import annotations

import tempfile
import time
import traceback
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from trajgen.agent import EpisodeRecord
from trajgen.agent.spec import EpisodeSpec
from trajgen.bench.costs import estimate_cost
from trajgen.bench.experiment import BenchEpisode
from trajgen.bench.failures import classify_failure
from trajgen.bench.rows import EpisodeRow
from trajgen.environments.state_log import STATES_SUFFIX, states_path
from trajgen.llm import CallSettings
from trajgen.tasks import TASKS, episode_rng
from trajgen.wiring import assemble, episode_id, provenance, run_parts, spec_kind

__all__ = [
    "EpisodeResult",
    "RunSettings",
    "crashed_row",
    "finish_paths",
    "row_from_record",
    "run_spec",
]


@dataclass(frozen=True)
class RunSettings:
    """What every episode of a run shares. cache_dir: response cache directory (None = no
    cache); cache_mode: "record", "replay" or "off". base_url: an OpenAI-compatible endpoint.
    calls: timeout and rate limits of the backends; a sweep sets calls.limits_file so that
    all its workers share the limits.

    detector, weights: the segmenter by name and its local weights directory
    (trajgen.perception.detectors; "sim" = the simulated camera's segmentation).
    robot_host: the controller of a real robot a variant names (None for simulated ones).
    artifacts: the results database's artifacts directory (each episode's spec names its
    variant's folder in it as its output place; None: the spec's default)."""

    cache_dir: Path | None = None
    cache_mode: str = "record"
    base_url: str | None = None
    calls: CallSettings = field(default_factory=CallSettings)
    detector: str = "sim"
    weights: Path | None = None
    robot_host: str | None = None
    artifacts: Path | None = None

    def spec(self, episode: BenchEpisode) -> EpisodeSpec:
        """episode's EpisodeSpec: its variant over these shared settings."""
        c = self.calls
        base: dict[str, Any] = {
            "cache": self.cache_dir, "cache_mode": self.cache_mode, "base_url": self.base_url,
            "timeout_s": c.timeout_s, "max_concurrent": c.max_concurrent,
            "requests_per_minute": c.requests_per_minute,
            "tokens_per_minute": c.tokens_per_minute, "max_retries": c.max_retries,
            "detector": self.detector, "weights": self.weights, "robot_host": self.robot_host,
        }  # fmt: skip
        if self.artifacts is not None:
            base["out_dir"] = self.artifacts / episode.experiment / episode.variant.slug
        return episode.spec(EpisodeSpec.from_fields(task=episode.task_id, **base))


@dataclass(frozen=True)
class EpisodeResult:
    """A finished episode. row: paths still None. record_json / video: the artifacts' bytes
    (None when the episode crashed or had no video). traceback: for a crashed episode.
    states: its state log file's bytes (trajgen.environments.state_log; None: crashed).
    stills: each still's file name and bytes (empty for a crashed episode)."""

    spec: BenchEpisode
    row: EpisodeRow
    record_json: bytes | None
    video: bytes | None
    traceback: str | None = None
    states: bytes | None = None
    stills: Mapping[str, bytes] = field(default_factory=dict)


def row_from_record(spec: BenchEpisode, record: EpisodeRecord) -> EpisodeRow:
    """The database row of a finished episode (artifact paths left None)."""
    task = TASKS.get(record.task_id)
    scene = task.build_scene(episode_rng(task.id, spec.trial, spec.seed)) if task else None
    category = classify_failure(record, scene).category
    tokens = record.tokens
    return EpisodeRow(
        experiment=spec.experiment,
        variant=spec.variant.name,
        task_id=spec.task_id,
        trial=spec.trial,
        seed=spec.seed,
        llm=record.llm,
        scripted_reference=record.scripted_reference,
        method=spec.variant.method,
        prompt_variant=spec.variant.prompt_variant,
        replanning=spec.variant.replanning,
        success_ground_truth=record.success_ground_truth,
        success_model=record.success_model,
        executable=all(a.end_reason != "non_executable" for a in record.attempts),
        failure_category=category,
        end_reason=record.end_reason,
        attempts=len(record.attempts),
        turns=record.turns,
        prompt_tokens=tokens.prompt,
        cached_tokens=tokens.cached,
        completion_tokens=tokens.completion,
        cost_usd=estimate_cost(record.llm, tokens.prompt, tokens.cached, tokens.completion),
        wall_s=record.wall_s,
        error_class=None,
        git_commit=record.git_commit,
        git_dirty=record.git_dirty,
        record_path=None,
        video_path=None,
        perception=spec.variant.perception,
        llm_retries=record.llm_retries,
        vision=spec.variant.vision,
        judge=spec.variant.judge,
        robot=record.config.robot,
        attempt_truths="".join(
            "-" if a.ground_truth is None else "T" if a.ground_truth.success else "F"
            for a in record.attempts
        ),
        max_attempts=record.config.max_attempts,
        loop=record.config.loop,
        track=record.config.track,
        between_attempts=record.config.between_attempts,
    )


def crashed_row(spec: BenchEpisode, exc: BaseException, wall_s: float) -> EpisodeRow:
    prov = provenance()
    v = spec.variant
    return EpisodeRow(
        experiment=spec.experiment,
        variant=v.name,
        task_id=spec.task_id,
        trial=spec.trial,
        seed=spec.seed,
        llm=v.llm,
        scripted_reference=spec_kind(v.llm) != "model",
        method=v.method,
        prompt_variant=v.prompt_variant,
        replanning=v.replanning,
        success_ground_truth=None,
        success_model=None,
        executable=False,
        failure_category="unclassifiable",
        end_reason="error",
        attempts=0,
        turns=0,
        prompt_tokens=0,
        cached_tokens=0,
        completion_tokens=0,
        cost_usd=None,
        wall_s=wall_s,
        error_class=type(exc).__name__,
        git_commit=prov.commit,
        git_dirty=prov.dirty,
        record_path=None,
        video_path=None,
        perception=v.perception,
        vision=v.vision,
        judge=v.judge,
        robot=v.robot,
        max_attempts=v.max_attempts,
        loop=v.loop,
        track=v.track,
        between_attempts=v.between_attempts,
    )


def run_spec(spec: BenchEpisode, settings: RunSettings | None = None) -> EpisodeResult:
    """Run one episode; never raises for a failing episode (see the crash policy above)."""
    t0 = time.perf_counter()
    settings = settings or RunSettings()
    try:
        parts = assemble(settings.spec(spec), limits_file=settings.calls.limits_file)
        with tempfile.TemporaryDirectory(prefix="trajgen-bench-") as tmp:
            out = Path(tmp)
            record = run_parts(parts, out_dir=out)
            video = None
            keep = spec.video == "all" or record.success_ground_truth is not True
            if record.video is not None and keep:
                video = (out / record.video).read_bytes()
            states = next(out.glob(f"*{STATES_SUFFIX}")).read_bytes()
            stills = {}
            if record.stills is not None:
                stills = {
                    f.file: (out / record.stills.folder / f.file).read_bytes()
                    for f in record.stills.files
                }
                folder = f"{episode_id(spec.task_id, spec.trial, spec.seed)}.stills"
                moved = record.stills.model_copy(update={"folder": folder})
                record = record.model_copy(update={"stills": moved})
    except Exception as exc:  # stored as the episode's error class
        row = crashed_row(spec, exc, time.perf_counter() - t0)
        return EpisodeResult(spec, row, None, None, traceback.format_exc())
    row = row_from_record(spec, record)
    return EpisodeResult(
        spec, row, record.to_json().encode("utf-8"), video, states=states, stills=stills
    )


def finish_paths(result: EpisodeResult, root: Path) -> tuple[EpisodeRow, dict[Path, bytes]]:
    """The row with its artifact paths (relative to root's parent) and the files to write."""
    spec = result.spec
    base = Path(root.name) / spec.experiment / spec.variant.slug
    ident = episode_id(spec.task_id, spec.trial, spec.seed)
    files: dict[Path, bytes] = {}
    record_path = video_path = stills_path = None
    if result.record_json is not None:
        record_path = base / f"{ident}.json"
        files[root.parent / record_path] = result.record_json
        if result.states is not None:
            files[states_path(root.parent / record_path)] = result.states
    if result.video is not None:
        video_path = base / f"{ident}.mp4"
        files[root.parent / video_path] = result.video
    if result.stills:
        stills_path = base / f"{ident}.stills"
        for name, data in result.stills.items():
            files[root.parent / stills_path / name] = data
    if result.traceback is not None:
        files[root.parent / base / f"{ident}.error.txt"] = result.traceback.encode()
    row = replace(
        result.row,
        record_path=None if record_path is None else record_path.as_posix(),
        video_path=None if video_path is None else video_path.as_posix(),
        stills_path=None if stills_path is None else stills_path.as_posix(),
    )
    return row, files
