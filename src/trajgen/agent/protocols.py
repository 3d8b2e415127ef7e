"""What the episode loop needs from the world it acts in, the code runner, the texts it
sends and the reader of the model's verdict."""

from __future__ import annotations

from typing import Any, Literal, Protocol

from trajgen.agent.record import BlockRecord, DetectedBox, GroundTruth, MessageRecord
from trajgen.prompts import Tool

__all__ = ["CodeRunner", "Environment", "Judge", "LoopPrompts"]


class Environment(Protocol):
    """A task's world as the loop reaches it: what the model's calls recorded, attempts,
    tracks and ground truth. The calls themselves reach it through the CodeRunner (an
    environment implements the main prompt's tools, trajgen.prompts.RobotApi).
    """

    def begin_attempt(self, index: int) -> None:
        """Reset the world for attempt `index` (0 = the first; later ones re-plan)."""
        ...

    @property
    def completed_called(self) -> bool:
        """Whether task_completed() was called since the last take_completed()."""
        ...

    def take_completed(self) -> bool:
        """Return completed_called and clear it."""
        ...

    def detected(self) -> list[str]:
        """The queries detect_object was called with in this attempt, in order."""
        ...

    def detections(self) -> list[DetectedBox]:
        """Every box detect_object found in this attempt, typed, in call order."""
        ...

    def tracks(self) -> str:
        """The tracked boxes of every detected object over the attempt, as printed for the model."""
        ...

    def ground_truth(self) -> GroundTruth | None:
        """The task's success check over the attempt's ground-truth trace; None when the
        task has none (a free-form instruction: the model's verdict only)."""
        ...

    def sim_time(self) -> float:
        """Simulated s since the attempt began."""
        ...


class CodeRunner(Protocol):
    """Runs model code apart from the main process, one persistent namespace per attempt."""

    def run_code(self, code: str) -> BlockRecord: ...

    def run_trajectory(self, poses: list[list[float]]) -> BlockRecord: ...

    def run_action(self, tool: Tool[Any], args: list[str], written: str) -> BlockRecord:
        """Call tool with args in the host (an action tag of the numbers output mode:
        plain strings the loop parsed, no code); written: the tag as the reply wrote it."""
        ...

    def restart(self) -> None:
        """A fresh namespace (a new attempt)."""
        ...


class LoopPrompts(Protocol):
    """The texts the loop sends; built from the prompt package for one variant."""

    def system(self) -> str: ...
    def opening(self, instruction: str) -> str: ...
    def instruction(self, instruction: str, summary: str | None) -> str: ...
    def feedback(self, output: str, error: str | None, tries_left: int) -> str: ...
    def no_code(self) -> str: ...
    def detection(self, instruction: str, tracks: str) -> list[MessageRecord]: ...
    def summary_request(self, tracks: str | None) -> str: ...


class Judge(Protocol):
    """Runs the model's success-detection reply; returns which of the two functions it called."""

    def verdict(self, reply: str) -> Literal["completed", "failed", "unclear"]: ...
