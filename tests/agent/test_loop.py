"""The loop's branches, each through the real world, sandbox, perception and prompts.

The model is a ScriptedLLM (replies given in advance); everything else is the
real piece.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from contextlib import AbstractContextManager, contextmanager

import pytest

from trajgen.agent import EpisodeConfig, EpisodeRecord, SilentObserver
from trajgen.llm import Message, ScriptedLLM
from trajgen.wiring import RunOptions, run_episode

TASK = "pick_rightmost_can"
FAST = EpisodeConfig(video=False, max_attempts=1, max_turns=6)


def code(text: str) -> str:
    return f"I will do the next step.\n```python\n{text}\n```"


COMPLETED = code("task_completed()")
FAILED = code("task_failed()")


class Watcher(SilentObserver):
    """Keeps the warnings and the model calls waited for."""

    def __init__(self) -> None:
        self.warnings: list[str] = []
        self.waited: list[str] = []

    def warning(self, text: str) -> None:
        self.warnings.append(text)

    def waiting(self, purpose: str) -> AbstractContextManager[object]:
        @contextmanager
        def held() -> Iterator[None]:
            self.waited.append(purpose)
            yield

        return held()


def run(
    replies: Sequence[str], config: EpisodeConfig = FAST, observer: Watcher | None = None
) -> tuple[EpisodeRecord, ScriptedLLM]:
    llm = ScriptedLLM(replies)
    return run_episode(TASK, llm, config=config, run=RunOptions(observer)), llm


def user_messages(calls: Sequence[tuple[Message, ...]], i: int) -> list[str]:
    return [m.content for m in calls[i] if m.role == "user"]


def test_printed_output_is_the_next_message() -> None:
    record, llm = run([code('detect_object("can")\nprint("marker", 2 + 3)'), COMPLETED, COMPLETED])
    second = user_messages(llm.calls, 1)[-1]
    assert "marker 5" in second
    assert 'detect_object("can")' in second and "can 1: position [" in second
    block = record.attempts[0].turns[0].blocks[0]
    assert block.error is None and block.calls[0].name == "detect_object"
    assert record.attempts[0].detected == ["can"]


def test_an_exception_is_fed_back_and_the_correction_runs() -> None:
    record, llm = run([code("x = 1 / 0"), code("x = 1\nprint('fixed', x)"), COMPLETED, COMPLETED])
    feedback = user_messages(llm.calls, 1)[-1]
    assert "ZeroDivisionError" in feedback and 'File "<block' in feedback
    assert "Corrections left for this error: 2" in feedback
    assert "fixed 1" in user_messages(llm.calls, 2)[-1]
    assert record.end_reason == "model_judged_success"


def test_blocks_of_one_reply_run_in_order_and_an_error_skips_the_rest() -> None:
    reply = (
        "Three steps.\n```python\nprint('one')\n```\n```python\nraise ValueError('two')\n```\n"
        "```python\nprint('three')\n```"
    )
    record, llm = run([reply, COMPLETED, COMPLETED])
    blocks = record.attempts[0].turns[0].blocks
    assert [b.output for b in blocks] == ["one\n", ""]
    assert blocks[1].error is not None and "ValueError: two" in blocks[1].error
    assert "three" not in user_messages(llm.calls, 1)[-1]


def test_a_function_that_does_not_exist_is_a_name_error_for_the_model() -> None:
    record, _ = run([code("move_arm_to_can()"), COMPLETED, COMPLETED])
    error = record.attempts[0].turns[0].blocks[0].error
    assert error is not None and "NameError" in error and "move_arm_to_can" in error


def test_a_definition_in_one_block_is_there_in_the_next_reply() -> None:
    record, _ = run([code("def double(v):\n    return 2 * v"), code("print(double(21))"), COMPLETED,
                     COMPLETED])  # fmt: skip
    assert record.attempts[0].turns[1].blocks[0].output == "42\n"


def test_a_model_that_never_stops_ends_on_the_turn_budget() -> None:
    llm = ScriptedLLM([code("print('still going')")] * 50)
    record = run_episode(TASK, llm, config=FAST.model_copy(update={"max_turns": 4}))
    assert record.end_reason == "budget_turns"
    assert record.turns == 4 and record.success_model is None
    assert record.success_ground_truth is False


def test_repeated_errors_end_the_attempt_as_non_executable() -> None:
    record, _ = run([code("raise RuntimeError('broken')")] * 6)
    assert record.end_reason == "non_executable"
    assert len(record.attempts[0].turns) == FAST.max_corrections + 1


def test_a_reply_without_code_gets_told_so_and_the_console_shows_it() -> None:
    watcher = Watcher()
    _, llm = run(["I am thinking about it.", COMPLETED, COMPLETED], observer=watcher)
    nudge = user_messages(llm.calls, 1)[-1]
    assert "no ```python code block" in nudge
    assert len(watcher.warnings) == 1 and nudge in watcher.warnings[0]
    assert watcher.waited == ["the model", "the model", "the model's verdict"]


def test_success_detection_sees_the_tracks_and_ends_on_completed() -> None:
    record, llm = run([code('detect_object("cans")'), COMPLETED, COMPLETED])
    judge_prompt = llm.calls[2][-1].content
    assert "can 1" in judge_prompt and "task_failed" in judge_prompt
    assert record.end_reason == "model_judged_success"
    assert record.success_model is True
    assert record.success_ground_truth is False  # nothing was lifted


START = [0.0, 0.35, 0.4, 0.0]
MOVE = code(
    "start = [0.0, 0.35, 0.4, 0.0]\nend = [0.2, 0.45, 0.3, 0.0]\n"
    "execute_trajectory([[s + (e - s) * (i + 1) / 40 for s, e in zip(start, end)] "
    "for i in range(40)])"
)


def test_failure_summary_reset_replan_then_success() -> None:
    replies = [
        MOVE,  # attempt 1 moves the arm away from the start pose
        COMPLETED,
        FAILED,  # the model judges the attempt failed
        "I moved to the wrong place; next time go to the can.",  # the summary
        MOVE,  # attempt 2 starts from the start pose again, or this would be refused
        COMPLETED,
        COMPLETED,
    ]
    config = FAST.model_copy(update={"max_attempts": 3})
    record, llm = run(replies, config)
    assert [a.end_reason for a in record.attempts] == [
        "model_judged_failure",
        "model_judged_success",
    ]
    assert record.attempts[0].summary == replies[3]
    first_of_second = user_messages(llm.calls, 4)[0]
    assert replies[3] in first_of_second and "reset" in first_of_second
    assert record.attempts[1].turns[0].blocks[0].error is None
    assert record.success_model is True
    assert llm.remaining == 0


def test_replanning_off_stops_after_the_first_failed_verdict() -> None:
    record, llm = run([COMPLETED, FAILED, "unused summary"])
    assert len(record.attempts) == 1 and record.end_reason == "model_judged_failure"
    assert record.success_model is False and llm.remaining == 1


@pytest.mark.parametrize("verdict", ["both", "neither"])
def test_an_ambiguous_verdict_is_no_verdict_everywhere(verdict: str) -> None:
    reply = code("task_completed()\ntask_failed()") if verdict == "both" else "It went fine."
    watcher = Watcher()
    replan = FAST.model_copy(update={"max_attempts": 3})
    record, llm = run([COMPLETED, reply, "unused summary"], replan, watcher)
    judgement = record.attempts[0].judgement
    assert judgement is not None and judgement.verdict == "unclear"
    assert record.success_model is None
    assert record.end_reason == record.attempts[0].end_reason == "model_no_verdict"
    assert len(record.attempts) == 1 and llm.remaining == 1  # no summary, no re-plan
    assert any("no verdict" in w for w in watcher.warnings)


def test_a_model_call_that_fails_ends_the_episode_as_llm_error_with_a_warning() -> None:
    watcher = Watcher()
    record, _ = run([code("print('one')")], observer=watcher)  # the second call has no reply
    assert record.end_reason == "llm_error" and record.turns == 1
    assert any("the model call failed" in w and "no reply left" in w for w in watcher.warnings)
