"""The provider table: every provider's facts in one entry, read by every reader (specs,
keys, endpoints, limits, images, costs, the default choice), and no provider's name
branched on outside it."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

import trajgen
from trajgen.bench import estimate_cost
from trajgen.llm import (
    PROVIDERS,
    LLMConfigError,
    OpenAICompatLLM,
    Provider,
    choose_default_llm,
    make_llm,
    model_image_support,
    parse_spec,
)
from trajgen.llm.factory import SPEC_FORMS
from trajgen.llm.images import VISION_MARKERS
from trajgen.wiring import spec_kind

SRC = Path(trajgen.__file__).parent
MODELS = [p for p in PROVIDERS.values() if p.is_model]
CLOUD = [p for p in MODELS if not p.local]
LOCAL = [p for p in MODELS if p.local]


def _env(provider: Provider) -> dict[str, str]:
    return {var: "k" for var in provider.key_envs[:1]}


@pytest.mark.parametrize("provider", [p for p in MODELS if p.api == "openai"], ids=str)
def test_a_model_backend_is_built_from_its_entry(provider: Provider) -> None:
    llm = make_llm(f"{provider.name}:m", env=_env(provider))
    assert isinstance(llm, OpenAICompatLLM)
    assert (llm.provider, llm.base_url, llm.timeout_s) == (
        provider.name,
        provider.base_url,
        provider.timeout_s,
    )
    limits = None if llm.limiter is None else llm.limiter.limits
    assert limits == (None if provider.limits.unlimited else provider.limits)
    with_url = make_llm(f"{provider.name}:m", env=_env(provider), base_url="http://h:1/v1")
    assert isinstance(with_url, OpenAICompatLLM) and with_url.limiter is None


@pytest.mark.parametrize("provider", CLOUD, ids=str)
def test_a_cloud_provider_needs_its_key_and_is_priced(provider: Provider) -> None:
    assert provider.key_required and provider.priced and provider.default_model
    with pytest.raises(LLMConfigError, match=" or ".join(provider.key_envs)):
        make_llm(f"{provider.name}:m", env={})
    assert estimate_cost(f"{provider.name}:no-such-model", 1000, 0, 1000) is None


@pytest.mark.parametrize("provider", LOCAL, ids=str)
def test_a_local_server_is_free_and_takes_images_by_name(provider: Provider) -> None:
    assert not provider.key_required and not provider.priced
    assert make_llm(f"{provider.name}:m", env={}).kind == "model"
    assert estimate_cost(f"{provider.name}:m", 1000, 0, 1000) == 0.0
    refused = model_image_support(provider.name, "qwen3")
    assert refused.accepts == "no" and VISION_MARKERS[0] in refused.reason
    assert model_image_support(provider.name, "llava:13b").accepts == "yes"


def test_prices_and_images_of_the_cloud() -> None:
    assert estimate_cost("openai:gpt-4o", 1_000_000, 0, 0) == pytest.approx(2.50)
    assert model_image_support("openai", "gpt-4o").accepts == "yes"
    assert model_image_support("anthropic", "claude-sonnet-4-5").limit == (
        PROVIDERS["anthropic"].image_limit
    )
    text_only = model_image_support("gemini", "gpt-3.5-turbo")
    assert text_only.accepts == "no" and "text-only" in text_only.reason


@pytest.mark.parametrize(
    ("spec", "kind", "images"),
    [
        ("reference", "reference", "ignored"),
        ("null", "control", "ignored"),
        ("near-miss", "control", "ignored"),
        ("scripted", "scripted", "no"),
        ("openai:gpt-4o", "model", "yes"),
        ("replay:ollama:llava", "model", "yes"),
    ],
)
def test_each_spec_has_its_providers_kind(spec: str, kind: str, images: str) -> None:
    parsed = parse_spec(spec)
    assert parsed.kind == spec_kind(spec) == kind
    assert PROVIDERS[parsed.provider].image_support(parsed.model).accepts == images
    if kind != "model":
        assert estimate_cost(f"{parsed.provider}:{parsed.model}", 1000, 0, 1000) == 0.0


def test_the_spec_forms_name_every_provider_a_spec_takes() -> None:
    forms = re.split(r"[;,]? ", SPEC_FORMS)
    for provider in PROVIDERS.values():
        assert (provider.name in forms) == provider.in_spec
    with pytest.raises(LLMConfigError, match="unknown backend 'control:null'"):
        parse_spec("control:null")


def test_the_default_choice_tries_the_cloud_in_table_order() -> None:
    every_key = {var: "k" for p in CLOUD for var in p.key_envs}
    assert choose_default_llm(every_key).spec == f"{CLOUD[0].name}:{CLOUD[0].default_model}"
    unset = choose_default_llm({}).reason
    assert unset.index(CLOUD[0].key_envs[0]) < unset.index(CLOUD[-1].key_envs[0])


def test_an_entry_that_contradicts_itself_is_refused() -> None:
    with pytest.raises(ValueError, match="has an api and a base URL"):
        Provider("nowhere", "model", "openai")
    with pytest.raises(ValueError, match="stand-in neither"):
        Provider("odd", "reference", "openai", "http://h/v1")


def _branches(source: str, where: str) -> list[str]:
    """Comparisons in source that branch on a provider's name: a model provider's name
    compared with anything but a protocol (.api) or a backend kind (.kind), and any
    string compared with a provider (a name or attribute called provider)."""
    names = {p.name for p in MODELS}

    def literals(node: ast.expr) -> set[str]:
        elts = node.elts if isinstance(node, ast.Tuple | ast.List | ast.Set) else [node]
        return {e.value for e in elts if isinstance(e, ast.Constant) and isinstance(e.value, str)}

    def called(node: ast.expr, *what: str) -> bool:
        return (isinstance(node, ast.Attribute) and node.attr in what) or (
            isinstance(node, ast.Name) and node.id in what
        )

    found = []
    for node in ast.walk(ast.parse(source)):
        if not isinstance(node, ast.Compare):
            continue
        operands = [node.left, *node.comparators]
        said = set().union(*(literals(o) for o in operands))
        model_name = said & names and not any(called(o, "api", "kind") for o in operands)
        if model_name or (said and any(called(o, "provider") for o in operands)):
            found.append(f"{where}:{node.lineno}: {ast.unparse(node)}")
    return found


def test_no_provider_name_is_branched_on_outside_the_table() -> None:
    table = SRC / "llm" / "providers.py"
    found = [
        branch
        for path in sorted(SRC.rglob("*.py"))
        if path != table
        for branch in _branches(path.read_text(), str(path.relative_to(SRC)))
    ]
    assert found == []


def test_the_branch_check_sees_a_branch() -> None:
    source = (
        "a = spec.provider == 'reference'\n"
        "b = name in ('ollama', 'vllm')\n"
        "c = provider != 'x'\n"
        "d = p.api == 'openai' or model.kind == 'reference' or name == 'main'\n"
    )
    assert [b.split(": ")[0] for b in _branches(source, "s")] == ["s:1", "s:2", "s:3"]
