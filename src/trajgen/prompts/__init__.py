"""The task-agnostic prompt as named sections of data, its variants, and the loop's
other prompts; the API section is generated from the documented stubs in prompts.api."""

from trajgen.prompts.api import (
    MAIN_API,
    SUCCESS_API,
    close_gripper,
    describe_function,
    detect_object,
    execute_trajectory,
    function_signature,
    open_gripper,
    render_api,
    task_completed,
    task_failed,
)
from trajgen.prompts.facts import RobotFacts
from trajgen.prompts.messages import (
    render_code_output,
    render_error_feedback,
    render_replan_message,
    render_success_check,
    render_summary_request,
    render_task_message,
)
from trajgen.prompts.render import (
    PromptError,
    PromptVariant,
    api_functions,
    fill,
    part_names,
    render_main_prompt,
    section_names,
)
from trajgen.prompts.sections import MAIN_SECTIONS, GripperMode, OutputMode, Part, Section
from trajgen.prompts.variants import (
    ABLATIONS,
    GRIPPER_BINARY,
    MAIN,
    OUTPUT_NUMBERS,
    VARIANTS,
    get_variant,
)

__all__ = [
    "ABLATIONS",
    "GRIPPER_BINARY",
    "MAIN",
    "MAIN_API",
    "MAIN_SECTIONS",
    "OUTPUT_NUMBERS",
    "SUCCESS_API",
    "VARIANTS",
    "GripperMode",
    "OutputMode",
    "Part",
    "PromptError",
    "PromptVariant",
    "RobotFacts",
    "Section",
    "api_functions",
    "close_gripper",
    "describe_function",
    "detect_object",
    "execute_trajectory",
    "fill",
    "function_signature",
    "get_variant",
    "open_gripper",
    "part_names",
    "render_api",
    "render_code_output",
    "render_error_feedback",
    "render_main_prompt",
    "render_replan_message",
    "render_success_check",
    "render_summary_request",
    "render_task_message",
    "section_names",
    "task_completed",
    "task_failed",
]
