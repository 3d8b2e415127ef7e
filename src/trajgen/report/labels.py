"""Variant names as people read them: "scripted reference · main prompt · zero-shot ·
3 attempts · camera" for "reference:policy|main|zero_shot|replan3|camera"."""

from __future__ import annotations

import re

from trajgen.llm import PROVIDERS

__all__ = ["readable_variant"]


def _llm(text: str) -> str:
    provider, _, model = text.partition(":")
    kind = PROVIDERS[provider].kind if provider in PROVIDERS else "model"
    if kind == "reference":
        return "scripted reference"
    if kind == "control":
        return f"{model or 'a'} control (scripted)"
    return text


def _attempts(text: str) -> str:
    if text == "noreplan":
        return "1 attempt"
    m = re.fullmatch(r"replan(\d+)", text)
    if m is None:
        return text
    n = int(m.group(1))
    return f"{n} attempt{'s' if n != 1 else ''}"


_SETTING_WORDS = {"loop": "{} loop", "track": "{} table", "between": "{} between attempts"}


def _setting(part: str) -> str | None:
    """A name's key=value suffix (vision, judge, robot, loop, track, between) in words."""
    key, sep, value = part.partition("=")
    if not sep:
        return None
    return _SETTING_WORDS.get(key, f"{key} {{}}").format(value)


def readable_variant(name: str) -> str:
    """The variant identity llm|prompt|method|replan|perception[|key=value...] in words;
    any other name comes back unchanged."""
    parts = name.split("|")
    extra = [_setting(p) for p in parts[5:]]
    if len(parts) < 5 or None in extra:
        return name
    llm, prompt, method, replan, perception = parts[:5]
    words = [
        _llm(llm),
        f"{prompt.replace('_', ' ')} prompt",
        "zero-shot" if method == "zero_shot" else method.replace("_", " "),
        _attempts(replan),
        "camera" if perception == "camera" else f"{perception} perception",
        *(e for e in extra if e is not None),
    ]
    return " · ".join(words)
