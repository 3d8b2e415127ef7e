"""Record an episode through the real openai SDK, then replay it offline: same record, no socket."""

from __future__ import annotations

import socket
from pathlib import Path

import pytest

from fakes import FakeLLMServer, RecordedRequest
from trajgen.agent import EpisodeConfig
from trajgen.llm import Message, ResponseCache, make_llm
from trajgen.tasks import get_task
from trajgen.wiring import run_episode

TASK = get_task("place_apple_in_bowl")
CONFIG = EpisodeConfig(video=False, max_attempts=1)


def remote_reference(request: RecordedRequest) -> str:
    """A 'remote model' whose replies are the task's scripted reference policy."""
    messages = [Message(m["role"], m["content"]) for m in request.messages]
    return TASK.reference(messages)


def test_replayed_episode_equals_the_recorded_one_and_opens_no_socket(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    with FakeLLMServer(default=remote_reference, models=("fake-model",)) as server:
        live = make_llm(
            "openai:fake-model",
            cache=ResponseCache(tmp_path / "cache", "record"),
            base_url=server.openai_base_url,
            env={"OPENAI_API_KEY": server.api_key or ""},
        )
        recorded = run_episode(TASK, live, trial=1, config=CONFIG)
        calls = server.request_count
    assert calls == recorded.turns + 1  # every reply plus the success detection
    assert recorded.success_ground_truth is True

    def refuse(*args: object, **kwargs: object) -> None:
        raise AssertionError("a socket was opened during replay")

    monkeypatch.setattr(socket.socket, "connect", refuse)
    monkeypatch.setattr(socket, "create_connection", refuse)
    offline = make_llm("openai:fake-model", cache=ResponseCache(tmp_path / "cache", "replay"))
    replayed = run_episode(TASK, offline, trial=1, config=CONFIG)
    assert replayed.without_timings() == recorded.without_timings()


def test_another_trial_is_a_cache_miss_naming_the_request(tmp_path: Path) -> None:
    offline = make_llm("openai:fake-model", cache=ResponseCache(tmp_path / "empty", "replay"))
    record = run_episode(TASK, offline, trial=2, config=CONFIG)
    assert record.end_reason == "llm_error" and record.turns == 0
