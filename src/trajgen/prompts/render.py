"""Render the main prompt for a variant: which IDs to drop, which additions to add, the
output and gripper modes; and say which instruction each rendered line carries."""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from string import Template

from trajgen.errors import UnknownNameError
from trajgen.prompts.api import (
    CLOSE_GRIPPER,
    DETECT_OBJECT,
    DETECT_WHOLE_OBJECT,
    MAIN_TOOLS,
    OPEN_GRIPPER,
    RobotApi,
    Tool,
    render_api,
)
from trajgen.prompts.facts import RobotFacts
from trajgen.prompts.sections import (
    ADDITIONS,
    MAIN_SECTIONS,
    SPEC_IDS,
    TASK_SECTION,
    GripperMode,
    OutputMode,
    Part,
    Section,
)

__all__ = [
    "PromptError",
    "PromptVariant",
    "RenderedPart",
    "addition_names",
    "api_tools",
    "explain_prompt",
    "fill",
    "mode_ids",
    "render_main_prompt",
    "render_parts",
]


class PromptError(UnknownNameError):
    """A template names a value that was not supplied, or a variant names no such ID,
    addition or mode."""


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


def addition_names() -> tuple[str, ...]:
    """trajgen's additions, by name, in the order they are defined."""
    return tuple(a.name for a in ADDITIONS)


def _in_mode(part: Part, output: OutputMode, gripper: GripperMode) -> bool:
    return part.output in (None, output) and part.gripper in (None, gripper)


def mode_ids(
    output: OutputMode = "code",
    gripper: GripperMode = "functions",
    sections: Sequence[Section] = MAIN_SECTIONS,
) -> tuple[str, ...]:
    """The spec IDs the main prompt carries in these modes, in prompt order."""
    found = {i for s in sections for p in s.parts if _in_mode(p, output, gripper) for i in p.ids}
    return tuple(i for i in SPEC_IDS if i in found)


@dataclass(frozen=True)
class PromptVariant:
    """A version of the main prompt.

    name: how results refer to it. removed: spec IDs left out (SPEC_IDS). headings: print
    section headings. output: "code" (Python that computes poses) or "numbers" (poses as
    literal numbers between <trajectory> tags, actions as tags; needs gripper "binary").
    gripper: "functions" (open_gripper/close_gripper) or "binary" (a fifth pose value,
    1 = open, 0 = closed). additions: names of trajgen's additions switched on
    (sections.ADDITIONS). paper_column: the column of the paper's prompt-ablation figure
    this variant reproduces, if any. Removing an ID the prompt of these modes does not
    carry fails here, when the variant is defined.
    """

    name: str
    description: str
    removed: frozenset[str] = field(default_factory=frozenset)
    headings: bool = True
    output: OutputMode = "code"
    gripper: GripperMode = "functions"
    additions: tuple[str, ...] = ()
    paper_column: int | None = None

    def __post_init__(self) -> None:
        if self.output not in ("code", "numbers"):
            raise PromptError(f"output mode {self.output!r}; valid: code, numbers")
        if self.gripper not in ("functions", "binary"):
            raise PromptError(f"gripper mode {self.gripper!r}; valid: functions, binary")
        if self.output == "numbers" and self.gripper != "binary":
            raise PromptError(
                f"variant {self.name!r}: numbers output has no gripper functions; its poses "
                "carry the gripper state, so it needs gripper='binary'"
            )
        carried = mode_ids(self.output, self.gripper)
        unknown = sorted(set(self.removed) - set(carried))
        if unknown:
            raise PromptError(
                f"variant {self.name!r} removes {', '.join(unknown)}, which the "
                f"{self.output}/{self.gripper} prompt does not carry; it carries: "
                f"{', '.join(carried)}"
            )
        bad = [a for a in self.additions if a not in addition_names()]
        if bad or len(set(self.additions)) != len(self.additions):
            raise PromptError(
                f"variant {self.name!r} adds {', '.join(bad) or 'an addition twice'}; "
                f"additions: {', '.join(addition_names())}"
            )

    def without(self, *ids: str, name: str | None = None) -> PromptVariant:
        """This variant with more spec IDs removed."""
        label = name or "-".join([self.name, *(f"no_{i}" for i in ids)])
        return replace(
            self,
            name=label,
            description=f"{self.description}; without {', '.join(ids)}",
            removed=self.removed | frozenset(ids),
            paper_column=None,
        )

    def plus(self, *additions: str, name: str | None = None) -> PromptVariant:
        """This variant with trajgen's additions switched on (names: ADDITIONS)."""
        label = name or "+".join([self.name, *additions])
        return replace(
            self,
            name=label,
            description=f"{self.description}; plus trajgen's {', '.join(additions)}",
            additions=(*self.additions, *additions),
            paper_column=None,
        )

    @property
    def with_gripper_value(self) -> bool:
        """Poses carry a fifth (gripper) value: pass to trajectory.validate_trajectory."""
        return self.gripper == "binary"


def api_tools(variant: PromptVariant) -> tuple[Tool[RobotApi], ...]:
    """The tools the variant's prompt documents, and the runtime binds (in numbers
    output: the tools an action tag calls)."""
    detect = DETECT_OBJECT if "P1" not in variant.removed else DETECT_WHOLE_OBJECT
    chosen = [detect if tool is DETECT_OBJECT else tool for tool in MAIN_TOOLS]
    if variant.gripper == "binary":
        chosen = [tool for tool in chosen if tool not in (OPEN_GRIPPER, CLOSE_GRIPPER)]
    if variant.output == "numbers":
        chosen = [tool for tool in chosen if tool.tag is not None]
    return tuple(chosen)


@dataclass(frozen=True)
class RenderedPart:
    """One line (or inline continuation) of the rendered prompt and what it carries.

    section: the section's name. ids: spec IDs (empty for an addition or a heading).
    addition: the addition's name, if it is one. heading: this is a section heading.
    """

    section: str
    text: str
    ids: tuple[str, ...] = ()
    addition: str | None = None
    heading: bool = False
    inline: bool = False

    @property
    def task(self) -> bool:
        """This part is the user's command (TASK_SECTION), not an instruction."""
        return self.section == TASK_SECTION.name


def _applies(part: Part, variant: PromptVariant) -> bool:
    return (
        _in_mode(part, variant.output, variant.gripper)
        and not set(part.ids) & variant.removed
        and (part.only_with is None or part.only_with not in variant.removed)
        and (part.only_without is None or part.only_without in variant.removed)
    )


def _section_parts(
    section: Section, variant: PromptVariant, values: Mapping[str, str], addition: str | None
) -> list[RenderedPart]:
    out: list[RenderedPart] = []
    for part in section.parts:
        if not _applies(part, variant):
            continue
        text = fill(part.text, values, where=f"prompt part {section.name}.{'/'.join(part.ids)}")
        out.append(RenderedPart(section.name, text, part.ids, addition, inline=part.inline))
    title = section.title(variant.output)
    if out and variant.headings and title:
        out.insert(0, RenderedPart(section.name, f"{title}:", (), addition, True))
    return out


def render_parts(
    facts: RobotFacts,
    variant: PromptVariant | None = None,
    *,
    sections: Iterable[Section] = MAIN_SECTIONS,
    instruction: str | None = None,
) -> list[RenderedPart]:
    """The prompt for facts in variant's form (default: the paper's), part by part; with
    an instruction, the task (TASK_SECTION) follows as the last line, where the authors'
    first message has it."""
    chosen = variant or PromptVariant("main", "the full task-agnostic prompt")
    values = {**facts.placeholders(), "api": render_api(api_tools(chosen))}
    if instruction is not None:
        if not instruction.strip():
            raise PromptError("the task's instruction is empty; give the user's command")
        values["instruction"] = instruction.strip()
    extra = {a.name: a for a in ADDITIONS if a.name in chosen.additions}
    out: list[RenderedPart] = []
    for section in sections:
        out += _section_parts(section, chosen, values, None)
        for addition in extra.values():
            if addition.after == section.name:
                out += _section_parts(addition.section, chosen, values, addition.name)
    if instruction is not None:
        out += _section_parts(TASK_SECTION, chosen, values, None)
    return out


def _join(parts: Sequence[RenderedPart], show: Callable[[RenderedPart], str]) -> str:
    blocks: list[list[str]] = []
    current = ""
    after_text = False
    for part in parts:
        if not blocks or part.section != current:
            blocks.append([])
            current, after_text = part.section, False
        lines = blocks[-1]
        if part.inline and after_text:
            lines[-1] = f"{lines[-1]} {show(part)}"
        else:
            lines.append(show(part))
        after_text = not part.heading
    return "\n\n".join("\n".join(lines) for lines in blocks) + "\n"


def render_main_prompt(
    facts: RobotFacts,
    variant: PromptVariant | None = None,
    *,
    sections: Iterable[Section] = MAIN_SECTIONS,
    instruction: str | None = None,
) -> str:
    """The task-agnostic prompt for facts, in variant's form (default: the full prompt);
    with an instruction, the authors' first message: the prompt ending with the task."""
    parts = render_parts(facts, variant, sections=sections, instruction=instruction)
    return _join(parts, lambda p: p.text)


def _mark(part: RenderedPart) -> str:
    if part.task:
        label = "task"
    elif part.heading:
        label = f"+{part.addition} heading" if part.addition else "heading"
    elif part.addition:
        label = f"addition: {part.addition}"
    else:
        label = ",".join(part.ids)
    return f"[{label}] {part.text}"


def explain_prompt(
    facts: RobotFacts, variant: PromptVariant | None = None, instruction: str | None = None
) -> str:
    """The prompt with every line (and inline continuation) marked with the spec IDs it
    carries, "heading", "addition: <name>" or "task"."""
    return _join(render_parts(facts, variant, instruction=instruction), _mark)
