"""Baselines the experiments compare against: a Code-as-Policies-style method (our own
prompt, motion primitives over ground-truth object poses, in-context examples) run by
the same loop, sandbox and success checks as the zero-shot method."""

from trajgen.baselines.boxes import (
    GraspSite,
    SceneName,
    grasp_site,
    object_box,
    scene_names,
)
from trajgen.baselines.cap_api import CAP_API
from trajgen.baselines.examples import (
    BASE_EXAMPLES,
    HELD_OUT_INSTRUCTIONS,
    TASK_EXAMPLES,
    TEN_TASK_EXAMPLES,
    Example,
    task_examples,
)
from trajgen.baselines.method import CAP_METHODS, CodeAsPolicies
from trajgen.baselines.primitives import CapPrimitives
from trajgen.baselines.prompt import CapPrompts, render_cap_prompt

__all__ = [
    "BASE_EXAMPLES",
    "CAP_API",
    "CAP_METHODS",
    "HELD_OUT_INSTRUCTIONS",
    "TASK_EXAMPLES",
    "TEN_TASK_EXAMPLES",
    "CapPrimitives",
    "CapPrompts",
    "CodeAsPolicies",
    "Example",
    "GraspSite",
    "SceneName",
    "grasp_site",
    "object_box",
    "render_cap_prompt",
    "scene_names",
    "task_examples",
]
