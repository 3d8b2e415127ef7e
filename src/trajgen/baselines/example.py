"""One in-context example of the Code-as-Policies-style baseline: a query and its code."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["SECTIONS", "Example"]

SECTIONS: dict[str, str] = {
    "perception": "finding objects and answering questions about them",
    "positions": "points worked out from objects",
    "motion": "paths and shapes",
    "functions": "functions defined and reused",
    "planning": "picking, placing and other tasks",
    "tasks": "more tasks",
}
"""The prompt's example sections, in the order it lists them, with their headings."""


@dataclass(frozen=True)
class Example:
    """query: the instruction, as the comment above the code. code: the answer.
    task: the paper instruction this example solves, or None for a generic one.
    section: a key of SECTIONS (generic examples by what they show; task ones "tasks")."""

    query: str
    code: str
    task: str | None = None
    section: str = "planning"

    def __post_init__(self) -> None:
        if self.section not in SECTIONS:
            raise ValueError(f"unknown section {self.section!r}; valid: {', '.join(SECTIONS)}")

    def render(self) -> str:
        return f"# {self.query}\n{self.code.strip()}"
