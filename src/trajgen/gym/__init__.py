"""trajgen's episodes as Gymnasium environments with text actions (the `gym` extra).

Importing this package registers one environment id per task, "trajgen/<TaskInCamelCase>-v0"
(trajgen/PlaceAppleInBowl-v0), and "trajgen/Instruction-v0" for an instruction on a scene
(instruction=, scene= or scene_from=). Gymnasium 1.x loads no plugins by entry point, so
import trajgen.gym first, or name the module in the id:
gymnasium.make("trajgen.gym:trajgen/PlaceAppleInBowl-v0"). Tasks added later (a tasks
file, a package's entry point) get their ids from register_envs().
"""

from __future__ import annotations

import gymnasium

from trajgen.gym.env import BUDGET_ENDS, GRACE_S, MODEL_CALL_FIELDS, EpisodeOverError, TrajgenEnv
from trajgen.gym.handover import HandoverTimeoutError, Phase, PolicyTimeoutError
from trajgen.gym.observation import CHARSET, OBSERVATION_CHARSET, ROLE_MARK, conversation_text
from trajgen.tasks import TASKS

__all__ = [
    "BUDGET_ENDS",
    "CHARSET",
    "ENTRY_POINT",
    "GRACE_S",
    "INSTRUCTION_ID",
    "MODEL_CALL_FIELDS",
    "NAMESPACE",
    "OBSERVATION_CHARSET",
    "ROLE_MARK",
    "EpisodeOverError",
    "HandoverTimeoutError",
    "Phase",
    "PolicyTimeoutError",
    "TrajgenEnv",
    "conversation_text",
    "env_id",
    "register_envs",
]

NAMESPACE = "trajgen"
ENTRY_POINT = "trajgen.gym.env:TrajgenEnv"
INSTRUCTION_ID = f"{NAMESPACE}/Instruction-v0"
"""The id of an instruction on a scene (kwargs instruction= and scene= or scene_from=)."""


def env_id(task_id: str) -> str:
    """The environment id of a task: "place_apple_in_bowl" -> "trajgen/PlaceAppleInBowl-v0"."""
    return f"{NAMESPACE}/{''.join(w[:1].upper() + w[1:] for w in task_id.split('_'))}-v0"


def register_envs() -> list[str]:
    """Register the ids not yet registered (every task in trajgen.tasks.TASKS, and
    INSTRUCTION_ID); the ids registered now."""
    wanted = {env_id(t): {"task": t} for t in TASKS} | {INSTRUCTION_ID: {}}
    new = [i for i in wanted if i not in gymnasium.registry]
    for i in new:
        gymnasium.register(id=i, entry_point=ENTRY_POINT, kwargs=wanted[i])
    return new


register_envs()
