"""What every environment keeps of the current attempt for the loop: the queries
detect_object was asked, the boxes it found, and whether task_completed() was called
(after which the other API calls are refused)."""

from __future__ import annotations

from trajgen.agent.record import DetectedBox

__all__ = ["AttemptLog"]


class AttemptLog:
    """The loop's view of an attempt's calls; an environment fills the three fields and
    clears them when an attempt begins."""

    _queries: list[str]
    _found: list[DetectedBox]
    _completed: bool

    def task_completed(self) -> None:
        """The model's task_completed(): the attempt's code is done."""
        self._completed = True

    def _refuse_after_completion(self, name: str) -> None:
        if self._completed:
            raise RuntimeError(
                f"{name}() was refused: task_completed() was already called, which ends the "
                "attempt; put task_completed() last, after every motion"
            )

    @property
    def completed_called(self) -> bool:
        """Whether task_completed() was called since the last take_completed()."""
        return self._completed

    def take_completed(self) -> bool:
        """Whether task_completed() was called, clearing it."""
        done, self._completed = self._completed, False
        return done

    def detected(self) -> list[str]:
        """The queries detect_object was asked in this attempt, in call order."""
        return list(self._queries)

    def detections(self) -> list[DetectedBox]:
        """Every box detect_object found in this attempt, typed, in call order."""
        return list(self._found)
