"""`trajgen chat` at a real (pseudo-)terminal, against a stand-in model endpoint.

The chat runs as a separate program on a pty and talks to FakeLLMServer through the
real openai SDK; the test types commands and Ctrl-C as a person would.
"""

from __future__ import annotations

import json
import os
import signal
import sys
import time
from pathlib import Path
from typing import Any

from fakes.llm_server import FakeLLMServer, RecordedRequest
from fakes.terminal import Terminal, TerminalTimeoutError

FIRST = "pick up the apple"
SECOND = "put the apple in the bowl"
SLOW = "wave slowly"
PROMPT = r"trajgen> "

DETECT = "I look at the table first.\n```python\ndetect_object('apple')\n```"
DONE = "Done.\n```python\ntask_completed()\n```"
LONG_MOTION = (
    "LONG-MOTION-STARTS: a slow wave from side to side, looking at the apple in between.\n"
    "```python\n"
    "import numpy as np\n"
    "for k in range(220):\n"
    "    execute_trajectory([[0.1 * np.sin((10 * k + i) / 100), 0.35, 0.4, 0.0]\n"
    "                        for i in range(10)])\n"
    "    detect_object('apple')\n"
    "task_completed()\n```"
)
"""A block that moves for 110 s of simulated time (under the 120 s a block may run the
world), in short motions between camera detections: seconds of wall time on any machine."""


def _reply(req: RecordedRequest) -> str:
    """Answer like a model would: detection on a new command, then done; the judge's
    prompt (it offers task_failed) is answered with task_completed()."""
    last = str(req.messages[-1]["content"])
    if "task_failed" in last:
        return DONE
    if SLOW in last:
        return LONG_MOTION
    if FIRST in last or SECOND in last:
        return DETECT
    return DONE


def _chat(url: str, key: str, tmp: Path) -> Terminal:
    env = {
        **os.environ,
        "OPENAI_API_KEY": key,
        "HOME": str(tmp),
        "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"),
    }
    env.pop("TRAJGEN_LLM", None)
    argv = [
        sys.executable, "-c", "from trajgen.cli import main; main()", "chat",
        "--scene", "red apple, bowl", "--llm", "openai:test-model", "--base-url", url,
        "--record", str(tmp / "runs"), "--no-video",
    ]  # fmt: skip
    return Terminal(argv, env=env)


def _session_record(tmp: Path) -> dict[str, Any]:
    records = [json.loads(p.read_text()) for p in (tmp / "runs").glob("session-*.json")]
    [data] = [r for r in records if r.get("kind") == "session"]
    return dict(data)


def test_two_commands_in_a_row_the_second_continues_the_first(tmp_path: Path) -> None:
    with (
        FakeLLMServer(default=_reply) as srv,
        _chat(srv.openai_base_url, srv.api_key or "", tmp_path) as t,
    ):
        t.expect(PROMPT, timeout=120)
        t.send_line(FIRST)
        t.expect(r"model's verdict: success; ground truth: none", timeout=120)
        t.expect(PROMPT)
        t.send_line(SECOND)
        t.expect(r"model's verdict: success", timeout=120)
        t.expect(PROMPT)
        t.send_line("/quit")
        assert t.wait() == 0
        requests = list(srv.chat_requests)
    second = next(r for r in requests if SECOND in str(r.messages[-1]["content"]))
    history = [str(m["content"]) for m in second.messages]
    # the same conversation: the first command, its detection and its output come before
    assert any(FIRST in h for h in history[:-1])
    assert DETECT in history
    assert any(h.startswith("Your code ran") and "apple: position" in h for h in history)
    # the new command states how the last one ended and where the arm is now
    assert f"The previous command ('{FIRST}') ended: model judged success" in history[-1]
    assert "The gripper is now at [" in history[-1]
    record = _session_record(tmp_path)
    assert [c["instruction"] for c in record["commands"]] == [FIRST, SECOND]
    for c in record["commands"]:
        assert c["record"]["success_ground_truth"] is None
        assert c["record"]["success_model"] is True


def _interrupt_at_the_prompt(t: Terminal) -> None:
    """Ctrl-C at the idle prompt, which answers with a hint and stays."""
    time.sleep(0.5)  # the prompt is drawn a moment before readline waits for a key
    for press in range(3):
        # CPython's readline checks for signals only when select() is interrupted: a
        # SIGINT that lands just before it waits until the next key, so a press lost
        # that way is pressed again (both then make one KeyboardInterrupt)
        t.send_interrupt()
        try:
            t.expect(r"Ctrl-C again", timeout=30)  # a press answered late is not pressed again
            return
        except TerminalTimeoutError:
            assert press < 2, "Ctrl-C at the idle prompt did nothing, three times"


def _interrupt_to_leave(t: Terminal) -> int:
    """The second Ctrl-C at the prompt: the chat exits; its exit code."""
    t.expect(PROMPT, timeout=30)
    for press in range(3):
        time.sleep(0.5)  # as above: a press before readline waits is pressed again
        t.send_interrupt()
        try:
            t.expect("session record", timeout=60)  # the chat is leaving: saves, then exits
            return t.wait()
        except TerminalTimeoutError:
            assert press < 2, "the second Ctrl-C did not end the chat, three times"
    raise AssertionError("unreachable")


def test_ctrl_c_works_at_the_prompt_when_started_with_sigint_ignored(tmp_path: Path) -> None:
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)  # what the chat inherits
    try:
        with (
            FakeLLMServer(default=_reply) as srv,
            _chat(srv.openai_base_url, srv.api_key or "", tmp_path) as t,
        ):
            signal.signal(signal.SIGINT, previous)  # the chat has started: only it inherits
            t.expect(PROMPT, timeout=120)
            _interrupt_at_the_prompt(t)
            assert _interrupt_to_leave(t) == 130
    finally:
        signal.signal(signal.SIGINT, previous)


def test_ctrl_c_stops_the_motion_and_returns_to_the_prompt(tmp_path: Path) -> None:
    with (
        FakeLLMServer(default=_reply) as srv,
        _chat(srv.openai_base_url, srv.api_key or "", tmp_path) as t,
    ):
        t.expect(PROMPT, timeout=120)
        t.send_line(SLOW)
        t.expect("LONG-MOTION-STARTS", timeout=120)
        time.sleep(0.5)  # a stop asked before the first motion stops that motion
        t.send_interrupt()
        t.expect("stopping the motion", timeout=30)
        t.expect("stopped: the arm holds where it is", timeout=60)
        t.expect(PROMPT)
        t.send_line("/scene")
        t.expect("gripper at", timeout=30)
        t.expect(PROMPT, timeout=30)
        _interrupt_at_the_prompt(t)
        assert _interrupt_to_leave(t) == 130
    record = _session_record(tmp_path)
    [command] = record["commands"]
    episode = command["record"]
    assert episode["end_reason"] == "stopped"
    [block] = episode["attempts"][-1]["turns"][-1]["blocks"]
    assert "MotionStoppedError" in (block["error"] or "")
    # the motion ended early: well before the 2200 poses x 0.05 s it asked for
    assert episode["timings"]["sim_s"] < 100.0
