"""Every episode keeps its stills whatever the video setting: a success run with video
none (also written as a Rerun recording, read back with Rerun's own reader), and one
through a bench worker into the results store and the report's pages."""

from __future__ import annotations

import itertools
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest
from typer.testing import CliRunner

import trajgen
from trajgen.agent import EpisodeRecord, EpisodeSpec
from trajgen.bench import Experiment, ResultStore, Variant, run_experiment
from trajgen.cli.app import app
from trajgen.environments.stills import (
    MAX_STILL_BYTES,
    STILL_KINDS,
    STILL_SIZE,
    STRIP_FRAMES,
    STRIP_SIZE,
)
from trajgen.report import write_report
from trajgen.wiring import assemble, run_parts

TASK = "push_can_right"

try:
    import rerun  # noqa: F401

    HAS_RERUN = True
except ImportError:  # the optional extra; the test lock installs it
    HAS_RERUN = False


@pytest.fixture(scope="module")
def ran(tmp_path_factory: pytest.TempPathFactory) -> tuple[EpisodeRecord, Path, Path | None]:
    out = tmp_path_factory.mktemp("stills")
    rrd = out / "episode.rrd" if HAS_RERUN else None
    spec = EpisodeSpec.from_fields(task=TASK, llm="reference", max_attempts=1, video="none",
                                   out_dir=out, rerun=rrd)  # fmt: skip
    return run_parts(assemble(spec)), out, rrd


def _image(path: Path) -> np.ndarray:
    img = cv2.imread(str(path))
    assert img is not None, path
    return img


def test_a_success_with_video_none_keeps_its_stills(
    ran: tuple[EpisodeRecord, Path, Path | None],
) -> None:
    record, out, _ = ran
    assert record.success_ground_truth is True and record.video is None
    assert record.stills is not None
    folder = out / record.stills.folder
    assert [f.kind for f in record.stills.files] == list(STILL_KINDS)
    strip_w = STRIP_FRAMES * (STRIP_SIZE[0] + 2) - 2
    for f in record.stills.files:
        path = folder / f.file
        assert path.stat().st_size == f.bytes <= MAX_STILL_BYTES
        size = (strip_w, STRIP_SIZE[1]) if f.kind == "strip" else STILL_SIZE
        assert (f.width, f.height) == size
        assert _image(path).shape == (f.height, f.width, 3)
    by_kind = {f.kind: f for f in record.stills.files}
    end = by_kind["end-top"].times_s[0]
    assert by_kind["start-top"].times_s == [0.0] and by_kind["start-front"].times_s == [0.0]
    assert end == pytest.approx(record.attempts[0].sim_time_s, abs=0.01) and end > 1.0
    strip = by_kind["strip"].times_s
    assert len(strip) == STRIP_FRAMES and strip[0] == 0.0 and strip[-1] == end
    assert all(a < b for a, b in itertools.pairwise(strip))
    # the can was pushed: the end's top view is not the start's
    start, last = (_image(folder / by_kind[k].file).astype(int) for k in ("start-top", "end-top"))
    assert np.abs(start - last).mean() > 0.5


@pytest.mark.skipif(not HAS_RERUN, reason="the optional rerun extra is not installed")
def test_the_rerun_recording_holds_boxes_paths_and_frames(
    ran: tuple[EpisodeRecord, Path, Path | None],
) -> None:
    import psutil  # rerun-sdk's own dependency
    from rerun.chunk import RrdReader

    record, out, rrd = ran
    # the SDK wrote a file and serves nothing: no socket listens beyond this machine
    listening = psutil.Process().net_connections("inet")
    assert not [c for c in listening if c.status == psutil.CONN_LISTEN
                and c.laddr.ip not in ("127.0.0.1", "::1")]  # fmt: skip
    assert rrd is not None and record.stills is not None
    (store,) = RrdReader(rrd).recordings()
    assert store.application_id == "trajgen"
    columns: dict[str, dict[str, list[object]]] = {}
    for chunk in RrdReader(rrd).stream().to_chunks():
        batch = chunk.to_record_batch()
        cols = columns.setdefault(chunk.entity_path, {})
        for name in batch.schema.names:
            if name in ("log_time", "rerun.controls.RowId"):  # wall clock, ids
                continue
            cols.setdefault(name, []).extend(batch.column(name).to_pylist())
    attempt = record.attempts[0]
    boxes = [d for d in attempt.detections if d.box is not None]
    centers = columns["/world/attempt_1/boxes"]["Boxes3D:centers"][0]
    assert boxes and len(centers) == len(boxes)
    for d, c in zip(boxes, centers, strict=True):
        assert d.box is not None and np.allclose(c, d.box.center, atol=1e-6)
    assert columns["/world/attempt_1/boxes"]["Boxes3D:labels"][0] == [d.name for d in boxes]
    executed = [
        c for t in attempt.turns for b in t.blocks for c in b.calls
        if c.name == "execute_trajectory" and not c.error
    ]  # fmt: skip
    planned = [p for p in columns if p.startswith("/world/attempt_1/planned/")]
    assert executed and len(planned) == len(executed)
    path = columns["/world/executed"]["LineStrips3D:strips"][0][0]
    assert len(path) == len(columns["/world/gripper"]["episode_time"]) > 10
    folder = out / record.stills.folder
    for camera in ("top", "front"):
        blobs = columns[f"/camera/{camera}"]["EncodedImage:blob"]
        kept = [(folder / f"{when}-{camera}.jpg").read_bytes() for when in ("start", "end")]
        assert [bytes(b[0]) for b in blobs] == kept


def test_rerun_without_its_extra_says_how_to_install_it(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setitem(sys.modules, "rerun", None)  # as if the extra were not installed
    args = ["run", "--task", TASK, "--rerun", str(tmp_path / "e.rrd"), "--out-dir", str(tmp_path)]
    out = CliRunner().invoke(app, args, env={"COLUMNS": "400"})
    said = " ".join(out.output.split())
    assert out.exit_code == 2 and "pip install 'trajgen[rerun]'" in said, out.output
    assert not list(tmp_path.iterdir())  # refused before anything ran


def test_a_bench_worker_stores_the_stills_and_the_report_shows_them(tmp_path: Path) -> None:
    db = tmp_path / "bench.db"
    exp = Experiment("s", (TASK,), 1, (Variant(attempts=1, replanning=False),), video="none")
    assert run_experiment(exp, db, workers=1).ran == 1
    with ResultStore(db) as store:
        (row,) = store.rows("s")
    assert row.success_ground_truth is True and row.video_path is None
    assert row.stills_path is not None and row.record_path is not None
    folder = db.parent / row.stills_path
    assert sorted(p.stem for p in folder.iterdir()) == sorted(STILL_KINDS)
    assert folder == (db.parent / row.record_path).with_suffix(".stills")
    report = write_report(db)
    index = report.index.read_text()
    assert "no picture" not in index and "-end-top.jpg" in index
    (page,) = report.episode_pages
    html = page.read_text()
    for kind in STILL_KINDS:
        (name,) = {s for s in html.split('"') if s.endswith(f"-{kind}.jpg")}
        assert (report.out_dir / name.removeprefix("../")).is_file()
    assert "front view at the end" in html and "No video was recorded" in html


def test_a_session_refuses_a_rerun_recording(tmp_path: Path) -> None:
    with pytest.raises(
        trajgen.agent.SpecError, match=r"rerun: .*trajgen.run\(\.\.\., rerun=FILE\)"
    ):
        trajgen.Session(TASK, llm="reference", rerun=tmp_path / "e.rrd")
