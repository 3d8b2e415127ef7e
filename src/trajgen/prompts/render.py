"""Render the main prompt for a variant: which parts to drop, output and gripper modes."""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from string import Template

from trajgen.prompts.api import (
    MAIN_API,
    close_gripper,
    execute_trajectory,
    open_gripper,
    render_api,
)
from trajgen.prompts.facts import RobotFacts
from trajgen.prompts.sections import MAIN_SECTIONS, GripperMode, OutputMode, Part, Section

__all__ = [
    "PromptError",
    "PromptVariant",
    "api_functions",
    "fill",
    "part_names",
    "render_main_prompt",
    "section_names",
]


class PromptError(KeyError):
    """A template names a value that was not supplied, or a variant names no such part."""

    def __str__(self) -> str:
        return str(self.args[0])


def fill(template: str, values: Mapping[str, str], *, where: str) -> str:
    """template with $name placeholders replaced; a missing value raises PromptError."""
    try:
        return Template(template).substitute(values)
    except KeyError as exc:
        raise PromptError(
            f"{where}: no value for placeholder ${exc.args[0]}; supplied: "
            f"{', '.join(sorted(values)) or 'none'}"
        ) from None
    except ValueError as exc:
        raise PromptError(
            f"{where}: malformed placeholder ({exc}); write $$ for a dollar sign"
        ) from None


def section_names(sections: Sequence[Section] = MAIN_SECTIONS) -> tuple[str, ...]:
    return tuple(s.name for s in sections)


def part_names(sections: Sequence[Section] = MAIN_SECTIONS) -> tuple[str, ...]:
    """Every part name, once, in prompt order."""
    return tuple(dict.fromkeys(p.name for s in sections for p in s.parts))


@dataclass(frozen=True)
class PromptVariant:
    """A version of the main prompt.

    name: how results refer to it. removed: section or part names left out. headings:
    print section headings. output: "code" (Python that computes poses) or "numbers"
    (poses as literal numbers between <trajectory> tags). gripper: "functions"
    (open_gripper/close_gripper) or "binary" (a fifth pose value). paper_column: the
    column of the paper's prompt-ablation figure this variant reproduces, if any.
    """

    name: str
    description: str
    removed: frozenset[str] = field(default_factory=frozenset)
    headings: bool = True
    output: OutputMode = "code"
    gripper: GripperMode = "functions"
    paper_column: int | None = None

    def __post_init__(self) -> None:
        valid = set(section_names()) | set(part_names())
        unknown = sorted(set(self.removed) - valid)
        if unknown:
            raise PromptError(
                f"variant {self.name!r} removes unknown section/part {', '.join(unknown)}; "
                f"sections: {', '.join(section_names())}; parts: {', '.join(part_names())}"
            )
        if self.output not in ("code", "numbers"):
            raise PromptError(f"output mode {self.output!r}; valid: code, numbers")
        if self.gripper not in ("functions", "binary"):
            raise PromptError(f"gripper mode {self.gripper!r}; valid: functions, binary")

    def without(self, *names: str, name: str | None = None) -> PromptVariant:
        """This variant with more sections or parts removed."""
        removed = self.removed | frozenset(names)
        label = name or "-".join([self.name, *(f"no_{n}" for n in names)])
        return replace(
            self,
            name=label,
            description=f"{self.description}; without {', '.join(names)}",
            removed=removed,
            paper_column=None,
        )

    @property
    def with_gripper_value(self) -> bool:
        """Poses carry a fifth (gripper) value: pass to trajectory.validate_trajectory."""
        return self.gripper == "binary"


def api_functions(variant: PromptVariant) -> tuple[Callable[..., None], ...]:
    """The functions the variant's prompt documents (and the runtime should bind)."""
    drop: set[Callable[..., None]] = set()
    if variant.gripper == "binary":
        drop |= {open_gripper, close_gripper}
    if variant.output == "numbers":
        drop.add(execute_trajectory)
    return tuple(fn for fn in MAIN_API if fn not in drop)


def _applies(part: Part, variant: PromptVariant) -> bool:
    return (
        part.name not in variant.removed
        and part.output in (None, variant.output)
        and part.gripper in (None, variant.gripper)
    )


def _render_section(section: Section, variant: PromptVariant, values: Mapping[str, str]) -> str:
    lines: list[str] = []
    for part in section.parts:
        if not _applies(part, variant):
            continue
        if part.name == "api":
            lines.append(render_api(api_functions(variant)))
            continue
        text = fill(part.text, values, where=f"prompt part {section.name}.{part.name}")
        if part.inline and lines:
            lines[-1] = f"{lines[-1]} {text}"
        else:
            lines.append(text)
    if not lines:
        return ""
    if variant.headings and section.heading:
        lines.insert(0, f"{section.heading}:")
    return "\n".join(lines)


def render_main_prompt(
    facts: RobotFacts,
    variant: PromptVariant | None = None,
    *,
    sections: Iterable[Section] = MAIN_SECTIONS,
) -> str:
    """The task-agnostic prompt for facts, in variant's form (default: the full prompt)."""
    chosen = variant or PromptVariant("main", "the full task-agnostic prompt")
    values = facts.placeholders()
    blocks = [_render_section(s, chosen, values) for s in sections if s.name not in chosen.removed]
    return "\n\n".join(b for b in blocks if b) + "\n"
