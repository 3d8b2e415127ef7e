"""An MCP server's session: the settings every episode shares (the command line's spec
fields) and the current episode, one at a time.

Each start_task makes the EpisodeSpec of those fields with its goal (task, or instruction
with a scene; trial, seed): the one way an episode is described, assembled by
trajgen.wiring.assemble as every front door's.
"""

from __future__ import annotations

from typing import Any

from trajgen.agent.spec import EpisodeSpec, Goal
from trajgen.errors import InvalidValueError
from trajgen.mcpserver.episode import McpClient, McpEpisode, start_episode
from trajgen.robots.catalog import ROBOTS

__all__ = ["GOAL_FIELDS", "McpSession", "check_servable"]

GOAL_FIELDS = tuple(Goal.model_fields)
"""The spec fields start_task sets (the rest are the session's)."""
_ANY_TASK = "place_apple_in_bowl"
"""A registered task that stands in for the goal while the session's own fields are
checked (they are checked once, at start-up, before any start_task)."""

_NO_GOAL = (
    "start_task needs a task id (list_tasks), or an instruction with a scene text "
    '("red apple, bowl") or scene_from (a task id whose scene to build)'
)


def check_servable(spec: EpisodeSpec) -> None:
    """InvalidValueError for a spec whose episode the tools cannot drive: a method other
    than the paper's (its API is another), the numbers output mode (its poses are text in
    a reply), or a real robot (the tools reset and build simulated scenes)."""
    config = spec.config
    if config.method != "zero_shot":
        raise InvalidValueError(
            f"method {config.method!r}: the MCP server serves the zero_shot method (the "
            "paper's five functions); valid: --method zero_shot"
        )
    if config.variant().output != "code":
        raise InvalidValueError(
            f"prompt variant {config.prompt_variant!r} answers with numbers in the reply, which "
            "has no tool form; use a variant whose output is code (e.g. main)"
        )
    if ROBOTS[config.robot].runs != "simulation":
        raise InvalidValueError(
            f"robot {config.robot!r} is a real robot: the MCP server runs simulated robots only "
            "(see `trajgen robots`)"
        )


class McpSession:
    """fields: the session's spec fields by leaf name (a goal among them is dropped: each
    start_task gives its own)."""

    def __init__(self, fields: dict[str, Any]) -> None:
        self.fields = {k: v for k, v in fields.items() if k not in GOAL_FIELDS}
        self.base = EpisodeSpec.from_fields(task=_ANY_TASK, **self.fields)
        check_servable(self.base)
        self.current: McpEpisode | None = None

    def spec(self, goal: dict[str, Any]) -> EpisodeSpec:
        """The episode spec of goal (Goal's fields; None = not given) with the session's
        fields; SpecError naming what is valid."""
        given = {k: v for k, v in goal.items() if v is not None}
        return EpisodeSpec.from_fields(**self.fields, **given)

    def start(self, goal: dict[str, Any], client: McpClient) -> McpEpisode:
        if goal.get("task") is None and goal.get("instruction") is None:
            raise InvalidValueError(_NO_GOAL)
        return self.start_spec(self.spec(goal), client)

    def start_spec(self, spec: EpisodeSpec, client: McpClient) -> McpEpisode:
        """End the current episode (recorded as stopped), then start spec's."""
        check_servable(spec)
        if spec.goal.task is None and spec.goal.instruction is None:
            raise InvalidValueError(_NO_GOAL)
        self.stop()
        self.current = start_episode(spec, client)
        return self.current

    def reset(self, client: McpClient) -> McpEpisode:
        """The current episode's spec again, from its scene as first built."""
        if self.current is None:
            raise InvalidValueError(
                "no task is started: call start_task first (list_tasks names the tasks)"
            )
        return self.start_spec(self.current.parts.spec, client)

    def stop(self) -> None:
        """End the current episode as stopped, if it is unfinished (its record written)."""
        if self.current is not None:
            self.current.stop()

    def close(self) -> None:
        self.stop()
