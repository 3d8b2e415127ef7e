"""Running the model's output: code in the sandbox, number trajectories through the safety layer."""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from typing import Any, Literal

from trajgen.agent.record import BlockRecord, CallRecord
from trajgen.agent.replies import split_reply
from trajgen.prompts import EXECUTE_TRAJECTORY, SUCCESS_TOOLS, Tool, bind
from trajgen.sandbox import (
    BlockCall,
    BlockLimitError,
    BlockResult,
    CallBudget,
    Reply,
    Sandbox,
    SandboxLimits,
    budget_scope,
)

__all__ = ["SandboxJudge", "SandboxRunner"]


def error_type(error: str | None) -> str | None:
    """The exception class of a "Type: message" error text (its last line), or None."""
    if not error:
        return None
    last = error.strip().splitlines()[-1]
    head, sep, _ = last.partition(":")
    return head.strip() if sep and head.strip().isidentifier() else None


def _call_record(call: BlockCall) -> CallRecord:
    return CallRecord(
        name=call.name,
        args=list(call.args),
        kwargs=dict(call.kwargs),
        result=call.result,
        error=call.error,
        error_type=error_type(call.error),
        duration_s=call.duration_s,
    )


def block_record(result: BlockResult, code: str) -> BlockRecord:
    """A sandbox result as the episode record keeps it."""
    return BlockRecord(
        kind="code",
        code=code,
        output=result.output,
        error=result.error,
        calls=[_call_record(c) for c in result.calls],
        duration_s=result.duration_s,
        worker_restarted=result.restarted,
        error_type=result.error_type,
        truncated=result.truncated,
    )


class SandboxRunner:
    """The CodeRunner of an episode: one confined worker, the environment's API as proxies.

    Number trajectories and action tags (the paper's numbers output mode) contain no
    code: they are parsed in the host and handed straight to execute_trajectory or the
    tag's function, whose checks treat them like any other call. A trajectory's
    ValueError (e.g. TrajectoryError) or BlockLimitError is the model's feedback, as are
    the robot's motion errors named in motion_errors (e.g. a real arm that stopped short).
    """

    def __init__(
        self,
        api: Mapping[str, Callable[..., Any]],
        *,
        trajectory_handler: Callable[[list[list[float]]], Any] | None = None,
        limits: SandboxLimits | None = None,
        motion_errors: tuple[type[Exception], ...] = (),
    ) -> None:
        self._api = dict(api)
        self._feedback: tuple[type[Exception], ...] = (ValueError, BlockLimitError, *motion_errors)
        self._execute = trajectory_handler or api.get(EXECUTE_TRAJECTORY.name)
        self.sandbox = Sandbox(api) if limits is None else Sandbox(api, limits)
        self.sandbox.start()
        self._host_blocks = 0

    def _budget(self) -> CallBudget:
        """A block of its own for parts the host runs itself (their per-block budgets)."""
        self._host_blocks += 1
        return CallBudget(id(self), self._host_blocks)

    def run_code(self, code: str) -> BlockRecord:
        return block_record(self.sandbox.run(code), code)

    def run_trajectory(self, poses: list[list[float]]) -> BlockRecord:
        t0 = time.perf_counter()
        error: str | None = None
        kind: str | None = None
        try:
            if self._execute is None:
                raise ValueError(
                    f"this episode has no {EXECUTE_TRAJECTORY.name} to follow the poses"
                )
            with budget_scope(self._budget()):  # held to a code block's limits
                self._execute(poses)
        except self._feedback as exc:
            error = f"{type(exc).__name__}: {exc}\n"
            kind = type(exc).__name__
        duration = time.perf_counter() - t0
        text = "\n".join(str(p) for p in poses)
        call = CallRecord(
            name=EXECUTE_TRAJECTORY.name,
            args=[poses],
            result=None,
            error=None if error is None else error.strip(),
            error_type=kind,
            duration_s=duration,
        )
        return BlockRecord(
            kind="trajectory",
            code=text,
            output="",
            error=error,
            calls=[call],
            duration_s=duration,
            error_type=kind,
        )

    def run_action(self, tool: Tool[Any], args: list[str], written: str) -> BlockRecord:
        t0 = time.perf_counter()
        name = tool.name
        output = ""
        error: str | None = None
        result: Any = None
        kind: str | None = None
        handler = self._api.get(name)
        try:
            if handler is None:
                raise ValueError(
                    f"this episode has no {name}; available: {', '.join(sorted(self._api))}"
                )
            with budget_scope(self._budget()):
                result = handler(*args)
        except Exception as exc:  # a handler's error is for the model, as in the sandbox
            error = f"{type(exc).__name__}: {exc}\n"
            kind = type(exc).__name__
        duration = time.perf_counter() - t0
        if isinstance(result, Reply):
            output, result = result.text, result.value
        if output and not output.endswith("\n"):
            output += "\n"
        call = CallRecord(
            name=name,
            args=list(args),
            result=None if result is None else repr(result)[:200],
            error=None if error is None else error.strip(),
            error_type=kind,
            duration_s=duration,
        )
        return BlockRecord(
            kind="action",
            code=written,
            output=output,
            error=error,
            calls=[call],
            duration_s=duration,
            error_type=kind,
        )

    def restart(self) -> None:
        self.sandbox.restart()

    def close(self) -> None:
        self.sandbox.close()


class SandboxJudge:
    """Runs the model's success-detection reply with its two answers only (the
    SUCCESS_TOOLS, task_completed() and task_failed(): a VerdictApi)."""

    def __init__(self) -> None:
        self._called: list[str] = []
        self.sandbox = Sandbox(bind(SUCCESS_TOOLS, self))

    def task_completed(self) -> None:
        self._called.append("completed")

    def task_failed(self) -> None:
        self._called.append("failed")

    def verdict(self, reply: str) -> Literal["completed", "failed", "unclear"]:
        self._called = []
        for part in split_reply(reply):
            if self.sandbox.run(part.text).error is not None:
                break
        if len(set(self._called)) != 1:
            return "unclear"
        return "completed" if self._called[0] == "completed" else "failed"

    def close(self) -> None:
        self.sandbox.close()
