"""What the `trajgen export lerobot` command does, apart from parsing its options."""

from __future__ import annotations

from pathlib import Path

import typer

from trajgen.errors import TrajgenError
from trajgen.exitcodes import EXIT_RAN, EXIT_USAGE, exit_code_for
from trajgen.export.lerobot import export_lerobot

__all__ = ["export_lerobot_command"]


def export_lerobot_command(
    db: Path, out: Path, *, fps: int, include_failures: bool, tasks: str | None
) -> int:
    """Export db to out and say what was written; the exit code (2 for bad usage, with the
    reason on stderr)."""
    wanted = [t.strip() for t in tasks.split(",") if t.strip()] if tasks else None
    try:
        done = export_lerobot(db, out, fps=fps, include_failures=include_failures, tasks=wanted)
    except FileNotFoundError as exc:
        typer.echo(f"trajgen export lerobot: {exc}", err=True)
        return EXIT_USAGE
    except TrajgenError as exc:
        typer.echo(f"trajgen export lerobot: {exc}", err=True)
        return exit_code_for(exc)
    skipped = [
        f"{n} {what}"
        for n, what in (
            (done.failures_skipped, "failed (--all keeps them)"),
            (done.without_record, "without a record"),
            (done.without_states, "without a state log"),
        )
        if n
    ]
    reference = (
        f", {done.reference_episodes} of them the scripted reference (not a model)"
        if done.reference_episodes
        else ""
    )
    typer.echo(
        f"{done.episodes} episodes{reference}, {done.frames} frames at {fps} Hz, "
        f"{done.tasks} tasks -> {done.out} ({done.wall_s:.1f} s, {done.render_s:.1f} s rendering)"
    )
    if skipped:
        typer.echo(f"passed over: {', '.join(skipped)}")
    return EXIT_RAN
