"""Records on disk: this version's round-trips typed; a version-1 record (config as a
plain mapping, no backend kind, no typed detections or per-call times) still loads; a
file that is no record fails with one line naming the field."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from trajgen.agent import EpisodeConfig, RecordError, load_record
from trajgen.agent.record import (
    AttemptRecord,
    BlockRecord,
    CallRecord,
    DetectedBox,
    EpisodeRecord,
    TokenCount,
    TurnRecord,
)
from trajgen.perception import Box3D


def _record(llm: str = "openai:gpt-4o", backend: str = "model") -> EpisodeRecord:
    call = CallRecord(name="detect_object", args=["can"], duration_s=0.012)
    block = BlockRecord(kind="code", code="detect_object('can')", output="can: ...", error=None,
                        calls=[call], duration_s=0.05, truncated=True)  # fmt: skip
    turn = TurnRecord(index=0, reply="r", tokens=TokenCount(prompt=3), llm_latency_s=0.1,
                      from_cache=False, blocks=[block], feedback="f")  # fmt: skip
    box = DetectedBox(query="can", name="can", box=Box3D(center=(0.1, 0.5, 0.06), width=0.066,
                      length=0.066, height=0.12, yaw_width=0.0, yaw_length=1.57))  # fmt: skip
    attempt = AttemptRecord(
        index=0, messages=[], turns=[turn], detected=["can"], tracks=None, judgement=None,
        ground_truth=None, summary=None, end_reason="budget_turns", sim_time_s=1.0,
        detections=[box],
    )  # fmt: skip
    return EpisodeRecord(
        task_id="t", instruction="push the can", trial=0, seed=0, llm=llm, backend=backend,
        scripted_reference=backend != "model", config=EpisodeConfig(max_attempts=1),
        attempts=[attempt], success_ground_truth=None, success_model=None,
        end_reason="budget_turns", turns=1, tokens=TokenCount(prompt=3), wall_s=1.0,
        timings={}, video=None, git_commit=None, git_dirty=None,
    )  # fmt: skip


def _as_version_1(data: dict[str, Any]) -> dict[str, Any]:
    """data as version 1 wrote it: none of the fields version 2 added."""
    data = {k: v for k, v in data.items() if k != "backend"} | {"schema_version": 1}
    for attempt in data["attempts"]:
        attempt.pop("detections")
        for turn in attempt["turns"]:
            for block in turn["blocks"]:
                block.pop("error_type")
                block.pop("truncated")
                for call in block["calls"]:
                    call.pop("error_type")
                    call.pop("duration_s")
    return data


def test_a_record_round_trips_typed(tmp_path: Path) -> None:
    back = load_record(_record().save(tmp_path / "r.json"))
    assert back == _record()
    assert isinstance(back.config, EpisodeConfig) and back.config.max_attempts == 1
    found = back.attempts[0].detections[0].box
    assert isinstance(found, Box3D) and found.center == (0.1, 0.5, 0.06)
    block = back.attempts[0].turns[0].blocks[0]
    assert block.truncated and block.calls[0].duration_s == 0.012


@pytest.mark.parametrize(
    ("llm", "kind"),
    [("openai:gpt-4o", "model"), ("reference:t", "reference"), ("control:null/t", "control"),
     ("scripted:probe", "scripted")],
)  # fmt: skip
def test_a_version_1_record_loads_with_its_backend_read_from_the_llm_name(
    tmp_path: Path, llm: str, kind: str
) -> None:
    old = _as_version_1(json.loads(_record(llm, kind).model_dump_json()))
    path = tmp_path / "old.json"
    path.write_text(json.dumps(old))
    back = load_record(path)
    assert back.backend == kind and back.counts_as_model == (kind == "model")
    assert back.attempts[0].detections == []
    assert back.attempts[0].turns[0].blocks[0].calls[0].duration_s is None


def test_a_file_that_is_no_record_names_the_field(tmp_path: Path) -> None:
    data = json.loads(_record().model_dump_json())
    data["config"]["perception"] = "x-ray"
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(data))
    with pytest.raises(
        RecordError, match=r"bad\.json is not an episode record .*config\.perception"
    ):
        load_record(path)


def test_a_version_4_record_reads_its_wall_time_budget_and_end_reason(tmp_path: Path) -> None:
    data = json.loads(_record().model_dump_json())
    data["schema_version"] = 4
    data["config"]["max_wall_s"] = data["config"].pop("max_model_s") / 2
    data["end_reason"] = data["attempts"][0]["end_reason"] = "budget_wall_time"
    path = tmp_path / "v4.json"
    path.write_text(json.dumps(data))
    back = load_record(path)
    assert back.config.max_model_s == EpisodeConfig().max_model_s / 2
    assert back.end_reason == "budget_wall_time"


def test_a_version_4_record_loads_without_provenance_and_this_one_keeps_it(
    tmp_path: Path,
) -> None:
    from trajgen.wiring import provenance

    old = json.loads(_record().model_dump_json()) | {"schema_version": 4}
    old.pop("provenance")
    path = tmp_path / "v4.json"
    path.write_text(json.dumps(old))
    assert load_record(path).provenance is None
    here = provenance()
    now = _record().model_copy(update={"provenance": here})
    back = load_record(now.save(tmp_path / "v5.json"))
    assert back.schema_version == 5 and back.provenance == here
    assert here.python and here.platform and here.trajgen
    import mujoco
    import numpy

    assert here.packages["mujoco"] == mujoco.__version__
    assert here.packages["numpy"] == numpy.__version__
