"""The loop's other prompts."""

from __future__ import annotations

import pytest

from trajgen.prompts import (
    render_code_output,
    render_error_feedback,
    render_replan_message,
    render_success_check,
    render_summary_request,
    render_task_message,
)


def test_task_and_output_messages() -> None:
    assert render_task_message("  open the drawer \n").endswith("open the drawer")
    out = render_code_output("can: position [0.100, 0.400, 0.050]\n")
    assert "can: position [0.100, 0.400, 0.050]\n\nContinue" in out
    assert "(nothing)" in render_code_output("")


def test_error_feedback_keeps_the_error_verbatim() -> None:
    err = "NameError: name 'move_to' is not defined (cost $5, ${x})"
    text = render_error_feedback(err, tries_left=2)
    assert err in text and "remaining steps only" in text and text.endswith("2.")
    with pytest.raises(ValueError, match="tries_left"):
        render_error_feedback(err, tries_left=-1)


def test_success_check_lists_both_verdict_functions() -> None:
    text = render_success_check("lift the can", "can: t=0.0 s z=0.050; t=3.0 s z=0.150")
    assert "lift the can" in text and "z=0.150" in text
    assert "1. task_completed() -> None" in text and "2. task_failed() -> None" in text
    assert "```python" in text


def test_summary_and_replan() -> None:
    assert "without code" in render_summary_request()
    text = render_replan_message(
        "pick up the bowl", "Grasped the centre; it slipped. Grip the rim."
    )
    assert "pick up the bowl" in text and "Grip the rim." in text and "reset" in text
    with pytest.raises(ValueError, match="summary"):
        render_replan_message("pick up the bowl", "  ")
