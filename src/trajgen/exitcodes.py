"""The exit codes of `trajgen run`, `trajgen chat` and `trajgen bench`."""

from __future__ import annotations

__all__ = [
    "EXIT_HARNESS_ERROR",
    "EXIT_INTERRUPTED",
    "EXIT_MODEL_FAILED",
    "EXIT_RAN",
    "EXIT_USAGE",
]

EXIT_RAN = 0
"""The episode (every episode of a sweep) ran to an end, whatever the result."""
EXIT_USAGE = 2
"""Bad usage: an unknown option value, task, robot, backend or preset; a missing API key."""
EXIT_MODEL_FAILED = 3
"""The model could not be reached or refused (after retries): the episode ended as
llm_error, its record written (in a sweep: at least one llm_error row)."""
EXIT_HARNESS_ERROR = 4
"""trajgen itself failed while running the episode (in a sweep: a crashed row); the
episode's record is written (end reason harness_error, the cause in its error) when the
conversation had begun."""
EXIT_INTERRUPTED = 130
"""Ctrl-C or SIGTERM: `trajgen run` writes the record of what had happened (end reason
interrupted) and says where; a sweep stops and resumes on the next run."""
