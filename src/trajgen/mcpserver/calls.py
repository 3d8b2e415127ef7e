"""One API call from an MCP client, run as the loop runs a call from model code.

Model code reaches a handler through the sandbox: its arguments cross the pipe as plain
data, bounded in size and depth (trajgen.sandbox.plain, the limits of SandboxLimits),
the handler runs in the host under a per-block budget (the simulator's time per code
block), and whatever it raises comes back as "Type: message". A tool call takes the same
path without code: its JSON arguments are plain data already, so the same bound, the
same budget (one call = one block) and the same error text apply; what it printed is
capped at the sandbox's output limit. Tests compare the texts with the sandbox's own.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Mapping
from typing import Any

from trajgen.agent.record import BlockRecord, CallRecord
from trajgen.sandbox import CallBudget, Reply, SandboxLimits, budget_scope
from trajgen.sandbox.plain import PlainDataError, to_plain
from trajgen.text import capped

__all__ = ["MAX_ERROR_TEXT", "call_text", "run_call"]

MAX_ERROR_TEXT = 2000
"""chars of an exception's message the model is shown, as the sandbox passes it back."""
_CALL_TEXT_CHARS = 2000


def call_text(name: str, args: list[Any]) -> str:
    """The call as the record shows it, "execute_trajectory([[0.1, 0.5, 0.2, 0.0], ...])"
    (arguments as JSON, at most about 2000 chars; the call record keeps them whole)."""
    try:
        inner = ", ".join(json.dumps(a, allow_nan=True) for a in args)
    except (TypeError, ValueError):
        inner = ", ".join(repr(a) for a in args)
    text, _ = capped(inner, _CALL_TEXT_CHARS, "a call is shown up to 2000 characters")
    return f"{name}({text})"


def _message(exc: Exception) -> str:
    text = str(exc)
    return text if len(text) <= MAX_ERROR_TEXT else text[:MAX_ERROR_TEXT] + " ..."


def run_call(
    api: Mapping[str, Callable[..., Any]],
    name: str,
    args: list[Any],
    *,
    budget: CallBudget,
    limits: SandboxLimits,
) -> BlockRecord:
    """Call api[name](*args) as model code would; the record of it (kind "action": the
    call without code), its printed text in output and "Type: message" in error."""
    t0 = time.perf_counter()
    output, error, kind, result = "", None, None, None
    try:
        handler = api.get(name)
        if handler is None:
            raise ValueError(f"this episode has no {name}; available: {', '.join(sorted(api))}")
        try:
            plain = to_plain(list(args), limits.max_call_items)
        except PlainDataError as exc:  # the worker's words for the same refusal
            raise TypeError(f"{name}(): {exc}") from None
        with budget_scope(budget):
            result = handler(*plain)
    except Exception as exc:  # a handler's error is for the caller, as in the sandbox
        error, kind = f"{type(exc).__name__}: {_message(exc)}\n", type(exc).__name__
    duration = time.perf_counter() - t0
    if isinstance(result, Reply):
        output, result = result.text, result.value
    if output and not output.endswith("\n"):
        output += "\n"
    output, cut = capped(
        output, limits.max_output_chars, f"a call's output is kept up to {limits.max_output_chars}"
    )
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
        code=call_text(name, args),
        output=output,
        error=error,
        calls=[call],
        duration_s=duration,
        error_type=kind,
        truncated=cut is not None,
    )
