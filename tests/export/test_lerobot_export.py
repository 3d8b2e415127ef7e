"""A LeRobot v3.0 export of a real bench database (a scripted-reference success and a
near-miss control's failure), read back with pyarrow and imageio: the layout, the
schema, the counts and indices, the videos' frames, the per-episode labels, and the
re-render from the state log."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import imageio.v3 as iio
import numpy as np
import pyarrow.parquet as pq
import pytest
from typer.testing import CliRunner

from trajgen.agent import load_record
from trajgen.bench import Experiment, ResultStore, Variant, run_experiment
from trajgen.cli.app import app
from trajgen.environments.state_log import STATE_HZ, load_states, states_path
from trajgen.errors import InvalidValueError, UnknownNameError
from trajgen.export import EPISODE_COLUMNS, NothingToExportError, export_lerobot
from trajgen.export.render import CAMERAS, IMAGE_SIZE, rerenderer
from trajgen.export.selection import select_episodes

FPS = 1
OK_TASK, MISS_TASK = "push_can_right", "pick_rightmost_can"


@pytest.fixture(scope="module")
def db(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("bench") / "bench.db"
    run_experiment(Experiment("ok", (OK_TASK,), 1, (Variant(),)), path, workers=1)
    run_experiment(
        Experiment("miss", (MISS_TASK,), 1, (Variant(llm="near-miss"),)), path, workers=1
    )
    return path


@pytest.fixture(scope="module")
def dataset(db: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("export") / "ds"
    done = export_lerobot(db, out, fps=FPS, include_failures=True)
    assert (done.episodes, done.tasks, done.reference_episodes) == (2, 2, 2)
    return out


def _table(path: Path) -> list[dict[str, Any]]:
    rows: list[dict[str, Any]] = pq.read_table(path).to_pylist()
    return rows


def test_every_bench_row_has_its_state_log_beside_its_record(db: Path) -> None:
    with ResultStore(db) as store:
        rows = store.rows()
    assert {r.task_id: r.success_ground_truth for r in rows} == {OK_TASK: True, MISS_TASK: False}
    for row in rows:
        assert row.record_path is not None
        states = load_states(states_path(db.parent / row.record_path))
        assert states.hz == STATE_HZ and states.frames > 10 and not states.truncated
        assert states.qpos.dtype == np.float32 and states.qpos.shape[0] == states.frames
        # 30 Hz of simulated time within each attempt
        assert np.allclose(np.diff(states.time[states.attempt == 0]), 1 / STATE_HZ, atol=2e-3)
        assert states.gripper_command.min() >= 0 and states.gripper_command.max() <= 1
        assert states.gripper.min() > -1e-3 and states.gripper.max() < 0.1  # m between the pads
        # the commanded pose follows the trajectory: it moves, above the table
        assert np.ptp(states.ee_command[:, :3], axis=0).max() > 0.05
        assert states.ee_command[:, 2].min() > 0
        # the servos' targets lead the joints they drive
        assert np.abs(states.joint_targets - states.joints).max() < 0.5


def test_the_layout_info_and_totals(dataset: Path) -> None:
    files = sorted(str(p.relative_to(dataset)) for p in dataset.rglob("*") if p.is_file())
    assert files == sorted(
        [
            "meta/info.json",
            "meta/stats.json",
            "meta/tasks.parquet",
            "meta/episodes/chunk-000/file-000.parquet",
            "data/chunk-000/file-000.parquet",
            *(f"videos/observation.images.{c}/chunk-000/file-000.mp4" for c in CAMERAS),
        ]
    )
    info = json.loads((dataset / "meta/info.json").read_text())
    assert info["codebase_version"] == "v3.0" and info["fps"] == FPS
    assert info["robot_type"] == "panda" and info["chunks_size"] == 1000
    data = pq.read_table(dataset / "data/chunk-000/file-000.parquet")
    assert info["total_frames"] == data.num_rows and info["total_episodes"] == 2
    assert info["total_tasks"] == 2
    feats = info["features"]
    video_keys = [k for k, f in feats.items() if f["dtype"] == "video"]
    assert video_keys == [f"observation.images.{c}" for c in CAMERAS]
    assert data.schema.names == [k for k in feats if k not in video_keys]
    for key in ("observation.state", "action"):
        (dim,) = feats[key]["shape"]
        assert len(feats[key]["names"]) == dim
        assert str(data.schema.field(key).type) == f"fixed_size_list<element: float>[{dim}]"
    assert feats["observation.state"]["shape"] == [8] and feats["action"]["shape"] == [12]
    for key in video_keys:
        w, h = IMAGE_SIZE
        assert feats[key]["shape"] == [h, w, 3]
        assert feats[key]["info"]["video.codec"] == "h264"
    stats = json.loads((dataset / "meta/stats.json").read_text())
    assert set(stats) == set(feats)
    assert np.array(stats["observation.images.top"]["mean"]).shape == (3, 1, 1)
    assert stats["index"]["max"] == [data.num_rows - 1]


def test_indices_continue_and_episodes_point_at_their_frames(dataset: Path) -> None:
    data = _table(dataset / "data/chunk-000/file-000.parquet")
    episodes = _table(dataset / "meta/episodes/chunk-000/file-000.parquet")
    tasks = {r["task_index"]: r["task"] for r in _table(dataset / "meta/tasks.parquet")}
    assert [r["index"] for r in data] == list(range(len(data)))
    assert sum(e["length"] for e in episodes) == len(data)
    for ep in episodes:
        a, b = ep["dataset_from_index"], ep["dataset_to_index"]
        assert isinstance(a, int) and isinstance(b, int) and b - a == ep["length"]
        frames = data[a:b]
        assert {r["episode_index"] for r in frames} == {ep["episode_index"]}
        assert [r["frame_index"] for r in frames] == list(range(b - a))
        assert [r["timestamp"] for r in frames] == pytest.approx([i / FPS for i in range(b - a)])
        assert ep["tasks"] == [tasks[frames[0]["task_index"]]]
        for cam in CAMERAS:
            key = f"videos/observation.images.{cam}"
            assert ep[f"{key}/to_timestamp"] - ep[f"{key}/from_timestamp"] == pytest.approx(
                (b - a) / FPS
            )
        assert set(EPISODE_COLUMNS) <= set(ep)
    labels = {e["trajgen/task_id"]: e for e in episodes}
    assert labels[OK_TASK]["trajgen/success_ground_truth"] is True
    assert labels[MISS_TASK]["trajgen/success_ground_truth"] is False
    assert labels[MISS_TASK]["trajgen/failure_category"]
    assert all(e["trajgen/scripted_reference"] is True for e in episodes)
    spec = json.loads(str(labels[OK_TASK]["trajgen/spec"]))
    assert spec["goal"]["task"] == OK_TASK
    verdicts = json.loads(str(labels[MISS_TASK]["trajgen/verdicts"]))
    assert verdicts[-1]["ground_truth"]["success"] is False


def test_videos_hold_one_frame_per_row_and_match_the_rerender(dataset: Path, db: Path) -> None:
    data = pq.read_table(dataset / "data/chunk-000/file-000.parquet")
    episodes = _table(dataset / "meta/episodes/chunk-000/file-000.parquet")
    decoded = {
        cam: iio.imread(dataset / f"videos/observation.images.{cam}/chunk-000/file-000.mp4")
        for cam in CAMERAS
    }
    w, h = IMAGE_SIZE
    for frames in decoded.values():
        assert frames.shape == (data.num_rows, h, w, 3)
    # the first exported frame of the near-miss episode, rendered again from its log
    with ResultStore(db) as store:
        row = next(r for r in store.rows() if r.task_id == MISS_TASK)
    assert row.record_path is not None
    record = load_record(db.parent / row.record_path)
    states = load_states(states_path(db.parent / row.record_path))
    ep = next(e for e in episodes if e["trajgen/task_id"] == MISS_TASK)
    k = 3  # its 4th frame: the state log's frame 3 * STATE_HZ / FPS
    assert ep["length"] > k
    with rerenderer(record) as world:
        qpos = states.qpos[k * STATE_HZ // FPS]
        for cam in CAMERAS:
            image = world.render(qpos, cam)
            assert np.array_equal(image, world.render(qpos, cam))  # deterministic
            video = decoded[cam][int(ep["dataset_from_index"]) + k].astype(np.float64)
            assert np.abs(video - image).mean() < 3.0  # the codec's error only
            other = decoded[cam][int(ep["dataset_from_index"])].astype(np.float64)
            assert np.abs(other - image).mean() > np.abs(video - image).mean()


def test_success_only_by_default_and_bad_input_says_what_is_valid(db: Path, tmp_path: Path) -> None:
    chosen = select_episodes(db)
    assert [e.row.task_id for e in chosen.episodes] == [OK_TASK]
    assert chosen.failures_skipped == 1
    with pytest.raises(NothingToExportError, match=r"none succeeded.*--all"):
        export_lerobot(db, tmp_path / "none", tasks=[MISS_TASK])
    with pytest.raises(UnknownNameError, match=f"its tasks: {MISS_TASK}, {OK_TASK}"):
        export_lerobot(db, tmp_path / "none", tasks=["no_such_task"])
    with pytest.raises(InvalidValueError, match="valid: 1, 2, 3, 5, 6, 10, 15, 30"):
        export_lerobot(db, tmp_path / "none", fps=7)
    assert not (tmp_path / "none").exists()
    ran = CliRunner().invoke(
        app,
        [
            "export",
            "lerobot",
            "--db",
            str(db),
            "--out",
            str(tmp_path / "cli"),
            "--tasks",
            MISS_TASK,
            "--only-success",
        ],
    )
    assert ran.exit_code == 2 and "--all" in ran.output and not (tmp_path / "cli").exists()
