"""Property-based fuzzing of the host's text path: the reply parsers, the console
printer, the record writer and the judge's and feedback messages, over random Unicode
(lone surrogates and control characters included), huge runs and nested fences and
tags. Each may raise only the project's typed errors (TrajectoryParseError); none may
crash, and what is shown carries no control character.

The default suite runs a few dozen examples per property; benchmarks/fuzz_text.py runs
the same properties long, and times them against the input's size.
"""

from __future__ import annotations

import io
import json

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from rich.console import Console

from trajgen.agent import ConsoleObserver, EpisodeConfig, EpisodeRecord
from trajgen.agent.feedback import FeedbackLimits
from trajgen.agent.prompting import CappedFeedback, VariantPrompts
from trajgen.agent.record import (
    AttemptRecord,
    BlockRecord,
    MessageRecord,
    TokenCount,
    TurnRecord,
    read_model_json,
)
from trajgen.agent.replies import (
    REPLY_LIMITS,
    TrajectoryParseError,
    cap_reply,
    parse_number_trajectory,
    split_reply,
)
from trajgen.prompts import RobotFacts, get_variant
from trajgen.trajectory import WorkspaceLimits

PIECES = [
    "```", "```python\n", "```py\n", "```json\n", "\n```\n", "<trajectory>", "</trajectory>",
    "<TRAJECTORY>", "<detect>", "</detect>", "<task_completed/>", "<task_completed >",
    "</task_completed>", "\n", " ", "\t", "[[", "]]", "[", "]", "(", ")", ",", "0.1", "-2e-3",
    "9" * 30, "not ", "print(1)\n", "task_completed()", "\x1b[2J", "\x1b]52;c;eA==\x07",
    "\x9b", "\x00", "\x7f", "\r", "\ud800", "\udfff", "[/bold]", "[link=x]", "$name", "{0}",
]  # fmt: skip
"""Fragments that mean something to a parser, a terminal or a template."""

_CHARS = st.characters(exclude_categories=())  # every code point, lone surrogates too

HOSTILE_TEXT = st.one_of(
    st.text(_CHARS, max_size=200),
    st.lists(st.one_of(st.sampled_from(PIECES), st.text(_CHARS, max_size=8)), max_size=60).map(
        "".join
    ),
    st.tuples(st.sampled_from(PIECES), st.integers(1, 40_000)).map(lambda p: p[0] * p[1]),
    st.tuples(st.sampled_from(PIECES), st.sampled_from(PIECES), st.integers(1, 20_000)).map(
        lambda p: p[0] + p[1] * p[2]
    ),
)
"""Random Unicode, parser fragments mixed with it, and huge runs of one fragment."""

FAST = settings(
    max_examples=25,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)

FAST_CONSOLE = settings(FAST, max_examples=10)
"""Rendering is the slow part: fewer examples for the console printer."""

_CONTROLS = {chr(c) for c in (*range(0x00, 0x09), *range(0x0B, 0x20), *range(0x7F, 0xA0))}


def check_parsers(text: str) -> None:
    """split_reply in every mode, then each trajectory through the numbers parser."""
    for numbers in (False, True):
        parts = split_reply(text, code=True, trajectories=numbers, actions=numbers)
        starts = [p.start for p in parts]
        assert starts == sorted(starts) and len(set(starts)) == len(starts)
        for part in parts:
            if part.kind != "trajectory":
                continue
            for width in (4, 5):
                try:
                    poses = parse_number_trajectory(part.text, width)
                except TrajectoryParseError:
                    continue
                assert all(len(p) == width and all(type(v) is float for v in p) for p in poses)
    short = cap_reply(text)
    assert len(short) <= REPLY_LIMITS.reply_chars + 300
    assert short == text or short.startswith(text[: REPLY_LIMITS.reply_chars])


def check_console(text: str) -> None:
    """Every ConsoleObserver method with text: no error, no control character out."""
    buf = io.StringIO()
    obs = ConsoleObserver(Console(file=buf, width=90, color_system=None, highlight=False))
    obs.attempt_started(0, text, text)
    obs.reply(text, 0)
    obs.block(
        BlockRecord(kind="code", code=text, output=text, error=text, calls=[], duration_s=0.0)
    )
    obs.note(text)
    obs.warning(text)
    out = buf.getvalue()
    assert not _CONTROLS.intersection(out.replace("\n", ""))
    out.encode("utf-8")  # any terminal encoding can carry it: no lone surrogate


def _record(text: str) -> EpisodeRecord:
    turn = TurnRecord(
        index=0, reply=text, tokens=TokenCount(), llm_latency_s=0.0, from_cache=False,
        blocks=[BlockRecord(kind="code", code=text, output=text, error=text, calls=[],
                            duration_s=0.0)],
        feedback=text,
    )  # fmt: skip
    attempt = AttemptRecord(
        index=0, messages=[MessageRecord(role="assistant", content=text)], turns=[turn],
        detected=[text], tracks=text, judgement=None, ground_truth=None, summary=text,
        end_reason="harness_error", sim_time_s=0.0,
    )  # fmt: skip
    return EpisodeRecord(
        task_id="fuzz", instruction=text, trial=0, seed=0, llm="vllm:fuzz", backend="model",
        scripted_reference=False, config=EpisodeConfig(), attempts=[attempt],
        success_ground_truth=None, success_model=None, end_reason="harness_error", turns=1,
        tokens=TokenCount(), wall_s=0.0, timings={}, video=None, git_commit=None,
        git_dirty=None, error=text,
    )  # fmt: skip


def check_record(text: str) -> None:
    """The record writer: valid UTF-8 JSON that reads back exactly (or, over its cap,
    with the cut marked)."""
    record = _record(text)
    data = record.to_json(max_chars=400_000)
    data.encode("utf-8")
    back = read_model_json(EpisodeRecord, data)
    if back.capped_from_chars is None:
        assert back == record
    else:
        assert len(data) <= 400_000 and "characters cut here" in back.instruction
    json.loads(data)


_FACTS = RobotFacts(
    finger_length_m=0.054, max_opening_m=0.08, start_pose=(0.0, 0.45, 0.35, 0.0),
    workspace=WorkspaceLimits(), points_per_trajectory=100,
)  # fmt: skip
_PROMPTS = VariantPrompts(get_variant("main"), _FACTS)


def check_messages(text: str) -> None:
    """The judge's message and the feedback messages built around text."""
    [judge] = _PROMPTS.detection(text, text)
    assert text.strip()[:20] in judge.content
    capped = CappedFeedback(_PROMPTS, FeedbackLimits(turn_chars=5_000, episode_chars=20_000))
    for _ in range(3):
        for error in (None, text):
            message = capped.feedback(text, error, 2)
            assert len(message) < 12_000


@FAST
@given(HOSTILE_TEXT)
def test_reply_parsers_take_any_text(text: str) -> None:
    check_parsers(text)


@FAST_CONSOLE
@given(HOSTILE_TEXT)
def test_the_console_printer_takes_any_text(text: str) -> None:
    check_console(text)


@FAST
@given(HOSTILE_TEXT)
def test_the_record_writer_takes_any_text(text: str) -> None:
    check_record(text)


@FAST
@given(HOSTILE_TEXT)
def test_the_judge_and_feedback_messages_take_any_text(text: str) -> None:
    check_messages(text)
