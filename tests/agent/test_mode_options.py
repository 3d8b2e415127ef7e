"""`trajgen run` and `trajgen chat` take the loop, track and between-attempts modes, say
at the start how many attempts they allow, and the record keeps the modes."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from trajgen.cli.app import app


def _said(output: str) -> str:
    return " ".join(output.replace("│", " ").split())


def test_run_takes_the_modes_says_its_attempts_and_records_them(tmp_path: Path) -> None:
    args = ["run", "--task", "push_can_right", "--llm", "null", "--no-video", "--attempts", "2",
            "--loop", "paper", "--track", "paper", "--between-attempts", "arm-home",
            "--record", str(tmp_path)]  # fmt: skip
    out = CliRunner().invoke(app, args)
    assert out.exit_code == 0, out.output
    said = _said(out.output)
    assert (
        "attempts: up to 2 (re-planning on, up to 1 re-plan); loop paper, track paper, "
        "between attempts arm-home" in said
    )
    (path,) = tmp_path.glob("*.json")
    config = json.loads(path.read_text())["config"]
    assert (config["loop"], config["track"], config["between_attempts"]) == (
        "paper", "paper", "arm-home",
    )  # fmt: skip


def test_run_says_its_defaults(tmp_path: Path) -> None:
    args = ["run", "--task", "push_can_right", "--llm", "null", "--no-video", "--attempts", "1",
            "--record", str(tmp_path)]  # fmt: skip
    out = CliRunner().invoke(app, args)
    assert out.exit_code == 0, out.output
    assert (
        "attempts: up to 1 (re-planning off); loop trajgen, track dense, between attempts "
        "scene-reset" in _said(out.output)
    )


@pytest.mark.parametrize("command", [["run"], ["chat"]])
@pytest.mark.parametrize(
    ("option", "value", "expected"),
    [
        ("--loop", "fast", "unknown loop mode 'fast'; valid: trajgen, paper"),
        ("--track", "all", "unknown track mode 'all'; valid: paper, dense"),
        ("--between-attempts", "none",
         "unknown between-attempts mode 'none'; valid: arm-home, scene-reset"),
    ],
)  # fmt: skip
def test_an_unknown_mode_names_the_valid_ones(
    command: list[str], option: str, value: str, expected: str
) -> None:
    out = CliRunner().invoke(app, [*command, "--task", "push_can_right", option, value])
    assert out.exit_code == 2
    said = _said(out.output)
    assert expected in said and "validation error" not in said


def test_chat_says_its_attempts_per_command(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    from trajgen.agent import EpisodeSpec
    from trajgen.cli.chat import chat_command

    monkeypatch.setattr("builtins.input", lambda _prompt="": "/quit")
    spec = EpisodeSpec.from_fields(
        task="push_can_right", llm="reference", out_dir=tmp_path, max_attempts=3, video="none",
        loop="paper",
    )  # fmt: skip
    code = chat_command(spec, history=tmp_path / "history")
    assert code == 0
    assert (
        "attempts: up to 3 (re-planning on, up to 2 re-plans); loop paper, track dense, between "
        "attempts scene-reset per command" in _said(capsys.readouterr().out)
    )


def test_a_real_robot_refuses_the_paper_track() -> None:
    args = ["run", "--task", "pick_up_bowl", "--robot", "franky", "--robot-host", "h",
            "--camera", "recorded:d", "--detector", "owlv2", "--track", "paper"]  # fmt: skip
    out = CliRunner().invoke(app, args)
    assert out.exit_code == 2
    assert "track 'paper' needs a frame at every pose the arm follows" in _said(out.output)


def test_the_trajgen_loop_takes_the_full_reset_only() -> None:
    out = CliRunner().invoke(app, ["run", "--task", "push_can_right", "--between-attempts",
                                   "arm-home"])  # fmt: skip
    assert out.exit_code == 2
    said = _said(out.output)
    assert "loop 'trajgen' re-plans saying the scene was reset" in said
    assert "with 'arm-home' use loop 'paper'" in said and "validation error" not in said
