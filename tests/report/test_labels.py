"""Variant identities read as words in tables, plots and pages."""

from __future__ import annotations

from trajgen.bench import Variant
from trajgen.bench.experiment import paper_protocol
from trajgen.report.labels import readable_variant


def test_reference_variant_in_words() -> None:
    name = Variant().name
    assert name == "reference:policy|main|zero_shot|replan3|camera"
    assert readable_variant(name) == (
        "scripted reference · main prompt · zero-shot · 3 attempts · camera"
    )


def test_model_and_options_in_words() -> None:
    v = Variant(llm="openai:gpt-4o", prompt_variant="output_numbers", replanning=False,
                perception="ground-truth")  # fmt: skip
    assert readable_variant(v.name) == (
        "openai:gpt-4o · output numbers prompt · zero-shot · 1 attempt · ground-truth perception"
    )
    assert readable_variant(Variant(llm="null").name).startswith("null control (scripted)")
    assert readable_variant("main") == "main"  # not an identity: unchanged


def test_the_paper_protocol_and_robot_in_words() -> None:
    v = paper_protocol(Variant(llm="openai:gpt-4o", attempts=3, robot="sawyer"))
    assert readable_variant(v.name) == (
        "openai:gpt-4o · main prompt · zero-shot · 3 attempts · camera · robot sawyer · "
        "paper loop · paper table · arm-home between attempts"
    )
    assert readable_variant("a|b|c|d|e|f") == "a|b|c|d|e|f"  # not an identity: unchanged
