"""The prompts of the loop besides the main one: the task, code output, errors, the
success check, the summary of a failed attempt and the re-plan.

Each is a template with named placeholders; a missing value raises PromptError.
"""

from __future__ import annotations

from trajgen.prompts.api import SUCCESS_API, render_api
from trajgen.prompts.render import fill

__all__ = [
    "ERROR_TEMPLATE",
    "OUTPUT_TEMPLATE",
    "REPLAN_TEMPLATE",
    "SUCCESS_TEMPLATE",
    "SUMMARY_TEMPLATE",
    "TASK_TEMPLATE",
    "render_code_output",
    "render_error_feedback",
    "render_replan_message",
    "render_success_check",
    "render_summary_request",
    "render_task_message",
]

TASK_TEMPLATE = "The task: $instruction"

OUTPUT_TEMPLATE = (
    "Your code ran. It printed:\n$output\n\n"
    "Continue with the next step of your plan, using these values."
)
NO_OUTPUT = "(nothing)"

ERROR_TEMPLATE = (
    "Your code stopped with an error:\n$error\n\n"
    "Nothing after the failing line ran, nor any later code block of that reply; what "
    "ran before it has already happened (the robot may have moved). Find the cause, then "
    "send corrected code for the remaining steps only. Corrections left for this error: "
    "$tries_left."
)

SUCCESS_TEMPLATE = (
    "The robot has executed your trajectories for the task: $instruction\n\n"
    "Below are the 3-D bounding boxes of the objects you detected, tracked while the "
    "robot moved (positions and dimensions in metres, yaw in radians), from the first "
    "recorded frame to the last:\n$tracks\n\n"
    "Judge only from these numbers whether the task was achieved. Reason step by step: "
    "what the task required of each object, and how each one actually moved. Then answer "
    "with one ```python block holding exactly one call to one of these functions:\n$api"
)

SUMMARY_TEMPLATE = (
    "The attempt did not achieve the task. The scene will now be reset to its starting "
    "state and you will try again from the beginning with the same instructions, plus "
    "what you write now. Summarise the attempt in plain text, without code: the plan you "
    "followed, the key values you used (positions, heights, yaw), how the objects "
    "actually moved, the most likely reason it failed, and what to do differently."
)

REPLAN_TEMPLATE = (
    "The task: $instruction\n\n"
    "This task was attempted before, and the attempt failed. The scene has been reset to "
    "its starting state, so detect the objects again before moving. Summary of the "
    "previous attempt:\n$summary\n\n"
    "Plan again from the start, changing what the summary says went wrong."
)


def render_task_message(instruction: str) -> str:
    """The first user message: the instruction (the main prompt is the system message)."""
    return fill(TASK_TEMPLATE, {"instruction": instruction.strip()}, where="task message")


def render_code_output(output: str) -> str:
    """Feedback after a block ran without error; output: what it printed (may be empty)."""
    text = output.rstrip("\n") or NO_OUTPUT
    return fill(OUTPUT_TEMPLATE, {"output": text}, where="code output message")


def render_error_feedback(error: str, *, tries_left: int) -> str:
    """Feedback after a block raised; error: the traceback or message shown to the model.
    tries_left: corrections the loop still allows for this failure."""
    if tries_left < 0:
        raise ValueError(f"tries_left must be >= 0, got {tries_left}")
    return fill(
        ERROR_TEMPLATE,
        {"error": error.rstrip("\n"), "tries_left": str(tries_left)},
        where="error correction message",
    )


def render_success_check(instruction: str, tracks: str) -> str:
    """The success-detection prompt; tracks: the printed object tracks."""
    return fill(
        SUCCESS_TEMPLATE,
        {
            "instruction": instruction.strip(),
            "tracks": tracks.rstrip("\n"),
            "api": render_api(SUCCESS_API),
        },
        where="success detection message",
    )


def render_summary_request() -> str:
    """Asked after a failed verdict, before the reset."""
    return fill(SUMMARY_TEMPLATE, {}, where="summary request")


def render_replan_message(instruction: str, summary: str) -> str:
    """The first user message of a new attempt (main prompt + instruction + summary)."""
    if not summary.strip():
        raise ValueError("a re-plan needs the summary of the failed attempt; got an empty one")
    return fill(
        REPLAN_TEMPLATE,
        {"instruction": instruction.strip(), "summary": summary.strip()},
        where="re-plan message",
    )
