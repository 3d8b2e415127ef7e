"""A LeRobot v3.0 dataset from a results database: export_lerobot.

Each exported episode is one stored episode (all its attempts, one after another): its
state log at the export's rate as observation.state and action, its cameras re-rendered
from the logged qpos as videos, its instruction as its task. Per episode, meta/episodes
also holds the trajgen columns (EPISODE_COLUMNS): which model ran it (or that it was the
scripted reference), the ground truth's and the model's verdicts, the failure category
and the episode's spec. The dataset is written to a directory beside the target and
renamed into place when complete.
"""

from __future__ import annotations

import json
import os
import shutil
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
from numpy.typing import NDArray

from trajgen.errors import UsageError
from trajgen.export.data_files import DataFiles, frame_table
from trajgen.export.frames import EpisodeFrames, action_names, episode_frames, state_names
from trajgen.export.layout import EPISODES_PATH, camera_key, features, info, tasks_table
from trajgen.export.render import CAMERAS, IMAGE_SIZE, rerenderer
from trajgen.export.selection import ExportEpisode, Selection, select_episodes
from trajgen.export.stats import ImageStats, Stats, as_json, merge_stats, vector_stats
from trajgen.export.videos import VideoFiles, VideoSpan

__all__ = ["EPISODE_COLUMNS", "ExportSummary", "export_lerobot"]

EPISODE_COLUMNS = (
    "trajgen/task_id",
    "trajgen/trial",
    "trajgen/seed",
    "trajgen/experiment",
    "trajgen/variant",
    "trajgen/llm",
    "trajgen/scripted_reference",
    "trajgen/success_ground_truth",
    "trajgen/success_model",
    "trajgen/failure_category",
    "trajgen/end_reason",
    "trajgen/verdicts",
    "trajgen/spec",
    "trajgen/states_truncated",
)
"""trajgen's own per-episode columns in meta/episodes (verdicts and spec as JSON text:
per attempt the ground truth's success, reason and measures and the model's verdict)."""


@dataclass(frozen=True)
class ExportSummary:
    """What an export wrote. out: the dataset directory; episodes, frames, tasks: its
    totals; reference_episodes: how many were the scripted reference's; failures_skipped,
    without_record, without_states: the database's rows passed over (Selection);
    render_s, wall_s: s spent rendering images, and in all."""

    out: Path
    episodes: int
    frames: int
    tasks: int
    reference_episodes: int
    failures_skipped: int
    without_record: int
    without_states: int
    render_s: float
    wall_s: float


class _Expected:
    """Every frame's values as written, for a check by another reader (small exports)."""

    def __init__(self) -> None:
        self.columns: dict[str, list[NDArray[Any]]] = {}

    def add(self, name: str, values: NDArray[Any]) -> None:
        self.columns.setdefault(name, []).append(values)

    def save(self, path: Path) -> None:
        arrays: dict[str, Any] = {k: np.concatenate(v) for k, v in self.columns.items()}
        np.savez_compressed(path, allow_pickle=False, **arrays)


def _verdicts(ep: ExportEpisode) -> str:
    out = []
    for a in ep.record.attempts:
        gt = a.ground_truth
        j = a.judgement
        out.append(
            {
                "attempt": a.index,
                "ground_truth": None
                if gt is None
                else {"success": gt.success, "reason": gt.reason, "measured": gt.measured},
                "model_verdict": None if j is None else j.verdict,
                "end_reason": a.end_reason,
            }
        )
    return json.dumps(out)


def _trajgen_columns(ep: ExportEpisode) -> dict[str, Any]:
    r, row = ep.record, ep.row
    values = (
        r.task_id,
        r.trial,
        r.seed,
        row.experiment,
        row.variant,
        r.llm,
        r.scripted_reference,
        r.success_ground_truth,
        r.success_model,
        row.failure_category,
        r.end_reason,
        _verdicts(ep),
        "null" if r.spec is None else r.spec.to_json(),
        ep.states.truncated,
    )
    return dict(zip(EPISODE_COLUMNS, values, strict=True))


def _check_same_robot(episodes: Sequence[ExportEpisode]) -> None:
    kinds = {(e.record.config.robot, e.states.joint_names) for e in episodes}
    if len(kinds) > 1:
        robots = sorted({k[0] for k in kinds})
        raise UsageError(
            f"the episodes were run on different robots ({', '.join(robots)}): one dataset "
            "holds one robot's; export them apart with --tasks"
        )


def _prepare(out: Path) -> Path:
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise UsageError(f"{out} exists and is not empty: an export writes a new dataset")
    tmp = out.with_name(f".{out.name}.partial-{os.getpid()}")
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    return tmp


class _Writer:
    """Writes the episodes of one export into root."""

    def __init__(self, root: Path, fps: int, expected: _Expected | None) -> None:
        self.root, self.fps, self.expected = root, fps, expected
        self.data = DataFiles(root)
        self.videos = {cam: VideoFiles(root, camera_key(cam), fps) for cam in CAMERAS}
        self.tasks: dict[str, int] = {}
        self.rows: list[dict[str, Any]] = []
        self.stats: list[dict[str, Stats]] = []
        self.frames = 0
        self.render_s = 0.0

    def episode(self, ep: ExportEpisode) -> None:
        index = len(self.rows)
        task = ep.record.instruction
        task_index = self.tasks.setdefault(task, len(self.tasks))
        frames = episode_frames(ep.states, self.fps)
        spans, image_stats = self._images(ep, frames)
        table = frame_table(
            frames.state,
            frames.action,
            frames.timestamp,
            episode_index=index,
            first_index=self.frames,
            task_index=task_index,
        )
        chunk, file = self.data.add(table)
        stats = {
            "observation.state": vector_stats(frames.state),
            "action": vector_stats(frames.action),
            **{camera_key(c): s for c, s in image_stats.items()},
            **{
                n: vector_stats(table.column(n).to_numpy())
                for n in ("timestamp", "frame_index", "episode_index", "index", "task_index")
            },
        }
        row: dict[str, Any] = {
            "episode_index": index,
            "tasks": [task],
            "length": frames.length,
            "data/chunk_index": chunk,
            "data/file_index": file,
            "dataset_from_index": self.frames,
            "dataset_to_index": self.frames + frames.length,
        }
        for cam, span in spans.items():
            key = camera_key(cam)
            row |= {
                f"videos/{key}/chunk_index": span.chunk_index,
                f"videos/{key}/file_index": span.file_index,
                f"videos/{key}/from_timestamp": span.from_timestamp,
                f"videos/{key}/to_timestamp": span.to_timestamp,
            }
        row |= {"meta/episodes/chunk_index": 0, "meta/episodes/file_index": 0}
        row |= {f"stats/{f}/{k}": v.tolist() for f, s in stats.items() for k, v in s.items()}
        row |= _trajgen_columns(ep)
        self.rows.append(row)
        self.stats.append(stats)
        if self.expected is not None:
            for name in ("frame_index", "episode_index", "index", "task_index", "timestamp"):
                self.expected.add(name, table.column(name).to_numpy())
            self.expected.add("observation.state", frames.state)
            self.expected.add("action", frames.action)
            self.expected.add("task", np.array([task] * frames.length))
        self.frames += frames.length

    def _images(
        self, ep: ExportEpisode, frames: EpisodeFrames
    ) -> tuple[dict[str, VideoSpan], dict[str, Stats]]:
        t0 = time.perf_counter()
        stats = {cam: ImageStats() for cam in CAMERAS}
        for video in self.videos.values():
            video.begin()
        with rerenderer(ep.record) as world:
            for qpos in frames.qpos:
                for cam in CAMERAS:
                    image = world.render(qpos, cam)
                    self.videos[cam].add(image)
                    stats[cam].add(image)
                    if self.expected is not None:
                        self.expected.add(camera_key(cam), image[None])
        self.render_s += time.perf_counter() - t0
        return {c: v.end() for c, v in self.videos.items()}, {
            c: s.stats() for c, s in stats.items()
        }

    def finish(self, robot_type: str, joint_names: tuple[str, ...]) -> None:
        self.data.close()
        for video in self.videos.values():
            video.close()
        meta = self.root / "meta"
        path = self.root / EPISODES_PATH.format(chunk_index=0, file_index=0)
        path.parent.mkdir(parents=True, exist_ok=True)
        pq.write_table(pa.Table.from_pylist(self.rows), path)
        pq.write_table(tasks_table(list(self.tasks)), meta / "tasks.parquet")
        merged = {f: merge_stats([s[f] for s in self.stats]) for f in self.stats[0]}
        (meta / "stats.json").write_text(json.dumps(as_json(merged), indent=2))
        feats = features(
            state_names(joint_names), action_names(joint_names), CAMERAS, self.fps, IMAGE_SIZE
        )
        content = info(
            feats,
            robot_type=robot_type,
            fps=self.fps,
            episodes=len(self.rows),
            frames=self.frames,
            tasks=len(self.tasks),
        )
        (meta / "info.json").write_text(json.dumps(content, indent=4))


def export_lerobot(
    db: Path,
    out: Path,
    *,
    fps: int = 10,
    include_failures: bool = False,
    tasks: Sequence[str] | None = None,
    expected: Path | None = None,
) -> ExportSummary:
    """Write the episodes of results database db as a LeRobot v3.0 dataset in out (a new
    or empty directory). fps: frames per second (frames.EXPORT_FPS). include_failures:
    also episodes whose ground truth is not a success; tasks: only these task ids
    (select_episodes). expected: also write every frame's values, images included, to
    this .npz (for proving the dataset with another reader; keeps all images in memory,
    so for small exports only)."""
    t0 = time.perf_counter()
    selection: Selection = select_episodes(db, include_failures=include_failures, tasks=tasks)
    episodes = selection.episodes
    _check_same_robot(episodes)
    episode_frames(episodes[0].states, fps)  # a bad fps fails before any work
    root = _prepare(out)
    try:
        writer = _Writer(root, fps, _Expected() if expected is not None else None)
        for ep in episodes:
            writer.episode(ep)
        writer.finish(episodes[0].record.config.robot, episodes[0].states.joint_names)
        if out.exists():
            out.rmdir()
        root.rename(out)
    except BaseException:
        shutil.rmtree(root, ignore_errors=True)
        raise
    if writer.expected is not None and expected is not None:
        writer.expected.save(expected)
    return ExportSummary(
        out=out,
        episodes=len(episodes),
        frames=writer.frames,
        tasks=len(writer.tasks),
        reference_episodes=sum(e.record.scripted_reference for e in episodes),
        failures_skipped=selection.failures_skipped,
        without_record=selection.without_record,
        without_states=selection.without_states,
        render_s=writer.render_s,
        wall_s=time.perf_counter() - t0,
    )
