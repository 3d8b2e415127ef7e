"""The baseline's texts: a Code-as-Policies-style prompt (preamble, primitive API,
in-context examples) and the loop's messages, all in trajgen's own words.

The query goes to the model as a comment line, the way the examples show it. As the
paper ran Code as Policies, the method has no success detection and no re-planning
(CodeAsPolicies.success_detection is False: the attempt ends when the program calls
task_completed(); the presets allow it one attempt); the detection, summary and re-plan
texts below serve a run that switches them on.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from trajgen.agent.record import MessageRecord
from trajgen.baselines.cap_api import CAP_API
from trajgen.baselines.example import SECTIONS, Example
from trajgen.prompts import SUCCESS_TOOLS, RobotFacts, fill, render_api

__all__ = ["CapPrompts", "render_cap_prompt"]

PREAMBLE = """\
You write Python programs that make a robot arm carry out queries about objects on a \
table. Each query comes as a comment line; answer it with one ```python code block \
that calls the functions below, and end the program with task_completed().

The world: metres and radians; x grows to the right, y away from the robot, z upwards. \
The gripper faces straight down onto the table and turns about the z axis only, from \
$yaw_min to $yaw_max: a gripper pose is [x, y, z, yaw], and a positive yaw turns it \
anticlockwise, a negative one clockwise. At the start the gripper is open at \
$start_position with yaw $start_yaw, its two fingers parallel to the $finger_axis. It \
can grasp an object only across a side shorter than $max_opening m, the widest its \
fingers open. You may import math and numpy; whatever you print is shown to you after \
the program runs."""
"""The baseline's preamble: the facts the zero-shot prompt's ENVIRONMENT section gives
(axes, units, the start pose, the top-down gripper and its yaw range, the finger axis,
the widest grasp, the sense of rotation), and no others: neither arm is told the
workspace box, the reach or the step between poses."""

EXAMPLES_HEADER = "Examples of queries and the programs that answer them:"

FEEDBACK_OK = (
    "The program ran. It printed:\n$output\n\n"
    "If the query is done, call task_completed(); otherwise send the code for what remains."
)
FEEDBACK_ERROR = (
    "The program stopped with an error:\n$error\n\n"
    "Everything before the failing line has already happened. Send corrected code for "
    "the rest of the query (corrections left: $tries_left)."
)
NO_CODE = (
    "Your reply had no ```python code block, so nothing ran. Answer the query with code, "
    "ending with task_completed()."
)
DETECTION = (
    "The robot ran your program for the query: $instruction\n\n"
    "A camera tracked the 3-D boxes of the objects on the table while the robot moved "
    "(metres and radians), from the first recorded frame to the last:\n$tracks\n\n"
    "Decide from these numbers whether the query was achieved: say what it required of "
    "each object and how each one moved. Then answer with one ```python block holding "
    "exactly one call to one of these functions:\n$api"
)
SUMMARY = (
    "The query was not achieved. The scene will be reset to how it started and you will "
    "get the query again together with what you write now. In a few plain sentences, "
    "without code: what your program did, how the objects moved, the likely reason it "
    "failed, and what to change."
)
REPLAN = (
    "# $instruction\n"
    "# An earlier attempt at this query failed and the scene has been reset. Its summary:\n"
    "$summary"
)


def _comment(text: str) -> str:
    return "\n".join(f"# {line}".rstrip() for line in text.strip().splitlines())


def render_cap_prompt(facts: RobotFacts, examples: Sequence[Example]) -> str:
    """The system prompt: preamble, the API generated from cap_api's tools, the examples
    grouped by section (trajgen.baselines.example.SECTIONS), each under its heading."""
    values = facts.placeholders()
    preamble = fill(
        PREAMBLE,
        {
            k: values[k]
            for k in (
                "yaw_min",
                "yaw_max",
                "start_position",
                "start_yaw",
                "finger_axis",
                "max_opening",
            )
        },
        where="CaP preamble",
    )
    blocks = []
    for section, heading in SECTIONS.items():
        chosen = [e.render() for e in examples if e.section == section]
        if chosen:
            blocks.append("\n\n".join([f"# --- {heading} ---", *chosen]))
    listing = "\n\n".join(blocks)
    return (
        f"{preamble}\n\nFunctions:\n{render_api(CAP_API)}\n\n"
        f"{EXAMPLES_HEADER}\n```python\n{listing}\n```"
    )


@dataclass(frozen=True)
class CapPrompts:
    """LoopPrompts of the baseline for one robot and one set of examples."""

    facts: RobotFacts
    examples: tuple[Example, ...]

    def system(self) -> str:
        return render_cap_prompt(self.facts, self.examples)

    def opening(self, instruction: str) -> str:
        """The prompt with the instruction as its last line, the query Code-as-Policies
        completes."""
        return f"{self.system()}\n\n{self.instruction(instruction, None)}"

    def instruction(self, instruction: str, summary: str | None) -> str:
        if summary and summary.strip():
            return fill(
                REPLAN,
                {"instruction": instruction.strip(), "summary": _comment(summary)},
                where="CaP re-plan message",
            )
        return f"# {instruction.strip()}"

    def feedback(self, output: str, error: str | None, tries_left: int) -> str:
        if error is None:
            shown = output.rstrip("\n") or "(nothing)"
            return fill(FEEDBACK_OK, {"output": shown}, where="CaP output message")
        shown = f"{output.rstrip()}\n{error}" if output.strip() else error
        return fill(
            FEEDBACK_ERROR,
            {"error": shown.rstrip("\n"), "tries_left": str(max(0, tries_left))},
            where="CaP error message",
        )

    def no_code(self) -> str:
        return NO_CODE

    def detection(self, instruction: str, tracks: str) -> list[MessageRecord]:

        text = fill(
            DETECTION,
            {
                "instruction": instruction.strip(),
                "tracks": tracks.rstrip("\n"),
                "api": render_api(SUCCESS_TOOLS),
            },
            where="CaP success detection message",
        )
        return [MessageRecord(role="user", content=text)]

    def summary_request(self, tracks: str | None) -> str:
        if not tracks:
            return SUMMARY
        return f"The tracked objects moved as follows:\n{tracks}\n\n{SUMMARY}"
