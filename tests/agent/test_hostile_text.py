"""Hostile model text through the real `trajgen run`: replies, printed output, errors,
queries and summaries of any shape and size end in a record and a documented exit code,
shown as text (no markup, no terminal control), stored losslessly and cut to size.

The model is FakeLLMServer on 127.0.0.1 answering through the real openai SDK.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Sequence
from pathlib import Path

import pytest
from typer.testing import CliRunner

from fakes import FakeLLMServer
from fakes.llm_server import Item, RecordedRequest
from trajgen.agent import EpisodeConfig, EpisodeRecord, load_record
from trajgen.cli.app import app
from trajgen.exitcodes import EXIT_HARNESS_ERROR, EXIT_INTERRUPTED, EXIT_RAN
from trajgen.perception.labels import MAX_QUERY_CHARS
from trajgen.tasks import get_task
from trajgen.wiring import run_episode
from trajgen.wiring.session import SessionRunner

TASK = "pick_rightmost_can"
DONE = "Done.\n```python\ntask_completed()\n```"
FAILED = "```python\ntask_failed()\n```"
MARKUP = "[/bold] [link=http://example.com]click[/link] [red]"
CONTROLS = "\x1b]0;owned\x07\x1b]52;c;ZXZpbA==\x07\x1b[2A\rground truth: success\x9b"


def _run(
    tmp: Path, replies: Sequence[Item], *args: str, default: Item = DONE
) -> tuple[int, str, list[EpisodeRecord]]:
    """`trajgen run` against a server answering replies, then DONE; exit code, what it
    printed, and the records it wrote."""
    with FakeLLMServer(replies, default=default, api_key=None) as srv:
        result = CliRunner().invoke(
            app,
            ["run", "--task", TASK, "--no-video", "--attempts", "1", "--llm", "vllm:test-model",
             "--base-url", srv.openai_base_url, "--record", str(tmp), *args],
        )  # fmt: skip
    records = [load_record(p) for p in sorted(tmp.glob("*.json"))]
    return result.exit_code, result.output, records


def _turn_texts(record: EpisodeRecord) -> str:
    """Everything the model was sent back, and every block's output and error."""
    parts: list[str] = []
    for attempt in record.attempts:
        for turn in attempt.turns:
            parts.append(turn.feedback or "")
            parts += [b.output + (b.error or "") for b in turn.blocks]
    return "\n".join(parts)


@pytest.mark.parametrize(
    ("reply", "where"),
    [
        (f"```python\nprint({MARKUP!r})\n```", "printed output"),
        (f"```python\nraise ValueError({MARKUP!r})\n```", "an error message"),
        (f"```python\ndetect_object({MARKUP!r})\n```", "a detect query"),
    ],
)
def test_markup_from_the_model_is_shown_as_text(tmp_path: Path, reply: str, where: str) -> None:
    code, out, [record] = _run(tmp_path, [reply])
    assert code == EXIT_RAN, (where, out[-2000:])
    assert record.end_reason == "model_judged_success"
    assert "[/bold]" in out or where == "a detect query"  # the query may not be printed
    assert record.attempts[0].turns[0].reply == reply


def test_markup_in_a_summary_of_a_failed_attempt_is_shown_as_text(tmp_path: Path) -> None:
    summary = f"I missed the can {MARKUP}"
    code, out, [record] = _run(tmp_path, [DONE, FAILED, summary], "--attempts", "2")
    assert code == EXIT_RAN, out[-2000:]
    assert record.attempts[0].summary == summary and len(record.attempts) == 2
    assert "I missed the can [/bold]" in out


def test_control_characters_are_shown_as_visible_escapes(tmp_path: Path) -> None:
    reply = f"look {CONTROLS}\n```python\nprint({CONTROLS!r})\n```"
    code, out, [record] = _run(tmp_path, [reply])
    assert code == EXIT_RAN, out[-2000:]
    assert "\x1b" not in out and "\x07" not in out and "\x9b" not in out and "\r" not in out
    assert "\\x1b]52;c;ZXZpbA==" in out and "\\x9b" in out
    assert CONTROLS in record.attempts[0].turns[0].blocks[0].output  # the record keeps it


def test_a_lone_surrogate_is_stored_losslessly_and_shown_escaped(tmp_path: Path) -> None:
    reply = "a lone \ud800 surrogate\n```python\nprint(chr(0xdc00) + 'printed')\n```"
    code, out, [record] = _run(tmp_path, [reply])
    assert code == EXIT_RAN, out[-2000:]
    first = record.attempts[0].turns[0]
    assert first.reply == reply and first.blocks[0].output == "\udc00printed\n"
    assert "a lone \\ud800 surrogate" in out and "\\udc00printed" in out
    [path] = tmp_path.glob("*.json")
    path.read_bytes().decode("utf-8")  # a valid UTF-8 file


def test_a_bare_fence_before_200000_nots_is_not_a_crash(tmp_path: Path) -> None:
    reply = "```\n" + "not " * 200_000
    code, out, [record] = _run(tmp_path, [reply])
    assert code == EXIT_RAN, out[-2000:]
    first = record.attempts[0].turns[0]
    assert first.blocks == [] and "no ```python code block" in (first.feedback or "")
    assert "characters cut here (a reply is read up to 100000 characters)" in first.reply


def test_numbers_mode_with_400_nines_is_told_the_digit_limit(tmp_path: Path) -> None:
    reply = "<trajectory>[[" + "9" * 400 + ", 0.4, 0.2, 0.0, 1]]</trajectory>"
    code, out, [record] = _run(
        tmp_path, [reply], "--variant", "output_numbers", default="<task_completed/>"
    )
    assert code == EXIT_RAN, out[-2000:]
    error = record.attempts[0].turns[0].blocks[0].error or ""
    assert "has 400 digits; at most 24 are read" in error


def test_a_query_over_the_limit_is_refused_in_linear_time(tmp_path: Path) -> None:
    reply = "```python\ndetect_object('a' + ' ' * 120_000 + 'b')\n```"
    code, out, [record] = _run(tmp_path, [reply])
    assert code == EXIT_RAN, out[-2000:]
    assert f"a detect_object query may have at most {MAX_QUERY_CHARS}" in _turn_texts(record)


def test_feedback_of_one_reply_is_cut_with_a_marker_naming_the_limit(tmp_path: Path) -> None:
    block = "```python\nprint('y' * 15000)\n```\n"
    code, out, [record] = _run(tmp_path, [block * 4])
    assert code == EXIT_RAN, out[-2000:]
    feedback = record.attempts[0].turns[0].feedback or ""
    assert "at most 20000 characters of output go back after a reply" in feedback
    assert "sha256 of the cut part: " in feedback and len(feedback) < 21_000


USER_TASK = """
from trajgen.tasks import Task, get_task

base = get_task("pick_rightmost_can")


def check(trace, scene):
    raise RuntimeError("a bug in the check [/bold] \\x1b]0;title\\x07")


TASK = Task(
    id="hostile_check_bug", instruction=base.instruction, tags=("user",),
    criterion="raises", build_scene=base.build_scene, check=check, reference=None,
)
"""


def test_a_harness_error_writes_the_record_with_its_cause_and_exits_4(tmp_path: Path) -> None:
    tasks = tmp_path / "buggy_task.py"
    tasks.write_text(USER_TASK)
    out_dir = tmp_path / "runs"
    with FakeLLMServer([], default=DONE, api_key=None) as srv:
        result = CliRunner().invoke(
            app,
            ["run", "--task", "hostile_check_bug", "--tasks-from", str(tasks), "--no-video",
             "--attempts", "1", "--llm", "vllm:test-model", "--base-url", srv.openai_base_url,
             "--record", str(out_dir)],
        )  # fmt: skip
    assert result.exit_code == EXIT_HARNESS_ERROR, result.output[-2000:]
    [path] = out_dir.glob("hostile_check_bug-*.json")
    record = load_record(path)
    assert record.end_reason == "harness_error" == record.attempts[-1].end_reason
    assert record.error == "RuntimeError: a bug in the check [/bold] \x1b]0;title\x07"
    assert record.attempts[0].turns[0].reply == DONE  # what had happened so far
    assert f"record:{path}" in "".join(result.output.split())
    assert "\x1b" not in result.output and "[/bold]" in result.output
    assert path.with_suffix(".error.txt").is_file()


def test_records_are_never_overwritten(tmp_path: Path) -> None:
    for robot in ("panda", "sawyer", "panda"):
        result = CliRunner().invoke(
            app,
            ["run", "--task", TASK, "--no-video", "--llm", "reference", "--robot", robot,
             "--record", str(tmp_path), "--json"],
        )  # fmt: skip
        assert result.exit_code == EXIT_RAN, result.output[-2000:]
    names = sorted(p.name for p in tmp_path.glob("*.json"))
    assert len(names) == 3 and sum("-sawyer-" in n for n in names) == 1
    record = load_record(tmp_path / names[0])
    with pytest.raises(FileExistsError, match="never overwritten"):
        record.save(tmp_path / names[0])


def test_typed_commands_of_two_sessions_never_share_a_name() -> None:
    ids = []
    for robot in ("panda", "panda", "sawyer"):
        with SessionRunner(
            get_task(TASK), None, config=EpisodeConfig(video=False, robot=robot)
        ) as s:
            ids.append(s.id)
    assert len(set(ids)) == 3 and "-sawyer-" in ids[2] and "-panda-" in ids[0]


def test_the_record_is_capped_in_size_with_markers(tmp_path: Path) -> None:
    record = run_episode(TASK, None, config=EpisodeConfig(video=False, max_attempts=1))
    huge = record.model_copy(update={"instruction": "z" * 3_000_000})
    text = huge.to_json(max_chars=1_000_000)
    assert len(text) <= 1_000_000
    path = huge.model_copy().save(tmp_path / "r.json")  # the default cap holds 3 MB whole
    assert load_record(path).instruction == huge.instruction
    data = json.loads(text)
    assert data["capped_from_chars"] > 3_000_000
    assert "characters cut here (the record keeps at most" in data["instruction"]


# ---- Ctrl-C and SIGTERM ---------------------------------------------------------------


def _interrupted(tmp: Path, signum: int) -> None:
    release, asked = threading.Event(), threading.Event()

    def slow(req: RecordedRequest) -> str:
        asked.set()
        release.wait(60)  # the model "thinks" until the test has sent its signal
        return DONE

    first = "```python\nprint('step one')\n```"
    with FakeLLMServer([first, slow], default=DONE, api_key=None) as srv:
        env = {**os.environ, "OPENAI_API_KEY": "k", "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
        env.pop("TRAJGEN_LLM", None)
        argv = [
            sys.executable, "-c", "from trajgen.cli import main; main()", "run", "--task", TASK,
            "--attempts", "1", "--llm", "vllm:test-model", "--base-url", srv.openai_base_url,
            "--record", str(tmp),
        ]  # fmt: skip
        # as from a terminal: a suite started in the background (`make test &`) ignores
        # SIGINT, and a program started with SIGINT ignored keeps ignoring it
        previous = signal.signal(signal.SIGINT, signal.default_int_handler)
        try:
            proc = subprocess.Popen(argv, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
        finally:
            signal.signal(signal.SIGINT, previous)
        try:
            # the server records a request once answered: wait for the call in flight
            deadline = time.monotonic() + 300
            while not asked.is_set() and proc.poll() is None and time.monotonic() < deadline:
                time.sleep(0.1)
            assert asked.is_set(), proc.communicate(timeout=60)[0].decode()[-3000:]
            proc.send_signal(signum)
            out, _ = proc.communicate(timeout=120)
        finally:
            release.set()
            if proc.poll() is None:
                proc.kill()
    text = out.decode("utf-8", "replace")
    assert proc.returncode == EXIT_INTERRUPTED, text[-2000:]
    [path] = tmp.glob("*.json")
    assert f"record:{path}" in "".join(text.split())
    record = load_record(path)
    assert record.end_reason == "interrupted" and record.attempts[0].turns[0].reply == first
    assert record.video is None and not path.with_suffix(".mp4").exists()
    assert record.error is not None and record.error.startswith("KeyboardInterrupt")


@pytest.mark.slow
def test_ctrl_c_writes_the_record_as_interrupted_and_exits_130(tmp_path: Path) -> None:
    _interrupted(tmp_path, signal.SIGINT)


@pytest.mark.slow
def test_sigterm_writes_the_record_as_interrupted_and_exits_130(tmp_path: Path) -> None:
    _interrupted(tmp_path, signal.SIGTERM)
