"""What the `trajgen run` command does, apart from parsing its options; the exit codes
of `trajgen run` and `trajgen bench`."""

from __future__ import annotations

import json
import signal
import traceback
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from types import FrameType

import typer
from rich.console import Console
from rich.text import Text

from trajgen.agent import ConsoleObserver, EpisodeConfig, EpisodeRecord, EpisodeSpec
from trajgen.agent.nomodel import NoModelError
from trajgen.errors import UsageError
from trajgen.exitcodes import (
    EXIT_HARNESS_ERROR,
    EXIT_INTERRUPTED,
    EXIT_MODEL_FAILED,
    EXIT_RAN,
    EXIT_USAGE,
)
from trajgen.llm import LLMError
from trajgen.perception.detectors import DETECTORS, DetectorSetupError
from trajgen.tasks.scenes import SceneError
from trajgen.text import shown
from trajgen.viz.viewer import display_problem
from trajgen.wiring import (
    CAMERA_FORMS,
    CameraSetupError,
    EpisodeParts,
    RobotSetupError,
    RunOptions,
    assemble,
    backend_line,
    check_robot,
    new_run_id,
    open_camera,
    record_name,
    run_parts,
    show_retries,
)
from trajgen.wiring.rerun_file import RerunSetupError, load_rerun

__all__ = [
    "EXIT_HARNESS_ERROR",
    "EXIT_INTERRUPTED",
    "EXIT_MODEL_FAILED",
    "EXIT_RAN",
    "EXIT_USAGE",
    "assemble_for_usage",
    "attempts_line",
    "check_real_inputs",
    "check_viewer",
    "parts_lines",
    "run_command",
    "summary_line",
]

_HINTS: tuple[tuple[type[Exception], str | None], ...] = (
    (SceneError, "--scene"),
    (RobotSetupError, "--robot"),
    (CameraSetupError, "--camera"),
    (NoModelError, "--llm"),
    (DetectorSetupError, "--detector"),
    (ImportError, "--detector"),
    (FileNotFoundError, "--detector"),
    (UsageError, None),
    (LLMError, None),
)
"""What assemble may refuse a spec with, and the option each names (None: the message
names it)."""


def assemble_for_usage(spec: EpisodeSpec) -> EpisodeParts:
    """assemble(spec), its refusals as usage errors (BadParameter, one line that names
    what would be valid) for `run` and `chat`."""
    try:
        return assemble(spec)
    except tuple(kind for kind, _ in _HINTS) as exc:
        hint = next(h for kind, h in _HINTS if isinstance(exc, kind))
        raise typer.BadParameter(str(exc), param_hint=hint) from None


def check_viewer(viewer_speed: float | None) -> None:
    """--viewer refused before anything runs when there is no display or the speed is
    not positive."""
    if viewer_speed is None:
        return
    problem = display_problem()
    if problem is not None:
        raise typer.BadParameter(problem, param_hint="--viewer")
    if not viewer_speed > 0:
        raise typer.BadParameter(f"--viewer-speed must be > 0, got {viewer_speed}")


def check_real_inputs(spec: EpisodeSpec) -> None:
    """The robot, and a real one's camera and detector, checked before anything is built:
    BadParameter (one line) naming what to give or install and the valid forms."""
    try:
        entry = check_robot(spec.config.robot, spec.real.robot_host)
    except RobotSetupError as exc:
        raise typer.BadParameter(str(exc), param_hint="--robot") from None
    if entry.runs == "simulation":
        return
    if spec.real.camera is None:
        raise typer.BadParameter(
            f"robot {entry.name!r} is a real robot: give its camera, --camera {CAMERA_FORMS}",
            param_hint="--camera",
        )
    if spec.segmenter.detector == "sim":
        raise typer.BadParameter(
            f"a real camera has no simulator segmentation: give --detector one of "
            f"{', '.join(d for d in DETECTORS if d != 'sim')} (with --weights DIR)",
            param_hint="--detector",
        )


def parts_lines(parts: EpisodeParts) -> list[tuple[str, str]]:
    """What `run` and `chat` say before they start, as (text, style): why the environment
    chose the backend, which backend, the attempts and loop modes."""
    lines: list[tuple[str, str]] = []
    if parts.chosen_because is not None:
        lines.append((f"model: {parts.spec.model.llm} ({parts.chosen_because})", "yellow"))
    if parts.control is not None:
        lines.append((f"backend: the {parts.control} control (not a language model)", "dim"))
    else:
        lines.append((backend_line(None if parts.scripted else parts.llm), "dim"))
    lines.append((attempts_line(parts.spec.config), "dim"))
    return lines


def attempts_line(config: EpisodeConfig) -> str:
    """What `run` and `chat` say at the start: the attempts allowed and the loop's modes."""
    n = config.max_attempts
    plural = "s" if n > 2 else ""
    replan = f"re-planning on, up to {n - 1} re-plan{plural}" if n > 1 else "re-planning off"
    return (
        f"attempts: up to {n} ({replan}); loop {config.loop}, track {config.track}, "
        f"between attempts {config.between_attempts}"
    )


def summary_line(record: EpisodeRecord, path: Path | None) -> dict[str, object]:
    """The one-line JSON summary of an episode."""
    return {
        "task": record.task_id,
        "task_source": record.task_source,
        "instruction": record.instruction,
        "llm": record.llm,
        "backend": record.backend,
        "robot": record.config.robot,
        "scripted_reference": record.scripted_reference,
        "control": record.llm.removeprefix("control:").split("/")[0]
        if record.backend == "control"
        else None,
        "success_ground_truth": record.success_ground_truth,
        "success_model": record.success_model,
        "end_reason": record.end_reason,
        "attempts": len(record.attempts),
        "turns": record.turns,
        "tokens": record.tokens.model_dump(),
        "llm_retries": record.llm_retries,
        "wall_s": round(record.wall_s, 3),
        "record": None if path is None else str(path),
        "video": None if record.video is None or path is None else str(path.parent / record.video),
    }


@contextmanager
def _sigterm_as_interrupt() -> Iterator[None]:
    """SIGTERM raises KeyboardInterrupt while held (as Ctrl-C does), so that a
    terminated episode ends as interrupted with its record; the old handler after."""

    def interrupt(signum: int, frame: FrameType | None) -> None:
        raise KeyboardInterrupt(f"signal {signal.Signals(signum).name}")

    try:
        old = signal.signal(signal.SIGTERM, interrupt)
    except ValueError:  # not the main thread: signals stay as they are
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)


def _harness_error(console: Console, exc: Exception, path: Path) -> None:
    """Say in one line that trajgen failed, where the record is (when it was written)
    and where the traceback went (beside it, or on the console)."""
    console.print(
        Text(
            f"trajgen run: harness error, the episode could not run: "
            f"{shown(f'{type(exc).__name__}: {exc}')}",
            style="red",
        )
    )
    if path.is_file():
        console.print(Text(f"record: {path}"))
    trace = path.with_suffix(".error.txt")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        trace.write_text(shown(traceback.format_exc()), encoding="utf-8")
        console.print(Text(f"traceback: {trace}"))
    except OSError:
        console.print(Text(shown(traceback.format_exc())))


def _check_rerun(rerun: Path | None) -> None:
    """--rerun refused before anything runs when the rerun-sdk is missing or the path is
    a directory (BadParameter naming the file to give)."""
    if rerun is None:
        return
    try:
        load_rerun()
    except RerunSetupError as exc:
        raise typer.BadParameter(str(exc), param_hint="--rerun") from None
    if rerun.is_dir():
        raise typer.BadParameter(
            f"{rerun} is a directory; give the recording's file, e.g. {rerun / 'episode.rrd'}",
            param_hint="--rerun",
        )


def _say_who_acts(console: Console, parts: EpisodeParts) -> None:
    """parts_lines, and a warning when the actor is a control or the scripted reference."""
    for text, style in parts_lines(parts):
        console.print(Text(shown(text), style=style))
    if parts.control is not None:
        console.print(
            f"[yellow]running the {parts.control} control: a scripted policy made to fail, "
            "not a language model; its results never count as one's[/yellow]"
        )
    elif parts.scripted:
        console.print(
            "[yellow]running the task's scripted reference policy: it is not a language "
            "model, and its results never count as one's[/yellow]"
        )


def _run_episode(
    parts: EpisodeParts,
    console: Console,
    path: Path,
    *,
    observer: ConsoleObserver | None,
    viewer_speed: float | None,
    run_id: str,
) -> EpisodeRecord | int:
    """Run the episode whose record goes to path: its record, or the exit code when it
    was interrupted (EXIT_INTERRUPTED) or trajgen failed (EXIT_HARNESS_ERROR, said in one
    line). A scene or robot the simulator refuses is a usage error (BadParameter)."""
    spec = parts.spec
    try:
        source = None if spec.real.camera is None else open_camera(spec.real.camera)
    except CameraSetupError as exc:
        raise typer.BadParameter(str(exc), param_hint="--camera") from None
    try:
        with _sigterm_as_interrupt():
            return run_parts(parts, RunOptions(observer, viewer_speed, source, run_id))
    except SceneError as exc:  # from the scene text or the simulator alike
        hint = "--scene" if spec.goal.scene is not None else None
        raise typer.BadParameter(str(exc), param_hint=hint) from None
    except RobotSetupError as exc:
        raise typer.BadParameter(str(exc), param_hint="--robot") from None
    except KeyboardInterrupt:
        said = f"record: {path}" if path.is_file() else "no record (the episode had not begun)"
        console.print(Text(f"trajgen run: interrupted; {said}", style="yellow"))
        return EXIT_INTERRUPTED
    except Exception as exc:  # a harness bug: say so in one line, keep the traceback
        _harness_error(console, exc, path)
        return EXIT_HARNESS_ERROR
    finally:
        if source is not None:
            source.close()


def _show_result(console: Console, record: EpisodeRecord, parts: EpisodeParts, path: Path) -> None:
    """The end of `trajgen run`: the task, both verdicts, the counts and the files."""
    spec, the_task = parts.spec, parts.task
    truth = record.attempts[-1].ground_truth
    gt_words: dict[bool | None, Text] = {
        True: Text("success", style="green"),
        False: Text("failure", style="red"),
        None: Text("none (no success check: the model's verdict only)"),
    }
    gt = gt_words[record.success_ground_truth]
    judged = {True: "success", False: "failure", None: "no verdict"}[record.success_model]
    console.rule("result")
    trial, seed = spec.goal.trial, spec.goal.seed
    console.print(
        Text(shown(f"task: {the_task.instruction}  ({the_task.id}, trial {trial}, seed {seed})"))
    )
    reason = Text(shown(f" ({truth.reason})")) if truth else Text()
    console.print(Text.assemble("ground truth: ", gt, reason))
    if record.backend != "model":
        console.print(
            f"verdict of the task's table-only scripted judge: {judged}; "
            f"episode ended: {record.end_reason}"
        )
    else:
        console.print(f"the model's verdict: {judged}; episode ended: {record.end_reason}")
    retried = f", {record.llm_retries} HTTP retries" if record.llm_retries else ""
    console.print(
        f"{len(record.attempts)} attempt(s), {record.turns} turns, {record.tokens.total} tokens"
        f"{retried}, {record.wall_s:.1f} s"
    )
    console.print(Text(f"record: {path}"))
    if record.video:
        console.print(Text(f"video: {spec.output.out_dir / record.video}"))
    if spec.output.rerun is not None:
        console.print(Text(f"rerun recording: {spec.output.rerun}"))


def run_command(
    spec: EpisodeSpec, *, json_out: bool, quiet: bool, viewer_speed: float | None = None
) -> int:
    """Run one episode as `trajgen run` does; returns the exit code (EXIT_*).
    viewer_speed: follow it in MuJoCo's viewer at this multiple of real time."""
    console = Console(stderr=json_out, highlight=False)
    show_retries(console)
    check_viewer(viewer_speed)
    check_real_inputs(spec)
    _check_rerun(spec.output.rerun)
    parts = assemble_for_usage(spec)
    _say_who_acts(console, parts)
    run_id = new_run_id()
    spec = parts.spec
    ident = record_name(parts.task.id, spec.goal.trial, spec.goal.seed, spec.config.robot, run_id)
    path = spec.output.out_dir / f"{ident}.json"
    observer = None if quiet or json_out else ConsoleObserver(console)
    record = _run_episode(
        parts, console, path, observer=observer, viewer_speed=viewer_speed, run_id=run_id
    )
    if isinstance(record, int):
        return record
    code = EXIT_MODEL_FAILED if record.end_reason == "llm_error" else EXIT_RAN
    if json_out:
        typer.echo(json.dumps(summary_line(record, path)))
        return code
    _show_result(console, record, parts, path)
    if code == EXIT_MODEL_FAILED:
        console.print(
            "[red]the model could not be reached or refused: the episode did not run to its "
            "end (exit code 3)[/red]"
        )
    return code
