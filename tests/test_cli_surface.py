"""The command line as people expect it: help, version, plain errors."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from trajgen import __version__
from trajgen.cli.help import RICH_HELP_MIN_COLUMNS
from trajgen.robots.catalog import ROBOTS
from trajgen.tasks import TASKS

COMMANDS = ["run", "bench", "report", "tasks", "kinds", "checks", "robots", "chat", "demo"]


def trajgen(*args: str, columns: int = 80) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "COLUMNS": str(columns), "TERM": "dumb"}
    env.pop("TRAJGEN_LLM", None)
    return subprocess.run(
        [sys.executable, "-c", "from trajgen.cli import main; main()", *args],
        capture_output=True, text=True, env=env, timeout=120, check=False,
    )  # fmt: skip


def test_version_and_short_help() -> None:
    assert trajgen("--version").stdout.strip() == __version__
    short, long = trajgen("-h"), trajgen("--help")
    assert short.returncode == 0 and short.stdout == long.stdout
    for name in COMMANDS:
        assert name in short.stdout


def test_python_m_trajgen_is_the_command() -> None:
    out = subprocess.run(
        [sys.executable, "-m", "trajgen", "--version"],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == __version__


@pytest.mark.parametrize("command", COMMANDS)
def test_help_has_no_type_noise_and_no_twins_for_switches(command: str) -> None:
    out = trajgen(command, "-h")
    assert out.returncode == 0, out.stderr
    assert not re.search(r"<(bool|str|int|path|list\[\w+\]|int range)>", out.stdout), out.stdout
    for switch in ("--no-list-presets", "--no-json", "--no-quiet", "--no-retry-errors"):
        assert switch not in out.stdout


HELP_DOORS = ["run", "chat", "bench"]
"""The commands with the episode options: the longest help there is."""


def _records(command: str) -> tuple[list[tuple[str, str]], list[str], list[str]]:
    """The command's (names, help) of every shown option and argument, every flag, and
    its help's paragraphs, as the command itself holds them."""
    import typer

    from trajgen.cli.app import app
    from trajgen.cli.help import paragraphs, tidy_command

    cmd = tidy_command(typer.main.get_command(app)).commands[command]
    ctx = typer.Context(cmd, info_name=command)
    params = cmd.get_params(ctx)
    records = [r for p in params if (r := p.get_help_record(ctx)) is not None]
    flags = [f for p in params if not p.hidden for f in (*p.opts, *p.secondary_opts)]
    return records, [f for f in flags if f.startswith("-")], paragraphs(cmd.help or "")


def _help_column(text: str) -> int:
    """Characters from where the help column starts (the deepest indent of a line that
    continues an option's help) to the right edge of the longest line, inside any box."""
    lines = [line.strip("│╭╮╰╯") for line in text.splitlines()]
    indents = [len(line) - len(line.lstrip()) for line in lines if line.strip()]
    return max(len(line) for line in lines) - max((i for i in indents if i > 2), default=0)


@pytest.mark.parametrize("command", HELP_DOORS)
def test_help_at_80_columns_reads_whole(command: str) -> None:
    out = trajgen(command, "-h", columns=80)
    assert out.returncode == 0, out.stderr
    assert all(len(line) <= 80 for line in out.stdout.splitlines())
    assert _help_column(out.stdout) >= 40
    shown = " ".join(out.stdout.split())
    records, flags, docstring = _records(command)
    for names, help_text in records:  # every option, its help whole: no fragment, no cut
        assert " ".join(f"{names} {help_text}".split()) in shown, names
    assert len(records) >= 40 and len(flags) > len(records)
    for paragraph in docstring:  # the docstring as paragraphs, whole
        assert paragraph in shown


@pytest.mark.parametrize("command", HELP_DOORS)
def test_help_on_a_wide_terminal_keeps_the_panels_and_a_usable_column(command: str) -> None:
    out = trajgen(command, "-h", columns=RICH_HELP_MIN_COLUMNS)
    assert out.returncode == 0, out.stderr
    assert "╭─ Episode (trajgen.EpisodeSpec) ─" in out.stdout
    assert _help_column(out.stdout) >= 40
    assert "…" not in out.stdout
    _, flags, _ = _records(command)
    for flag in flags:
        assert re.search(rf"(?<![\w-]){re.escape(flag)}(?![\w-])", out.stdout), flag


def test_tasks_at_80_columns_breaks_no_word() -> None:
    out = trajgen("tasks", columns=80).stdout
    words = {w for t in TASKS.values() for w in f"{t.id} {t.instruction} {t.criterion}".split()}
    words |= {f"({', '.join(t.tags)})" for t in TASKS.values()}
    for line in out.splitlines():
        assert len(line) <= 80
    printed = set(out.replace("success:", " ").split()) - {"30", "tasks"}
    joined = " ".join(sorted(words))
    broken = [w for w in printed if w not in joined]
    assert not broken, broken


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (["--trial", "-1"], "--trial"),
        (["--attempts", "0"], "--attempts"),
        (["--task", "no_such_task"], "unknown task 'no_such_task'; valid tasks"),
        (["--instruction", "wave"], "exactly one of --scene"),
        (["--instruction", " ", "--scene", "apple"], "the instruction is empty"),
        (["--instruction", "wave", "--scene", "aple"], "did you mean 'apple'"),
        (["--instruction", "wave", "--scene", "apple", "--llm", "reference"],
         "only solves the benchmark tasks"),
        (["--task", "pick_up_bowl", "--detector", "owlv2"], "needs --weights DIR"),
        (["--task", "pick_up_bowl", "--detector", "yolo"], "valid: sim, langsam, owlv2, gdino-sam"),
        (["--task", "pick_up_bowl", "--robot", "nao"], "unknown robot 'nao'; valid robots: "),
        (["--task", "pick_up_bowl", "--robot-host", "h"], "runs in simulation and takes no "
                                                         "--robot-host"),
        (["--task", "pick_up_bowl", "--robot", "franky", "--robot-host", "h"],
         "is a real robot: give its camera, --camera recorded:DIR|realsense:CALIB"),
        (["--task", "pick_up_bowl", "--robot", "franky", "--robot-host", "h", "--camera",
          "recorded:d"], "no simulator segmentation: give --detector one of langsam, owlv2, "
                         "gdino-sam"),
        (["--task", "pick_up_bowl", "--robot", "franky", "--robot-host", "h", "--camera",
          "webcam:0", "--detector", "owlv2"], "'webcam:0' is not one of recorded:DIR|realsense"),
        (["--task", "pick_up_bowl", "--camera", "recorded:d"], "--camera goes with a real robot"),
        (["--instruction", "pick up the can", "--robot", "franky", "--robot-host", "h"],
         "is a real robot: give its camera"),
    ],
)  # fmt: skip
def test_bad_run_input_is_a_short_error(args: list[str], expected: str) -> None:
    out = trajgen("run", *args, columns=200)
    assert out.returncode == 2
    assert expected in " ".join(out.stderr.split())
    assert "Traceback" not in out.stderr and "validation error" not in out.stderr


@pytest.mark.parametrize("command", [["chat", "--task", "pick_up_bowl"], ["bench"]])
def test_an_unknown_robot_is_refused_by_chat_and_bench_too(command: list[str]) -> None:
    out = trajgen(*command, "--robot", "nao", columns=200)
    assert out.returncode == 2
    valid = ", ".join(sorted(ROBOTS))
    assert f"unknown robot 'nao'; valid robots: {valid}" in " ".join(out.stderr.split())


def test_bench_refuses_a_real_robot_naming_the_simulated_ones() -> None:
    out = trajgen("bench", "--robot", "franky", "--robot-host", "h", columns=200)
    assert out.returncode == 2
    said = " ".join(out.stderr.split())
    assert "need a simulated robot (panda, sawyer)" in said and "trajgen run --robot franky" in said


def test_robots_lists_every_catalogue_entry() -> None:
    out = trajgen("robots", "--json")
    assert out.returncode == 0, out.stderr
    rows = [json.loads(line) for line in out.stdout.splitlines()]
    assert {r["name"] for r in rows} == set(ROBOTS)
    panda = next(r for r in rows if r["name"] == "panda")
    assert panda["runs"] == "simulation" and panda["max_opening"] == 0.08 and panda["buildable"]
    table = trajgen("robots", columns=200).stdout
    assert all(name in table for name in ROBOTS) and "0.35-0.70" in table
    assert "pip install 'trajgen[franky]'" in table  # the extra, not read as markup


@pytest.mark.parametrize("command", ["robots", "kinds"])
def test_catalogues_read_whole_on_a_narrow_terminal(command: str) -> None:
    narrow = trajgen(command, columns=80).stdout
    assert "…" not in narrow and all(len(line) <= 80 for line in narrow.splitlines())
    words = " ".join(narrow.split())
    if command == "robots":
        assert "needs: pip install 'trajgen[franky]' and a robot at --robot-host" in words
        assert "arm: Franka Emika Panda (MuJoCo Menagerie)" in words
    else:
        assert "names in a scene: can, soda can, coke can" in words


def test_detector_weights_directory_is_checked(tmp_path: Path) -> None:
    out = trajgen("run", "--task", "pick_up_bowl", "--detector", "gdino-sam", "--weights",
                  str(tmp_path), columns=200)  # fmt: skip
    assert out.returncode == 2
    assert "no grounding-dino/ in" in " ".join(out.stderr.split())


def test_results_folder_is_ignored_like_runs() -> None:
    ignored = (Path(__file__).parents[1] / ".gitignore").read_text().split()
    assert "runs/" in ignored and "results/" in ignored
