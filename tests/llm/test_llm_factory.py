"""Specs, the provider table, the default choice, and the stand-in backends."""

from __future__ import annotations

import sys

import pytest

from trajgen.llm import (
    PROVIDERS,
    GenerationParams,
    LLMConfigError,
    Message,
    OpenAICompatLLM,
    ScriptExhaustedError,
    choose_default_llm,
    make_llm,
    parse_spec,
)

P = GenerationParams()
PROVIDERS_IN_SPECS = [p.name for p in PROVIDERS.values() if p.in_spec]


@pytest.mark.parametrize(
    ("spec", "provider", "model", "replay"),
    [
        ("openai:gpt-4o", "openai", "gpt-4o", False),
        ("ollama:llama3.1:8b", "ollama", "llama3.1:8b", False),
        (
            "vllm:meta-llama/Llama-3.1-8B-Instruct",
            "vllm",
            "meta-llama/Llama-3.1-8B-Instruct",
            False,
        ),
        ("replay:gemini:gemini-2.5-pro", "gemini", "gemini-2.5-pro", True),
        ("scripted", "scripted", "scripted", False),
        ("reference", "reference", "policy", False),
        ("reference:lift_can", "reference", "lift_can", False),
    ],
)
def test_parse_spec(spec: str, provider: str, model: str, replay: bool) -> None:
    parsed = parse_spec(spec)
    assert (parsed.provider, parsed.model, parsed.replay) == (provider, model, replay)


def test_unknown_provider_lists_the_valid_ones() -> None:
    with pytest.raises(LLMConfigError) as info:
        parse_spec("mistral:large")
    for name in (*PROVIDERS_IN_SPECS, "replay:", "null", "near-miss"):
        assert name in str(info.value)
    with pytest.raises(LLMConfigError, match="names no model"):
        parse_spec("openai:")


@pytest.mark.parametrize(
    ("spec", "var"),
    [
        ("openai:gpt-4o", "OPENAI_API_KEY"),
        ("gemini:gemini-2.5-pro", "GEMINI_API_KEY or GOOGLE_API_KEY"),
        ("anthropic:claude-sonnet-4-5", "ANTHROPIC_API_KEY"),
    ],
)
def test_missing_key_names_the_variable(spec: str, var: str) -> None:
    with pytest.raises(LLMConfigError, match=var):
        make_llm(spec, env={})


@pytest.mark.parametrize("provider", ["ollama", "vllm", "llamacpp"])
def test_local_providers_need_no_key(provider: str) -> None:
    llm = make_llm(f"{provider}:some-model", env={})
    assert isinstance(llm, OpenAICompatLLM)
    assert llm.base_url == PROVIDERS[provider].base_url and llm.name == f"{provider}:some-model"


def test_gemini_reads_google_key_and_its_url() -> None:
    llm = make_llm("gemini:gemini-2.5-pro", env={"GOOGLE_API_KEY": "g"})
    assert isinstance(llm, OpenAICompatLLM)
    assert llm.base_url.startswith("https://generativelanguage.googleapis.com/")


@pytest.mark.parametrize(
    ("env", "spec", "reason"),
    [
        ({}, "reference", "no API key found"),
        ({"OPENAI_API_KEY": "k"}, "openai:gpt-4o", "OPENAI_API_KEY is set"),
        ({"GOOGLE_API_KEY": "k"}, "gemini:gemini-2.5-pro", "GOOGLE_API_KEY is set"),
        ({"ANTHROPIC_API_KEY": "k", "GEMINI_API_KEY": "k"}, "anthropic:", "ANTHROPIC_API_KEY"),
        ({"TRAJGEN_LLM": "ollama:qwen3", "OPENAI_API_KEY": "k"}, "ollama:qwen3", "TRAJGEN_LLM"),
        ({"OPENAI_API_KEY": "  "}, "reference", "not an LLM"),
    ],
)
def test_default_choice_says_why(env: dict[str, str], spec: str, reason: str) -> None:
    choice = choose_default_llm(env)
    assert choice.spec.startswith(spec) and reason in choice.reason
    assert choice.is_reference == (spec == "reference")


def test_missing_anthropic_package_is_a_clear_error(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "anthropic", None)
    with pytest.raises(LLMConfigError, match=r"pip install 'trajgen\[anthropic\]'"):
        make_llm("anthropic:claude-sonnet-4-5", env={"ANTHROPIC_API_KEY": "k"})


def test_scripted_replies_in_order_then_exhausted() -> None:
    llm = make_llm("scripted", replies=["one", lambda msgs: f"saw {len(msgs)} messages"])
    assert llm.kind == "scripted"
    assert llm.complete([Message("user", "a")], params=P).text == "one"
    out = llm.complete(
        [Message("user", "a"), Message("assistant", "one"), Message("user", "b")], params=P
    )
    assert out.text == "saw 3 messages" and out.usage.completion_tokens > 0
    with pytest.raises(ScriptExhaustedError, match="given 2"):
        llm.complete([Message("user", "c")], params=P)


def test_reference_policy_is_labelled_not_an_llm() -> None:
    def policy(messages: object) -> str:
        return "```python\ndetect_object('can')\n```"

    llm = make_llm("reference:lift_can", policy=policy)
    assert "not an LLM" in llm.name and "lift_can" in llm.name and llm.kind == "reference"
    out = llm.complete([Message("user", "Task: lift the can")], params=P)
    assert out.text.startswith("```python") and out.usage.total_tokens == 0
    assert out.provider == "reference"
    with pytest.raises(LLMConfigError, match="reference policy"):
        make_llm("reference")
    with pytest.raises(LLMConfigError, match="replies"):
        make_llm("scripted")


def test_message_and_params_validate() -> None:
    with pytest.raises(ValueError, match="system, user, assistant"):
        Message("tool", "x")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="max_tokens"):
        GenerationParams(max_tokens=0)
