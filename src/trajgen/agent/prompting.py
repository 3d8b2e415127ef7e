"""The loop's texts, rendered from the prompt package for one variant and one robot."""

from __future__ import annotations

from dataclasses import dataclass

from trajgen.agent.record import MessageRecord
from trajgen.prompts import (
    PromptVariant,
    RobotFacts,
    render_code_output,
    render_error_feedback,
    render_main_prompt,
    render_replan_message,
    render_success_check,
    render_summary_request,
    render_task_message,
)

__all__ = ["NO_CODE_MESSAGE", "VariantPrompts"]

NO_CODE_MESSAGE = (
    "Your reply had no ```python code block, so nothing ran. Continue with the next step "
    "of your plan as code, or call task_completed() in a code block once the task is done."
)
NO_CODE_MESSAGE_NUMBERS = (
    "Your reply had no <trajectory> block and no action tag, so nothing was carried out. "
    "Continue with the next step of your plan, or write <task_completed/> once the task is "
    "done."
)


@dataclass(frozen=True)
class VariantPrompts:
    """LoopPrompts for a prompt variant and the robot's facts."""

    variant: PromptVariant
    facts: RobotFacts

    def system(self) -> str:
        return render_main_prompt(self.facts, self.variant)

    def instruction(self, instruction: str, summary: str | None) -> str:
        if summary:
            return render_replan_message(instruction, summary)
        return render_task_message(instruction)

    def feedback(self, output: str, error: str | None, tries_left: int) -> str:
        if error is None:
            return render_code_output(output, numbers=self.variant.output == "numbers")
        shown = f"{output.rstrip()}\n{error}" if output.strip() else error
        return render_error_feedback(shown, tries_left=max(0, tries_left))

    def no_code(self) -> str:
        return NO_CODE_MESSAGE_NUMBERS if self.variant.output == "numbers" else NO_CODE_MESSAGE

    def detection(self, instruction: str, tracks: str) -> list[MessageRecord]:
        return [MessageRecord(role="user", content=render_success_check(instruction, tracks))]

    def summary_request(self, tracks: str | None) -> str:
        if not tracks:
            return render_summary_request()
        return f"The tracked objects moved as follows:\n{tracks}\n\n{render_summary_request()}"
