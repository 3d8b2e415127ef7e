"""`trajgen prompt` prints exactly the first two messages an episode sends the model."""

from __future__ import annotations

import re

from typer.testing import CliRunner

from trajgen.agent import EpisodeConfig
from trajgen.agent.modes import explain_modes
from trajgen.cli.app import app
from trajgen.llm import ScriptedLLM
from trajgen.wiring import run_episode

TASK = "place_apple_in_bowl"


def _sections(output: str) -> tuple[str, str]:
    found = re.fullmatch(
        r"=== system ===\n(.*)\n=== user ===\n(.*?)\n(?:=== modes ===\n.*\n)?", output, re.DOTALL
    )
    assert found is not None, output
    return found.group(1), found.group(2)


def test_prints_what_the_episode_sends() -> None:
    variant = "no_chain_steps+hints"
    out = CliRunner().invoke(app, ["prompt", "--variant", variant, "--task", TASK])
    assert out.exit_code == 0, out.output
    system, user = _sections(out.output)
    llm = ScriptedLLM(["```python\ntask_completed()\n```", "```python\ntask_completed()\n```"])
    config = EpisodeConfig(prompt_variant=variant, video=False, max_attempts=1)
    run_episode(TASK, llm, config=config)
    sent = llm.calls[0]
    assert [m.role for m in sent] == ["system", "user"]
    assert (system, user) == (sent[0].content, sent[1].content)


def test_explain_marks_ids_and_additions() -> None:
    out = CliRunner().invoke(app, ["prompt", "--variant", "main+grasp_yaw", "--explain"])
    assert out.exit_code == 0, out.output
    system, user = _sections(out.output)
    assert system.startswith("[R1] ") and "[addition: grasp_yaw] " in system
    assert "[P6,P6n]" not in system and "[P6n] Name each" in system
    assert user == 'The task: "<the task\'s instruction>"'
    assert out.output.endswith("=== modes ===\n" + explain_modes("trajgen", "dense") + "\n")


def test_explain_names_the_loop_and_track_modes() -> None:
    out = CliRunner().invoke(app, ["prompt", "--explain", "--loop", "paper", "--track", "paper"])
    assert out.exit_code == 0, out.output
    modes = out.output.split("=== modes ===\n")[1].splitlines()
    assert modes[0].startswith("loop paper: the authors' loop")
    assert modes[1].startswith("track paper: the authors' judge table")
    plain = CliRunner().invoke(app, ["prompt", "--loop", "paper"])
    assert "=== modes ===" not in plain.output
    bad = CliRunner().invoke(app, ["prompt", "--track", "sparse"])
    assert bad.exit_code == 2 and "unknown track mode 'sparse'; valid: paper, dense" in bad.output


def test_bad_names_list_the_valid_ones() -> None:
    out = CliRunner().invoke(app, ["prompt", "--variant", "main+wrist"])
    assert out.exit_code == 2 and "no addition wrist" in out.output and "+grasp_yaw" in out.output
    out = CliRunner().invoke(app, ["prompt", "--task", "nope"])
    assert out.exit_code == 2 and "place_apple_in_bowl" in out.output
