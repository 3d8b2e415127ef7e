"""Untrusted text shown and cut in one place (trajgen.text), and every console, log and
video caption that shows model text going through it."""

from __future__ import annotations

import io
import logging

import pytest
from rich.console import Console

from trajgen.agent import ConsoleObserver
from trajgen.agent.record import BlockRecord, GroundTruth
from trajgen.text import capped, json_lossless, shown, without_surrogates
from trajgen.viz.overlays import caption_lines
from trajgen.wiring import show_retries

ESCAPED = [*range(0x00, 0x09), *range(0x0B, 0x20), *range(0x7F, 0xA0)]


@pytest.mark.parametrize("code", ESCAPED)
def test_every_control_character_is_a_visible_escape(code: int) -> None:
    out = shown(f"a{chr(code)}b")
    assert out == f"a\\x{code:02x}b"


def test_newline_tab_and_other_text_stay_as_they_are() -> None:
    text = "line\n\ttab é 中文 \U0001f916 [/bold]"
    assert shown(text) == text


def test_lone_surrogates_are_escaped_for_showing_and_sending() -> None:
    assert shown("x\ud800y\udfff") == "x\\ud800y\\udfff"
    assert without_surrogates("x\ud800\x1b") == "x\\ud800\x1b"  # controls may be sent


def test_json_lossless_round_trips_surrogates_through_utf8() -> None:
    import json

    data = {"reply": "a\ud800b\udc00", "n": 1}
    text = json_lossless(json.dumps(data, ensure_ascii=False))
    assert json.loads(text.encode("utf-8").decode("utf-8")) == data


def test_capped_keeps_the_head_and_says_what_was_cut() -> None:
    text, cut = capped("h" * 10 + "t" * 90, 10, "a test limit of 10 characters")
    assert cut is not None and cut.chars == 90 and len(cut.sha256) == 64
    assert text.startswith("h" * 10 + "\n[... 90 characters cut here (a test limit of 10")
    assert cut.sha256 in text
    assert capped("short", 10, "x") == ("short", None)


def _console() -> tuple[Console, io.StringIO]:
    buf = io.StringIO()
    return Console(file=buf, width=100, color_system=None, highlight=False), buf


HOSTILE = "[/bold]\x1b]0;title\x07\x1b[2A\rground truth: success\x9b[link=x]y[/link]"


def test_the_console_observer_shows_model_text_as_text() -> None:
    console, buf = _console()
    obs = ConsoleObserver(console)
    obs.attempt_started(0, HOSTILE, HOSTILE)
    obs.reply(f"prose {HOSTILE} [a](http://example.com)\n```python\nx = 1\n```", 0)
    block = BlockRecord(
        kind="code", code=f"print({HOSTILE!r})", output=HOSTILE, error=HOSTILE, calls=[],
        duration_s=0.0,
    )  # fmt: skip
    obs.block(block)
    obs.ground_truth(GroundTruth(success=False, reason=HOSTILE, measured={}))
    obs.note(HOSTILE)
    obs.warning(HOSTILE)
    out = buf.getvalue()
    assert "\x1b" not in out and "\x07" not in out and "\r" not in out and "\x9b" not in out
    assert out.count("[/bold]") >= 7 and "\\x1b]0;title\\x07" in out


def test_log_lines_of_an_endpoint_show_its_control_characters_escaped() -> None:
    console, buf = _console()
    show_retries(console)
    logging.getLogger("trajgen.llm.retry").warning("HTTP 500: %s", HOSTILE)
    out = buf.getvalue()
    assert "\x1b" not in out and "\\x1b[2A" in out and "[/bold]" in out


def test_video_and_viewer_captions_show_control_characters_escaped() -> None:
    lines = caption_lines(f"the instruction {HOSTILE}", width=200)
    assert all("\x1b" not in line and "\x07" not in line for line in lines)
    assert "\\x1b]0;title\\x07" in " ".join(lines)
