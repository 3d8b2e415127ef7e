"""The response cache: keys, files on disk, modes, and the replay backend's misses."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import pytest

from trajgen.llm import (
    CacheMissError,
    GenerationParams,
    LLMConfigError,
    Message,
    ResponseCache,
    ScriptedLLM,
    as_cache_mode,
    make_llm,
    request_key,
)
from trajgen.llm.caching import CachedLLM

MSGS = (Message("system", "prompt"), Message("user", "Task: open the drawer"))
P = GenerationParams()


def test_key_depends_on_every_part_of_the_request() -> None:
    base = request_key("openai", "gpt-4o", MSGS, P)
    variants = [
        request_key("gemini", "gpt-4o", MSGS, P),
        request_key("openai", "gpt-4o-mini", MSGS, P),
        request_key("openai", "gpt-4o", (*MSGS[:1], Message("user", "Task: open the door")), P),
        request_key("openai", "gpt-4o", (Message("user", "prompt"), MSGS[1]), P),
        request_key("openai", "gpt-4o", MSGS, replace(P, temperature=0.5)),
        request_key("openai", "gpt-4o", MSGS, replace(P, seed=3)),
        request_key("openai", "gpt-4o", MSGS, replace(P, max_tokens=10)),
        request_key("openai", "gpt-4o", MSGS, replace(P, stop=("x",))),
    ]
    assert len({base, *variants}) == len(variants) + 1
    assert request_key("openai", "gpt-4o", list(MSGS), GenerationParams()) == base
    assert len(base) == 64 and int(base, 16) >= 0


def test_entries_are_small_sorted_json_files(tmp_path: Path) -> None:
    llm = CachedLLM(ScriptedLLM(["reply one"], model="m/with:odd chars"), ResponseCache(tmp_path))
    out = llm.complete(MSGS, params=P)
    (path,) = tmp_path.rglob("*.json")
    key = request_key("scripted", "m/with:odd chars", MSGS, P)
    assert path == tmp_path / "scripted" / "m_with_odd_chars" / f"{key}.json"
    text = path.read_text()
    data = json.loads(text)
    assert text == json.dumps(data, indent=2, sort_keys=True, ensure_ascii=False) + "\n"
    assert data["response"]["text"] == "reply one"
    assert data["request"] == {
        "n_messages": 2,
        "last_message": {"role": "user", "content": MSGS[1].content},
    }
    assert "prompt" not in json.dumps(data["request"])  # only the last message is kept
    assert data["response"]["usage"]["completion_tokens"] == out.usage.completion_tokens


def test_off_mode_neither_reads_nor_writes(tmp_path: Path) -> None:
    CachedLLM(ScriptedLLM(["a"]), ResponseCache(tmp_path, "record")).complete(MSGS, params=P)
    off = ResponseCache(tmp_path, "off")
    scripted = ScriptedLLM(["b"])
    assert make_llm("scripted", replies=["b"], cache=off).complete(MSGS, params=P).text == "b"
    assert off.get("scripted", "scripted", request_key("scripted", "scripted", MSGS, P)) is None
    assert scripted.remaining == 1
    assert len(list(tmp_path.rglob("*.json"))) == 1


def test_replay_miss_names_the_hash_and_first_words(tmp_path: Path) -> None:
    replay = make_llm("replay:openai:gpt-4o", cache=ResponseCache(tmp_path, "replay"))
    msgs = (Message("user", "Detected objects: red cube at [0.1, 0.5, 0.02], size 4 cm"),)
    with pytest.raises(CacheMissError) as info:
        replay.complete(msgs, params=P)
    key = request_key("openai", "gpt-4o", msgs, P)
    assert info.value.key == key
    assert key[:16] in str(info.value)
    assert "Detected objects: red cube at" in str(info.value)
    assert "openai:gpt-4o" in str(info.value)


def test_record_replay_roundtrip_keeps_everything_but_timing(tmp_path: Path) -> None:
    recorder = make_llm("scripted", replies=["x = 1", "done"], cache=ResponseCache(tmp_path))
    first = recorder.complete(MSGS, params=P)
    convo = (*MSGS, Message("assistant", first.text), Message("user", "ok"))
    second = recorder.complete(convo, params=P)
    replay = make_llm("replay:scripted", cache=ResponseCache(tmp_path, "replay"))
    for original, msgs in ((first, MSGS), (second, convo)):
        again = replay.complete(msgs, params=P)
        assert again.cached and not original.cached
        assert replace(again, latency_s=0.0, cached=False) == replace(original, latency_s=0.0)


def test_replay_cache_mode_with_a_live_spec_needs_no_key(tmp_path: Path) -> None:
    cache = ResponseCache(tmp_path, "replay")
    llm = make_llm("gemini:gemini-2.5-pro", cache=cache, env={})
    assert llm.name == "replay:gemini:gemini-2.5-pro"
    with pytest.raises(CacheMissError):
        llm.complete(MSGS, params=P)


def test_malformed_entry_is_reported_with_its_path(tmp_path: Path) -> None:
    cache = ResponseCache(tmp_path)
    key = request_key("scripted", "scripted", MSGS, P)
    path = cache.path_for("scripted", "scripted", key)
    path.parent.mkdir(parents=True)
    path.write_text(json.dumps({"format": 1, "key": key}))
    with pytest.raises(LLMConfigError, match="malformed"):
        cache.get("scripted", "scripted", key)


def test_bad_mode_and_replay_without_cache_are_config_errors(tmp_path: Path) -> None:
    with pytest.raises(LLMConfigError, match="record, replay, off"):
        ResponseCache(tmp_path, "write")  # type: ignore[arg-type]
    with pytest.raises(LLMConfigError, match="needs a response cache"):
        make_llm("replay:openai:gpt-4o")


def test_cache_mode_is_checked_at_the_boundary_naming_the_valid_modes(tmp_path: Path) -> None:
    assert as_cache_mode("replay") == "replay"
    with pytest.raises(LLMConfigError, match="mode 'replau'; valid modes: record, replay, off"):
        as_cache_mode("replau")
    with pytest.raises(LLMConfigError, match="valid modes: record, replay, off"):
        ResponseCache(tmp_path, "playback")  # type: ignore[arg-type]
