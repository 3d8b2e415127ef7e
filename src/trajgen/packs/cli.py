"""What `trajgen pack`, `trajgen verify` and `trajgen leaderboard` do, apart from parsing
their options. Text from a pack (names, replies, provenance) is shown with control
characters escaped and never read as markup."""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from pathlib import Path

import typer

from trajgen.agent.record import Provenance
from trajgen.exitcodes import EXIT_RAN, EXIT_USAGE
from trajgen.packs.archive import PackError
from trajgen.packs.compare import ABS_TOLERANCE, REL_TOLERANCE
from trajgen.packs.leaderboard import pack_boards
from trajgen.packs.make import make_pack
from trajgen.packs.verify import Replayed, verify_pack
from trajgen.report.leaderboard import boards_text, write_leaderboard_html
from trajgen.text import shown

__all__ = ["EXIT_NOT_IDENTICAL", "leaderboard_command", "pack_command", "verify_command"]

EXIT_NOT_IDENTICAL = 1
"""`trajgen verify`: some episode replayed differently or could not be replayed."""


def _line(text: str) -> str:
    return shown(text).replace("\n", "\\n")


def _fail(command: str, exc: Exception) -> int:
    typer.echo(f"trajgen {command}: {_line(str(exc))}", err=True)
    return EXIT_USAGE


def pack_command(db: Path, out: Path, cache: Path | None) -> int:
    try:
        made = make_pack(db, out, cache)
    except (PackError, FileNotFoundError, RuntimeError) as exc:
        return _fail("pack", exc)
    typer.echo(
        f"{made.path}: {made.episodes} episodes ({made.records} records), "
        f"{made.cache_entries} recorded replies, {made.members} members, "
        f"{made.unpacked_bytes} bytes unpacked, {made.packed_bytes} packed"
    )
    for note in made.notes:
        typer.echo(f"note: {note}")
    return EXIT_RAN


def machine(prov: Provenance | None) -> str:
    """A provenance on one line: CPU, platform, Python, GL renderer, versions."""
    if prov is None:
        return "not recorded (a record before version 5)"
    packages = ", ".join(f"{k} {v}" for k, v in sorted(prov.packages.items()))
    said = (
        f"CPU {prov.cpu or '?'}; {prov.platform or '?'}; Python {prov.python or '?'}; "
        f"GL {prov.gl_renderer or 'none used'}; trajgen {prov.trajgen or '?'} "
        f"({(prov.commit or 'no commit')[:12]}{', dirty' if prov.dirty else ''}); {packages}"
    )
    return _line(said)


def _episode_line(r: Replayed) -> str:
    e = r.episode
    where = f"{e.experiment} | {e.variant} | {e.task_id} trial {e.trial} seed {e.seed}"
    return f"{r.outcome:<15} {_line(where)}: {_line(r.why)}"


def verify_command(pack: Path) -> int:
    typer.echo(f"verifying {_line(str(pack))}: each episode replayed offline on this machine")
    try:
        done = verify_pack(pack, on_episode=lambda r: typer.echo(_episode_line(r)))
    except PackError as exc:
        return _fail("verify", exc)
    counts = Counter(r.outcome for r in done.episodes)
    typer.echo(
        f"{len(done.episodes)} episodes: {counts['identical']} identical, "
        f"{counts['different']} different, {counts['not replayable']} not replayable"
    )
    typer.echo(
        "compared: verdicts, end reasons and model replies exactly; measured values (and "
        f"numbers in printed output) within {ABS_TOLERANCE} + {REL_TOLERANCE:.0%} of the "
        "larger (m, rad, s): floating-point results differ between CPUs"
    )
    recorded = Counter(machine(r.recorded_on) for r in done.episodes)
    for said, n in recorded.items():
        typer.echo(f"recorded on ({n} episodes): {said}")
    typer.echo(f"packed on: {machine(done.manifest.packed_by)}")
    typer.echo(f"replayed on: {machine(done.replayed_on)}")
    return EXIT_RAN if done.all_identical else EXIT_NOT_IDENTICAL


def leaderboard_command(packs: Sequence[Path], html: Path | None) -> int:
    try:
        made = pack_boards(packs)
    except (PackError, FileNotFoundError, RuntimeError) as exc:
        return _fail("leaderboard", exc)
    typer.echo(boards_text(made), nl=False)
    if html is not None:
        typer.echo(f"{write_leaderboard_html(made, html)}")
    return EXIT_RAN
