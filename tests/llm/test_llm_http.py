"""The real openai and anthropic SDKs against the local fake server."""

from __future__ import annotations

import json
import logging
import socket
import time
from pathlib import Path

import pytest

from fakes import FakeError, FakeLLMServer, FakeReply, RecordedRequest
from trajgen.llm import (
    GenerationParams,
    LLMAuthError,
    LLMError,
    LLMUnavailableError,
    Message,
    ModelNotFoundError,
    ResponseCache,
    RetryPolicy,
    make_llm,
)
from trajgen.llm.anthropic_backend import EMPTY_TURN_TEXT

FAST = RetryPolicy(max_retries=3, base_delay_s=0.01, max_delay_s=0.05)
PARAMS = GenerationParams(temperature=0.0, max_tokens=256)
SYSTEM = Message("system", "You control a robot arm. " * 60)


def _openai(srv: FakeLLMServer, model: str = "test-model", **kw: object):  # type: ignore[no-untyped-def]
    env = {"OPENAI_API_KEY": str(kw.pop("key", srv.api_key))}
    return make_llm(f"openai:{model}", base_url=srv.openai_base_url, env=env, retry=FAST, **kw)  # type: ignore[arg-type]


def _anthropic(srv: FakeLLMServer, model: str = "test-model", **kw: object):  # type: ignore[no-untyped-def]
    env = {"ANTHROPIC_API_KEY": str(kw.pop("key", srv.api_key))}
    return make_llm(
        f"anthropic:{model}", base_url=srv.anthropic_base_url, env=env, retry=FAST, **kw
    )  # type: ignore[arg-type]


BACKENDS = {"openai": _openai, "anthropic": _anthropic}


@pytest.mark.parametrize("api", sorted(BACKENDS))
def test_multi_turn_conversation_sends_every_turn(api: str) -> None:
    def echo_turns(req: RecordedRequest) -> str:
        return f"turn {len(req.messages)}"

    with FakeLLMServer(default=echo_turns) as srv:
        llm = BACKENDS[api](srv)
        history = [SYSTEM, Message("user", "Task: pick up the can.")]
        first = llm.complete(history, params=PARAMS)
        history += [
            Message("assistant", first.text),
            Message("user", "detected: can at [0.1, 0.4]"),
        ]
        second = llm.complete(history, params=PARAMS)
        sent = srv.chat_requests[-1]

    n_system = 1 if api == "openai" else 0  # anthropic: the system prompt is not a message
    assert (first.text, second.text) == (f"turn {1 + n_system}", f"turn {3 + n_system}")
    roles = [m["role"] for m in sent.messages]
    contents = [m["content"] for m in sent.messages]
    if api == "openai":
        assert roles == ["system", "user", "assistant", "user"]
        assert contents[0] == SYSTEM.content
    else:  # the system prompt travels in its own field, marked for provider-side caching
        assert roles == ["user", "assistant", "user"]
        assert sent.system == [
            {"type": "text", "text": SYSTEM.content, "cache_control": {"type": "ephemeral"}}
        ]
    assert contents[-1] == "detected: can at [0.1, 0.4]"
    assert second.provider == api and second.model == "test-model" and not second.cached
    assert second.usage.prompt_tokens > first.usage.prompt_tokens > 0
    assert second.usage.completion_tokens > 0 and second.latency_s > 0


@pytest.mark.parametrize("api", sorted(BACKENDS))
def test_an_empty_user_turn_goes_as_the_api_takes_it(api: str) -> None:
    # the paper loop answers a block that printed nothing with an empty message
    with FakeLLMServer(default="ok") as srv:
        llm = BACKENDS[api](srv)
        history = [SYSTEM, Message("user", "Task."), Message("assistant", "a"), Message("user", "")]
        assert llm.complete(history, params=PARAMS).text == "ok"
        last = srv.chat_requests[-1].texts()[-1]
    assert last == ("" if api == "openai" else EMPTY_TURN_TEXT)


@pytest.mark.parametrize("api", sorted(BACKENDS))
def test_a_conversation_that_opens_with_the_system_message_alone_is_sent(api: str) -> None:
    # the paper loop's first request is one system message (the prompt ending with the task),
    # and the model's first reply follows it directly
    with FakeLLMServer(default="ok") as srv:
        llm = BACKENDS[api](srv)
        assert llm.complete([SYSTEM], params=PARAMS).text == "ok"
        alone = srv.chat_requests[-1]
        history = [SYSTEM, Message("assistant", "a"), Message("user", "")]
        assert llm.complete(history, params=PARAMS).text == "ok"
        later = srv.chat_requests[-1]
    if api == "openai":
        assert [m["role"] for m in alone.messages] == ["system"]
        assert [m["role"] for m in later.messages] == ["system", "assistant", "user"]
    else:  # the Messages API needs a user turn first: a placeholder, the system text apart
        assert [m["role"] for m in alone.messages] == ["user"]
        assert alone.texts() == [EMPTY_TURN_TEXT]
        assert [m["role"] for m in later.messages] == ["user", "assistant", "user"]
        assert later.system[0]["text"] == SYSTEM.content


@pytest.mark.parametrize("api", sorted(BACKENDS))
def test_provider_prompt_cache_tokens_are_recorded(api: str) -> None:
    with FakeLLMServer(["a", "b"]) as srv:
        llm = BACKENDS[api](srv)
        first = llm.complete([SYSTEM, Message("user", "one")], params=PARAMS)
        second = llm.complete([SYSTEM, Message("user", "two")], params=PARAMS)
    assert first.usage.cached_tokens == 0
    assert 0 < second.usage.cached_tokens < second.usage.prompt_tokens
    if api == "anthropic":
        assert first.usage.cache_write_tokens == second.usage.cached_tokens
        assert first.usage.prompt_tokens == second.usage.prompt_tokens


@pytest.mark.parametrize("api", sorted(BACKENDS))
@pytest.mark.parametrize("status", [429, 500, 503])
def test_transient_errors_are_retried(api: str, status: int) -> None:
    with FakeLLMServer([FakeError(status), FakeError(status), "finally"]) as srv:
        llm = BACKENDS[api](srv)
        out = llm.complete([Message("user", "hi")], params=PARAMS)
        statuses = [r.status for r in srv.chat_requests]
    assert out.text == "finally"
    assert statuses == [status, status, 200]


def test_retries_give_up_with_the_reasons() -> None:
    with FakeLLMServer(default=FakeError(500, "backend on fire")) as srv:
        llm = _openai(srv)
        with pytest.raises(LLMUnavailableError, match=r"4 request.*3 retries.*backend on fire"):
            llm.complete([Message("user", "hi")], params=PARAMS)
        assert srv.request_count == FAST.max_retries + 1


def test_timeouts_are_retried() -> None:
    # the first answer comes long after the timeout; the second well within it, even on a
    # loaded machine
    def slow(req: RecordedRequest) -> str:
        time.sleep(10.0)
        return "too late"

    with FakeLLMServer([slow, "in time"]) as srv:
        llm = _openai(srv, timeout_s=2.0)
        assert llm.complete([Message("user", "hi")], params=PARAMS).text == "in time"


def test_no_server_is_a_clear_error() -> None:
    with FakeLLMServer() as srv:
        url = srv.openai_base_url
    llm = make_llm(
        "ollama:llama3.1", base_url=url, retry=RetryPolicy(max_retries=1, base_delay_s=0.01)
    )
    with pytest.raises(LLMUnavailableError, match="is the server running"):
        llm.complete([Message("user", "hi")], params=PARAMS)


def test_quota_exhaustion_is_not_retried() -> None:
    with FakeLLMServer(
        [FakeError(429, "You exceeded your quota", code="insufficient_quota")]
    ) as srv:
        with pytest.raises(LLMError, match="no quota left"):
            _openai(srv).complete([Message("user", "hi")], params=PARAMS)
        assert srv.request_count == 1


@pytest.mark.parametrize("api", sorted(BACKENDS))
def test_bad_credentials_name_the_variable_never_the_key(
    api: str, caplog: pytest.LogCaptureFixture
) -> None:
    wrong = "sk-wrong-secret-value-4242"
    caplog.set_level(logging.DEBUG)
    with FakeLLMServer(["never sent"]) as srv:
        llm = BACKENDS[api](srv, key=wrong)
        with pytest.raises(LLMAuthError) as info:
            llm.complete([Message("user", "hi")], params=PARAMS)
        assert srv.request_count == 1  # credentials are not retried
    var = "OPENAI_API_KEY" if api == "openai" else "ANTHROPIC_API_KEY"
    assert "HTTP 401" in str(info.value) and var in str(info.value)
    assert wrong not in str(info.value)
    assert wrong not in caplog.text


@pytest.mark.parametrize("api", sorted(BACKENDS))
def test_unknown_model_lists_the_served_ones(api: str) -> None:
    with FakeLLMServer(models=("model-a", "model-b")) as srv:
        llm = BACKENDS[api](srv, model="model-c")
        with pytest.raises(ModelNotFoundError, match=r"'model-c'.*HTTP 404.*model-a, model-b"):
            llm.complete([Message("user", "hi")], params=PARAMS)


def test_params_reach_the_wire() -> None:
    params = GenerationParams(temperature=0.3, max_tokens=77, top_p=0.9, seed=5, stop=("END",))
    with FakeLLMServer([FakeReply("cut", finish_reason="length")]) as srv:
        out = _openai(srv).complete([Message("user", "hi")], params=params)
        body = srv.chat_requests[0].body
    assert out.stop_reason == "length"
    assert (body["temperature"], body["top_p"], body["seed"], body["stop"]) == (
        0.3,
        0.9,
        5,
        ["END"],
    )
    assert body["max_tokens"] == 77  # custom base URL: the compatible servers' field name


class _NoSockets:
    """Fail any attempt to open a network connection while active."""

    def __init__(self, monkeypatch: pytest.MonkeyPatch) -> None:
        self.attempts: list[object] = []

        def refuse(sock: socket.socket, address: object) -> None:
            self.attempts.append(address)
            raise OSError(f"test forbids network access (to {address!r})")

        monkeypatch.setattr(socket.socket, "connect", refuse)
        monkeypatch.setattr(socket.socket, "connect_ex", refuse)
        monkeypatch.setattr(socket, "create_connection", lambda *a, **k: refuse(None, a))  # type: ignore[arg-type]


@pytest.mark.parametrize("api", sorted(BACKENDS))
def test_record_then_replay_with_the_server_stopped(
    api: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    key = "sk-recording-secret-9876"
    replies = ["I will detect the can first.", "Now the trajectory.", "task_completed()"]
    conversation = [SYSTEM, Message("user", "Task: lift the can.")]
    recorded = []
    with FakeLLMServer(replies, api_key=key) as srv:
        llm = BACKENDS[api](srv, key=key, cache=ResponseCache(tmp_path, "record"))
        for i in range(3):
            out = llm.complete(conversation, params=PARAMS)
            recorded.append(out)
            conversation = [
                *conversation,
                Message("assistant", out.text),
                Message("user", f"output {i}"),
            ]
        assert srv.request_count == 3

    files = sorted(tmp_path.rglob("*.json"))
    assert len(files) == 3
    for f in files:
        text = f.read_text()
        assert key not in text and "127.0.0.1" not in text
        assert json.loads(text)["provider"] == api

    guard = _NoSockets(monkeypatch)
    replay = make_llm(f"replay:{api}:test-model", cache=ResponseCache(tmp_path, "replay"))
    conversation = [SYSTEM, Message("user", "Task: lift the can.")]
    for i, original in enumerate(recorded):
        out = replay.complete(conversation, params=PARAMS)
        assert out.cached
        assert (out.text, out.usage, out.provider, out.model, out.stop_reason) == (
            original.text,
            original.usage,
            original.provider,
            original.model,
            original.stop_reason,
        )
        conversation = [
            *conversation,
            Message("assistant", out.text),
            Message("user", f"output {i}"),
        ]
    assert guard.attempts == []

    # the same live spec with a replay-mode cache needs no key and builds no client
    live_spec = make_llm(f"{api}:test-model", cache=ResponseCache(tmp_path, "replay"), env={})
    first = live_spec.complete([SYSTEM, Message("user", "Task: lift the can.")], params=PARAMS)
    assert first.text == replies[0]
    assert guard.attempts == []


def test_record_mode_answers_repeats_from_disk(tmp_path: Path) -> None:
    with FakeLLMServer(["only once"]) as srv:
        llm = _openai(srv, cache=ResponseCache(tmp_path, "record"))
        a = llm.complete([Message("user", "hi")], params=PARAMS)
        b = llm.complete([Message("user", "hi")], params=PARAMS)
        c_params = GenerationParams(temperature=0.0, max_tokens=256, seed=1)
        srv.push("second trial")
        c = llm.complete([Message("user", "hi")], params=c_params)
        assert srv.request_count == 2
    assert (a.cached, b.cached, c.cached) == (False, True, False)
    assert a.text == b.text == "only once" and c.text == "second trial"


@pytest.mark.parametrize("api", sorted(BACKENDS))
def test_backends_share_one_http_client_and_each_reaches_its_own_server(api: str) -> None:
    with FakeLLMServer(default="from one") as one, FakeLLMServer(default="from two") as two:
        first, second = BACKENDS[api](one), BACKENDS[api](two)
        assert first._client._client is second._client._client  # the SDKs' httpx client
        history = [SYSTEM, Message("user", "hello")]
        assert first.complete(history, params=PARAMS).text == "from one"
        assert second.complete(history, params=PARAMS).text == "from two"
        assert len(one.requests) == len(two.requests) == 1
