"""The two loop modes on the real loop, sandbox and prompts, with a scripted model: the
authors' loop (paper) ends a turn at the first block that raises or prints and sends only
what theirs sent; this project's (trajgen) runs every block and adds its nudges."""

from __future__ import annotations

from fakes.world import FakeEnvironment
from trajgen.agent import (
    EpisodeConfig,
    EpisodeOutcome,
    Models,
    SandboxJudge,
    SandboxRunner,
    Stage,
    run_attempts,
)
from trajgen.agent.modes import PAPER_OUTPUT_LIMIT
from trajgen.agent.prompting import VariantPrompts
from trajgen.llm import ScriptedLLM
from trajgen.prompts import get_variant
from trajgen.wiring import robot_facts

PATH = "np.linspace([0.0, 0.35, 0.4, 0.0], [0.1, 0.5, 0.1, 0.0], 20)[1:].tolist()"
TWO_BLOCKS = f"""First I look, then I move.
```python
detect_object("cube")
```
```python
execute_trajectory({PATH})
```"""
MOVE = f"```python\nexecute_trajectory({PATH})\n```"
MISS = "```python\ndetect_object('cube')\nexecute_trajectory([[0.0, 0.4, 0.35, 0.0]])\n```"
RAISES_THEN_MOVES = "```python\nundefined_name\n```\n```python\n" + MOVE.split("\n", 1)[1]
DONE = "```python\ntask_completed()\n```"
FAILED = "```python\ntask_failed()\n```"
PROSE = "I will now think about the task."

Parts = tuple[FakeEnvironment, SandboxRunner, SandboxJudge]


def _run(
    parts: Parts, replies: list[str], loop: str, **config: object
) -> tuple[ScriptedLLM, EpisodeOutcome]:
    env, runner, judge = parts
    llm = ScriptedLLM(replies)
    variant = str(config.pop("prompt_variant", "main"))
    outcome = run_attempts(
        instruction="touch the cube", models=Models(llm), stage=Stage(env, runner, judge),
        prompts=VariantPrompts(get_variant(variant), robot_facts(env.robot)),
        config=EpisodeConfig(video=False, loop=loop, prompt_variant=variant, **config),  # type: ignore[arg-type]
    )  # fmt: skip
    return llm, outcome


def _sent(llm: ScriptedLLM, call: int) -> str:
    """The last message of the call-th request (0 = the first)."""
    return llm.calls[call][-1].content


def test_paper_loop_ends_the_turn_at_the_first_block_that_prints(parts: Parts) -> None:
    llm, outcome = _run(parts, [TWO_BLOCKS, MOVE, DONE, DONE], "paper")
    first = outcome.attempts[0].turns[0]
    assert [b.code.strip() for b in first.blocks] == ['detect_object("cube")']
    assert len(parts[0].robot.executed) == 1  # moved by the second reply only
    assert outcome.attempts[0].turns[1].blocks[0].calls[0].name == "execute_trajectory"
    reply_to_first = _sent(llm, 1)
    assert (
        reply_to_first == "What the print statements printed:\ncube: center [0.100, 0.500, 0.100]"
    )
    assert "Continue" not in reply_to_first
    assert _sent(llm, 2) == ""  # a block that ran without printing: an empty message
    assert outcome.end_reason == "model_judged_success"


def test_trajgen_loop_runs_every_block_and_nudges(parts: Parts) -> None:
    llm, outcome = _run(parts, [TWO_BLOCKS, DONE, DONE], "trajgen")
    first = outcome.attempts[0].turns[0]
    assert len(first.blocks) == 2 and len(parts[0].robot.executed) == 1
    assert "cube: center" in _sent(llm, 1) and "Continue with the next step" in _sent(llm, 1)


def test_paper_loop_names_the_failing_block_without_a_correction_count(parts: Parts) -> None:
    llm, outcome = _run(parts, [RAISES_THEN_MOVES, MOVE, DONE, DONE], "paper")
    first = outcome.attempts[0].turns[0]
    assert len(first.blocks) == 1 and first.blocks[0].error is not None
    message = _sent(llm, 1)
    assert message.startswith("Code block 1 of your last reply stopped with this error")
    assert "NameError" in message and "Corrections left" not in message
    trajgen_llm, _ = _run(parts, [RAISES_THEN_MOVES, DONE, DONE], "trajgen")
    assert "Corrections left for this error" in _sent(trajgen_llm, 1)


def test_paper_loop_answers_a_reply_without_code_with_an_empty_message(parts: Parts) -> None:
    llm, _ = _run(parts, [PROSE, MOVE, DONE, DONE], "paper")
    assert _sent(llm, 1) == ""
    trajgen_llm, _ = _run(parts, [PROSE, MOVE, DONE, DONE], "trajgen")
    assert "nothing ran" in _sent(trajgen_llm, 1)


def test_paper_loop_drops_long_output_and_runs_on(parts: Parts) -> None:
    long_print = f"```python\nprint('x' * {PAPER_OUTPUT_LIMIT})\n```\n{MOVE}"
    llm, outcome = _run(parts, [long_print, DONE, DONE], "paper")
    assert len(outcome.attempts[0].turns[0].blocks) == 2
    assert len(parts[0].robot.executed) == 1 and _sent(llm, 1) == ""


def test_paper_replan_is_a_new_conversation_with_the_cumulative_summary(parts: Parts) -> None:
    replies = [MISS, DONE, FAILED, "summary one", MISS, DONE, FAILED, "summary two", MOVE, DONE]
    replies += [DONE]
    llm, outcome = _run(parts, replies, "paper", max_attempts=3)
    assert [a.summary for a in outcome.attempts[:2]] == ["summary one", "summary two"]
    asks = [c for c in llm.calls if "will be planned again" in c[-1].content]
    assert len(asks) == 2
    first_ask, second_ask = asks
    # no track table with the request; it keeps gripper states and dimensions and asks for
    # the earlier summaries given, which the second attempt's conversation carries
    for ask in asks:
        text = ask[-1].content
        assert "gripper states" in text and "dimensions" in text and "earlier failed" in text
        assert "gripper ended at" not in text
    assert "summary one" in second_ask[0].content and "summary one" not in first_ask[0].content
    # attempt 3 opens with one system message, as the authors' did: the main prompt ending
    # with the task, then the failure message; the model's reply comes next
    third = outcome.attempts[2].messages
    assert [m.role for m in third[:2]] == ["system", "assistant"]
    opening = third[0].content
    task = opening.index('The task: "touch the cube"')
    main = opening[:task]  # the task-agnostic prompt, as the first attempt opened with it
    assert main.startswith("You control a robot arm") and "INITIAL PLANNING 1" in main
    assert outcome.attempts[0].messages[0].content.startswith(main)
    summary = opening.index("SUMMARY OF THE EARLIER FAILED ATTEMPTS:\nsummary two")
    assert task < summary
    assert "INITIAL PLANNING 1" in opening[task:] and "reset" not in opening[task:]
    assert outcome.end_reason == "model_judged_success"


def test_paper_replan_names_no_heading_the_variant_lacks(parts: Parts) -> None:
    replies = [MISS, DONE, FAILED, "summary one", MOVE, DONE, DONE]
    _, outcome = _run(parts, replies, "paper", max_attempts=2, prompt_variant="no_section_headings")
    opening = outcome.attempts[1].messages[0].content
    failure = opening[opening.index('The task: "touch the cube"') :]
    assert "INITIAL PLANNING" not in failure and "the first planning step" in failure


def test_trajgen_replan_keeps_todays_messages(parts: Parts) -> None:
    replies = [MISS, DONE, FAILED, "summary one", MOVE, DONE, DONE]
    llm, outcome = _run(parts, replies, "trajgen", max_attempts=2)
    ask = next(c for c in llm.calls if c[-1].content.endswith("what to do differently."))
    assert "The tracked objects moved as follows:\ngripper ended at" in ask[-1].content
    assert "has been reset to its starting state" in outcome.attempts[1].messages[1].content


def test_paper_loop_sends_the_task_and_the_success_check_as_one_system_message_each(
    parts: Parts,
) -> None:
    llm, outcome = _run(parts, [MOVE, DONE, DONE], "paper")
    first, judge = llm.calls[0], llm.calls[-1]
    assert [m.role for m in first] == ["system"]
    assert first[0].content.rstrip().endswith('The task: "touch the cube"')
    assert [m.role for m in judge] == ["system"]
    assert "task_failed()" in judge[0].content and "cube" in judge[0].content
    assert outcome.end_reason == "model_judged_success"
    trajgen_llm, _ = _run(parts, [MOVE, DONE, DONE], "trajgen")
    opening, trajgen_judge = trajgen_llm.calls[0], trajgen_llm.calls[-1]
    assert [m.role for m in opening] == ["system", "user"]
    assert "touch the cube" not in opening[0].content and "touch the cube" in opening[1].content
    assert [m.role for m in trajgen_judge] == ["user"]
