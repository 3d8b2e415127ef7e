"""The Python API used as a user would: import trajgen, run, look at the Episode."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

import trajgen
from fakes.llm_server import FakeLLMServer, RecordedRequest
from trajgen.agent.nomodel import NoModelError
from trajgen.llm import make_llm

DETECT = "Let me look.\n```python\ndetect_object('apple')\n```"
DONE = "Done.\n```python\ntask_completed()\n```"


def _reply(req: RecordedRequest) -> str:
    last = str(req.messages[-1]["content"])
    return DETECT if "The task:" in last else DONE


def test_import_is_light() -> None:
    code = (
        "import sys, trajgen\n"
        "print(sorted(m for m in sys.modules if m.startswith(('trajgen', 'mujoco', 'numpy'))))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "['trajgen']"


def test_tasks_kinds_and_checks() -> None:
    ids = [t.id for t in trajgen.all_tasks()]
    assert "place_apple_in_bowl" in ids and len(ids) >= 30
    assert {t.id for t in trajgen.all_tasks("articulated")} <= set(ids)
    apple = next(k for k in trajgen.kinds() if k.kind == "apple")
    assert apple.placement == "free" and apple.size_m[2] == pytest.approx(0.074)
    assert "on_top_of" in [c.name for c in trajgen.checks()]


def test_a_benchmark_task_with_the_scripted_reference(tmp_path: Path) -> None:
    ep = trajgen.run("place_apple_in_bowl", llm="reference", out_dir=tmp_path, video=False)
    assert isinstance(ep, trajgen.Episode)
    assert ep.success is True and ep.verdict is True and ep.record.scripted_reference
    assert ep.record_path is not None and ep.record_path.is_file()
    assert "ground truth success" in ep.summary()


def test_the_loop_modes_are_keywords() -> None:
    ep = trajgen.run(
        "push_can_right", llm="reference", out_dir=None, attempts=1, loop="paper",
        track="paper", between_attempts="arm-home",
    )  # fmt: skip
    config = ep.record.config
    assert (config.loop, config.track, config.between_attempts) == ("paper", "paper", "arm-home")
    assert ep.record.attempts[0].tracks.startswith("can: positions and orientations")


def test_a_free_form_instruction_has_no_ground_truth(tmp_path: Path) -> None:
    with FakeLLMServer(default=_reply) as srv:
        llm = make_llm(
            "openai:test-model",
            base_url=srv.openai_base_url,
            env={"OPENAI_API_KEY": srv.api_key or ""},
        )
        ep = trajgen.run(
            instruction="touch the apple", scene="red apple, bowl", llm=llm, out_dir=tmp_path
        )
    assert ep.success is None and ep.verdict is True
    assert ep.record.success_ground_truth is None
    assert ep.record.task_source == "free-form instruction on the scene 'red apple, bowl'"
    assert ep.video is not None and ep.video.is_file()
    frames = ep.frames(every=5)
    assert frames and frames[0].ndim == 3 and frames[0].dtype.name == "uint8"
    assert ep.show() is None  # no IPython here: prints the summary and the video's path


def test_the_reference_refuses_a_free_form_instruction() -> None:
    with pytest.raises(NoModelError, match=r"only solves the benchmark tasks.*--llm"):
        trajgen.run(instruction="juggle", scene="apple", llm="reference", out_dir=None)
    with pytest.raises(ValueError, match="exactly one of scene= or scene_from="):
        trajgen.run(instruction="juggle", llm="reference")


def test_a_session_continues_from_the_last_command(tmp_path: Path) -> None:
    with FakeLLMServer(default=_reply) as srv:
        llm = make_llm(
            "openai:test-model",
            base_url=srv.openai_base_url,
            env={"OPENAI_API_KEY": srv.api_key or ""},
        )
        with trajgen.Session(scene="apple, bowl", llm=llm, out_dir=tmp_path, video=False) as s:
            first = s.run("pick up the apple")
            second = s.run("put it back")
            s.save(tmp_path / "session.json")
        last_request = srv.chat_requests[-2].messages  # the judge's prompt is the very last
    assert first.verdict is True and second.verdict is True
    assert any("pick up the apple" in str(m["content"]) for m in last_request[:-3])
    assert (tmp_path / "session.json").is_file()
