"""Two runs of an episode compared: the model's words and verdicts exactly, measured values
and printed numbers within the stated tolerance (0.068 m against 0.066 m, as seen between
two CPUs, is equal; 0.080 m is not), the first divergence named by attempt, turn and field."""

from __future__ import annotations

from typing import Any

import pytest

from trajgen.agent import EpisodeConfig
from trajgen.agent.record import (
    AttemptRecord,
    BlockRecord,
    EpisodeRecord,
    GroundTruth,
    MessageRecord,
    TokenCount,
    TurnRecord,
)
from trajgen.packs import first_divergence
from trajgen.packs.compare import first_text_change


def _record(
    *, lifted: float = 0.068, printed: str = "0.068", reply: str = "lift it"
) -> EpisodeRecord:
    block = BlockRecord(
        kind="code",
        code="detect_object('can')",
        output=f"can at z={printed}",
        error=None,
        calls=[],
        duration_s=0.05,
    )
    turn = TurnRecord(
        index=0,
        reply=reply,
        tokens=TokenCount(prompt=3),
        llm_latency_s=0.1,
        from_cache=False,
        blocks=[block],
        feedback=f"It printed: can at z={printed}",
    )
    messages = [
        MessageRecord(role="user", content="pick the can"),
        MessageRecord(role="assistant", content=reply),
        MessageRecord(role="user", content=f"It printed: can at z={printed}"),
    ]
    attempt = AttemptRecord(
        index=0,
        messages=messages,
        turns=[turn],
        detected=["can"],
        tracks=None,
        judgement=None,
        ground_truth=GroundTruth(success=True, reason="lifted", measured={"lift_m": lifted}),
        summary=None,
        end_reason="model_judged_success",
        sim_time_s=4.2,
    )
    return EpisodeRecord(
        task_id="t",
        instruction="pick the can",
        trial=0,
        seed=0,
        llm="m:x",
        backend="model",
        scripted_reference=False,
        config=EpisodeConfig(max_attempts=1),
        attempts=[attempt],
        success_ground_truth=True,
        success_model=True,
        end_reason="model_judged_success",
        turns=1,
        tokens=TokenCount(prompt=3),
        wall_s=1.0,
        timings={},
        video=None,
        git_commit="a",
        git_dirty=False,
    )


@pytest.mark.parametrize(
    ("changed", "where"),
    [
        ({"lifted": 0.066}, None),  # 2 mm: within 0.005 + 2%
        ({"lifted": 0.080}, "attempt 0: ground_truth.measured.lift_m"),
        ({"printed": "0.066"}, None),
        ({"printed": "0.090"}, "attempt 0, turn 0, block 0: output"),
        ({"reply": "lift it!"}, "attempt 0, turn 0: reply"),
    ],
)
def test_the_first_divergence(changed: dict[str, Any], where: str | None) -> None:
    found = first_divergence(_record(), _record(**changed))
    assert (found and found.where) == where


def test_timings_machines_and_cache_hits_are_no_divergence() -> None:
    replayed = _record().model_copy(
        update={"wall_s": 9.0, "git_commit": "b", "timings": {"x": 1.0}}
    )
    assert first_divergence(_record(), replayed) is None


def test_a_number_within_tolerance_still_changes_the_text_sent_to_the_model() -> None:
    found = first_text_change(_record(), _record(printed="0.066"))
    assert found is not None and found.where == "attempt 0, message 2: content"
    assert "0.068" in found.recorded and "0.066" in found.replayed
    assert first_text_change(_record(), _record()) is None
