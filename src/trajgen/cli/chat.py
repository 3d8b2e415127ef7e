"""`trajgen chat`: type commands for the robot, one after another, in one scene.

Each line is a command the model carries out as in `trajgen run` (detect, plan,
execute, judge, re-plan) from the state the previous one left; lines starting
with "/" are the session's own commands (/help lists them). Ctrl-C during a
command stops the motion (the arm holds where it is) and returns to the prompt;
a second Ctrl-C exits. Input history is kept with readline. On exit the session
record (every command and its episode record) is written to the record directory.
"""

from __future__ import annotations

import contextlib
import signal
import sys
from collections.abc import Callable, Iterator
from pathlib import Path
from types import FrameType

import typer
from rich.console import Console
from rich.table import Table
from rich.text import Text

from trajgen.agent import ConsoleObserver, EpisodeSpec
from trajgen.agent.nomodel import NoModelError
from trajgen.cli.commands import assemble_for_usage, check_viewer, parts_lines
from trajgen.exitcodes import EXIT_INTERRUPTED
from trajgen.tasks.scenes import SceneError
from trajgen.text import shown
from trajgen.wiring import RobotSetupError
from trajgen.wiring.session import SessionRunner, conversation_tokens, load_session

__all__ = ["SLASH_COMMANDS", "chat_command", "report_session"]

HISTORY_FILE = Path.home() / ".trajgen_history"
"""Where readline keeps the typed lines between sessions."""

SLASH_COMMANDS = {
    "/help": "list these commands",
    "/reset": "put the scene back as it was first built and forget the conversation",
    "/scene": "the objects: where they were placed and where they are now",
    "/prompt": "the conversation the next command continues (sizes, and the system prompt)",
    "/video": "where the last command's video is",
    "/save": "write the session record now (/save PATH to choose the file)",
    "/quit": "write the session record and leave (also Ctrl-D)",
}


def _readline(history: Path) -> Callable[[], None]:
    """Turn on readline history for input(); returns what saves it."""
    try:
        import readline
    except ImportError:  # not on every platform
        return lambda: None
    with contextlib.suppress(OSError):
        readline.read_history_file(history)
    readline.set_history_length(1000)

    def save() -> None:
        with contextlib.suppress(OSError):
            readline.write_history_file(history)

    return save


def _take_ctrl_c() -> None:
    """At a terminal, Ctrl-C reaches the chat even when it was started with SIGINT ignored
    or blocked (launchers and non-interactive shells pass that on to their children)."""
    if sys.stdin.isatty():
        signal.signal(signal.SIGINT, signal.default_int_handler)
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})


@contextlib.contextmanager
def _interruptible(session: SessionRunner, console: Console) -> Iterator[None]:
    """While a command runs: the first Ctrl-C stops its motion, a second one exits."""
    presses = 0

    def handler(signum: int, frame: FrameType | None) -> None:
        nonlocal presses
        presses += 1
        if presses > 1:
            raise KeyboardInterrupt
        session.request_stop()
        sys.stderr.write("\nstopping the motion (Ctrl-C again to leave) ...\n")

    previous = signal.signal(signal.SIGINT, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def _scene_table(session: SessionRunner) -> Table:
    table = Table(title="scene (m, rad)")
    for column in ("object", "kind", "colour", "placed at", "now at"):
        table.add_column(column)
    for o in session.scene.objects:
        x, y, z = (float(v) for v in session.env.world.object_pose(o.name).pos)
        table.add_row(
            Text(o.name),
            Text(o.kind),
            Text(o.colour or "(default)"),
            f"({o.x:.3f}, {o.y:.3f})",
            f"({x:.3f}, {y:.3f}, {z:.3f})",
        )
    return table


def _show_prompt(session: SessionRunner, console: Console) -> None:
    context = session.context()
    if not context:
        why = "--fresh-context is on" if session.fresh_context else "no command has run yet"
        console.print(f"the next command starts from the main prompt ({why}):")
        console.print(Text(shown(session._prompts.system())))
        return
    console.print(
        f"the next command continues {len(context)} messages, about "
        f"{conversation_tokens(context)} tokens (kept under {session.max_context_tokens}):"
    )
    for m in context[1:]:
        first = m.content.strip().splitlines()[0] if m.content.strip() else ""
        console.print(Text(shown(f"  {m.role:9} {len(m.content):6} chars  {first[:60]}")))


def _result_line(session: SessionRunner) -> str:
    rec = session.commands[-1].record
    judged = {True: "success", False: "failure", None: "no verdict"}[rec.success_model]
    truth = {True: "success", False: "failure", None: "none (no success check)"}[
        rec.success_ground_truth
    ]
    who = "the scripted reference's verdict" if rec.backend != "model" else "the model's verdict"
    return (
        f"{who}: {judged}; ground truth: {truth}; ended: {rec.end_reason.replace('_', ' ')}; "
        f"{len(rec.attempts)} attempt(s), {rec.turns} turns, {rec.tokens.total} tokens"
    )


def _slash(line: str, session: SessionRunner, console: Console, record_dir: Path) -> bool:
    """Run a slash command; False when the session should end."""
    word, _, rest = line.partition(" ")
    if word == "/help":
        for name, text in SLASH_COMMANDS.items():
            console.print(f"  {name:8} {text}")
        console.print("  anything else is a command for the robot; Ctrl-C stops a motion")
    elif word == "/reset":
        session.reset()
        console.print("the scene is as first built; the conversation starts afresh")
    elif word == "/scene":
        console.print(_scene_table(session))
        p = session.pose
        console.print(Text(f"gripper at [{p.x:.3f}, {p.y:.3f}, {p.z:.3f}, {p.yaw:.3f}]"))
    elif word == "/prompt":
        _show_prompt(session, console)
    elif word == "/video":
        if session.last_video is None:
            console.print("no video yet (or --no-video)")
        else:
            console.print(Text(f"video: {session.last_video}"))
    elif word == "/save":
        path = Path(rest.strip()) if rest.strip() else record_dir / f"{session.id}.json"
        console.print(Text(f"session record: {session.save(path)}"))
    elif word in ("/quit", "/exit"):
        return False
    else:
        console.print(
            Text(shown(f"unknown command {word!r}; commands: {', '.join(SLASH_COMMANDS)}"))
        )
    return True


def _command(session: SessionRunner, line: str, console: Console) -> None:
    with _interruptible(session, console):
        try:
            session.run(line)
        except NoModelError as exc:
            console.print(Text(shown(str(exc)), style="yellow"))
            return
    if session.stopped:
        console.print(Text("stopped: the arm holds where it is", style="yellow"))
    console.print(Text(_result_line(session)))


def chat_command(
    spec: EpisodeSpec,
    *,
    fresh_context: bool = False,
    history: Path = HISTORY_FILE,
    viewer_speed: float | None = None,
) -> int:
    """Run the interactive session on spec's scene (its goal: task or scene_from, that
    task's scene, or scene; the commands are typed); returns the exit code. The session
    record and each command's record and video go to spec's output.out_dir.
    viewer_speed: follow it in MuJoCo's viewer at this multiple of real time."""
    console = Console(highlight=False)
    if spec.goal.instruction is not None:
        raise typer.BadParameter(
            "a chat's commands are typed at its prompt; --instruction is for `trajgen run`"
        )
    if spec.goal.task is not None:  # the task's scene; typing its instruction gets its check
        spec = spec.with_fields(task=None, scene_from=spec.goal.task)
    check_viewer(viewer_speed)
    parts = assemble_for_usage(spec)
    for text, style in parts_lines(parts):
        suffix = " per command" if text.startswith("attempts:") else ""
        console.print(Text(shown(text + suffix), style=style))
    if parts.llm is None:
        console.print(
            "[yellow]the scripted reference is not a language model: it answers the benchmark "
            "instructions (`trajgen tasks`) only[/yellow]"
        )
    record_dir = parts.spec.output.out_dir
    try:
        session = SessionRunner.from_parts(
            parts,
            observer=ConsoleObserver(console),
            fresh_context=fresh_context,
            viewer_speed=viewer_speed,
        )
    except SceneError as exc:  # from the scene text or the simulator alike
        hint = "--scene" if parts.spec.goal.scene is not None else None
        raise typer.BadParameter(str(exc), param_hint=hint) from None
    except RobotSetupError as exc:
        raise typer.BadParameter(str(exc), param_hint="--robot") from None
    save_history = _readline(history)
    _take_ctrl_c()
    names = ", ".join(o.name for o in session.scene.objects)
    console.print(Text(shown(f"scene: {names}. Type a command for the robot, or /help.")))
    code = 0
    presses = 0
    try:
        while True:
            try:
                line = input("trajgen> ").strip()
            except EOFError:
                break
            except KeyboardInterrupt:
                presses += 1
                if presses > 1:
                    code = EXIT_INTERRUPTED
                    break
                console.print("\n(Ctrl-C again, or /quit, to leave)")
                continue
            presses = 0
            if not line:
                continue
            if line.startswith("/"):
                if not _slash(line, session, console, record_dir):
                    break
                continue
            _command(session, line, console)
    except KeyboardInterrupt:
        code = EXIT_INTERRUPTED
    finally:
        save_history()
        path = session.save(record_dir / f"{session.id}.json")
        session.close()
        console.print(Text(f"\nsession record ({len(session.commands)} commands): {path}"))
    return code


def report_session(path: Path) -> int:
    """Print a session record: each command, how it ended, and its verdicts."""
    console = Console(highlight=False)
    try:
        rec = load_session(path)
    except (OSError, ValueError) as exc:
        console.print(Text(shown(f"trajgen report: {path} is not a session record ({exc})")))
        return 2
    console.print(
        Text(
            shown(f"session on {rec.scene_source} with {rec.llm}: {len(rec.commands)} commands")
            + (", one conversation" if not rec.fresh_context else ", each from the main prompt")
        )
    )
    table = Table()
    for column in ("#", "command", "model's verdict", "ground truth", "ended", "attempts"):
        table.add_column(column)
    words = {True: "success", False: "failure", None: "-"}
    for c in rec.commands:
        r = c.record
        mark = " (after /reset)" if c.index in rec.resets else ""
        table.add_row(
            str(c.index + 1),
            Text(shown(c.instruction) + mark),
            words[r.success_model],
            words[r.success_ground_truth],
            r.end_reason.replace("_", " "),
            str(len(r.attempts)),
        )
    console.print(table)
    return 0
