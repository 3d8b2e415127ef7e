"""`trajgen report`: tables, plots, one HTML page and a page per episode from a results database.

Model rows and the scripted reference's rows are two populations: each gets its own tables,
plots and totals, and no number ever mixes them.
"""

from __future__ import annotations

import os
import re
import shutil
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from trajgen.agent.record import EpisodeRecord, load_record
from trajgen.bench.rows import EpisodeRow
from trajgen.report.episode_page import REFERENCE_LABEL, episode_html
from trajgen.report.leaderboard import Sourced, boards, write_leaderboard_html
from trajgen.report.pictures import episode_pictures
from trajgen.report.plots import Plot, draw_plots
from trajgen.report.render import table_csv, table_markdown
from trajgen.report.source import load_meta, load_rows
from trajgen.report.tables import (
    Cell,
    Episode,
    Table,
    attempts_table,
    confusion_table,
    executable_table,
    failure_table,
    group_label,
    groups,
    success_table,
    tokens_table,
    verdict_matrix,
)
from trajgen.report.templating import render

__all__ = ["Report", "build_report", "split_populations", "write_report"]


@dataclass(frozen=True)
class Report:
    """What was written: index (HTML), markdown, every CSV table, plot and episode page."""

    out_dir: Path
    index: Path
    markdown: Path
    tables: tuple[Path, ...]
    plots: tuple[Path, ...]
    episode_pages: tuple[Path, ...]
    model_rows: int
    reference_rows: int


@dataclass(frozen=True)
class _Listed:
    """A table and the href of its CSV file (from the index)."""

    table: Table
    csv_href: str


@dataclass(frozen=True)
class _Figure:
    """A plot and the href of its PNG file (from the index)."""

    plot: Plot
    href: str


@dataclass(frozen=True)
class _Part:
    """One experiment within one population: its notes, tables and plots."""

    experiment: str
    anchor: str
    notes: tuple[str, ...]
    tables: tuple[_Listed, ...]
    figures: tuple[_Figure, ...]


@dataclass(frozen=True)
class _Card:
    """An episode in the gallery: its page, end-of-episode top view (None: no picture) and
    ground truth (kind: a CSS hint, "ok", "bad" or "")."""

    page: str
    thumb: str | None
    task_id: str
    trial: int
    variant: str
    truth: str
    kind: str


@dataclass(frozen=True)
class _Section:
    """One population (name: model or reference) as the report shows it."""

    name: str
    heading: str
    banner: str
    overview: Table
    parts: tuple[_Part, ...]
    cards: tuple[_Card, ...]
    pages: tuple[Path, ...]


def split_populations(rows: Sequence[EpisodeRow]) -> tuple[list[EpisodeRow], list[EpisodeRow]]:
    """(model rows, scripted-reference rows): the two never share a table or a total."""
    return [r for r in rows if not r.scripted_reference], [r for r in rows if r.scripted_reference]


def _safe(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", text).strip("._")[:120] or "x"


def _load(row: EpisodeRow, base: Path) -> tuple[EpisodeRecord | None, str | None]:
    if row.record_path is None:
        return None, "No record was stored for this episode."
    path = base / row.record_path
    try:
        return load_record(path), None
    except FileNotFoundError:
        return None, f"The record file {row.record_path} is missing."
    except ValueError as exc:
        return None, f"The record file {row.record_path} could not be read: {exc}"


def _place_video(row: EpisodeRow, base: Path, media: Path, stem: str) -> str | None:
    """Hard-link (or copy) the episode's video into the report; its href from episodes/."""
    if row.video_path is None or not (base / row.video_path).is_file():
        return None
    source = base / row.video_path
    return f"../media/{_place(source, media / f'{stem}{source.suffix}')}"


def _place_stills(
    row: EpisodeRow, record: EpisodeRecord | None, base: Path, media: Path, stem: str
) -> dict[str, str]:
    """Hard-link (or copy) the episode's stills into the report: kind -> file name in
    media (the row's stills folder, else the record's, beside its file)."""
    if record is None or record.stills is None:
        return {}
    if row.stills_path is not None:
        folder = base / row.stills_path
    elif row.record_path is not None:
        folder = (base / row.record_path).parent / record.stills.folder
    else:
        return {}
    placed: dict[str, str] = {}
    for still in record.stills.files:
        source = folder / still.file
        if source.is_file():
            placed[still.kind] = _place(source, media / f"{stem}-{still.file}")
    return placed


def _place(source: Path, target: Path) -> str:
    """Hard-link (or copy) source to target; target's name."""
    target.parent.mkdir(parents=True, exist_ok=True)
    if not target.exists() or not source.samefile(target):
        target.unlink(missing_ok=True)
        try:
            os.link(source, target)
        except OSError:
            shutil.copyfile(source, target)
    return target.name


def _episode_pages(
    rows: Sequence[EpisodeRow], base: Path, out: Path, population: str
) -> tuple[list[Episode], list[Path], list[str | None]]:
    pages_dir = out / "episodes"
    pages_dir.mkdir(parents=True, exist_ok=True)
    episodes, paths, used = [], [], set()
    thumbs: list[str | None] = []
    for row in rows:
        stem = _safe(
            f"{population}-{row.experiment}-{row.variant}-{row.task_id}-t{row.trial}-s{row.seed}"
        )
        while stem in used:
            stem += "_"
        used.add(stem)
        record, missing = _load(row, base)
        video = _place_video(row, base, out / "media", stem)
        stills = _place_stills(row, record, base, out / "media", stem)
        pictures = episode_pictures(
            record,
            out / "media" / f"{stem}.mp4" if video else None,
            out / "media",
            stem,
            stills,
        )
        path = pages_dir / f"{stem}.html"
        path.write_text(
            episode_html(
                row,
                record,
                video_href=video,
                index_href="../index.html",
                missing=missing,
                pictures=pictures,
            )
        )
        episodes.append(Episode(row, f"episodes/{stem}.html"))
        thumbs.append(pictures.thumb)
        paths.append(path)
    return episodes, paths, thumbs


_TRUTH = {True: "success", False: "failure", None: "no check"}
_KIND = {True: "ok", False: "bad", None: ""}


def _cards(episodes: Sequence[Episode], thumbs: Sequence[str | None]) -> tuple[_Card, ...]:
    """The gallery: each episode's end-of-episode top view (or its verdict alone)."""
    return tuple(
        _Card(
            page=e.page,
            thumb=thumb,
            task_id=e.row.task_id,
            trial=e.row.trial,
            variant=group_label(e.row),
            truth=_TRUTH[e.row.success_ground_truth],
            kind=_KIND[e.row.success_ground_truth],
        )
        for e, thumb in zip(episodes, thumbs, strict=True)
    )


def _parts(
    episodes: Sequence[Episode], population: str, out: Path, meta: Mapping[str, Mapping[str, Any]]
) -> list[_Part]:
    """Per experiment: its tables (CSV files named for the index) and plots (PNG files)."""
    parts = []
    for experiment in dict.fromkeys(e.row.experiment for e in episodes):
        eps = [e for e in episodes if e.row.experiment == experiment]
        stem = _safe(f"{population}-{experiment}")
        by_attempt = attempts_table(eps, f"{stem}-attempts")
        tables = (
            success_table(eps, f"{stem}-success"),
            *((by_attempt,) if by_attempt is not None else ()),
            executable_table(eps, f"{stem}-executable"),
            verdict_matrix(eps, f"{stem}-verdicts"),
            confusion_table(eps, f"{stem}-confusion"),
            failure_table(eps, f"{stem}-failures"),
            tokens_table(eps, f"{stem}-tokens"),
        )
        # The reference ignores prompt and mode variants: only its per-task and failure plots.
        only, stamp = (
            (("per_task", "failures"), REFERENCE_LABEL)
            if population == "reference"
            else (None, None)
        )
        plots = draw_plots(eps, out / "plots", stem, only=only, stamp=stamp)
        parts.append(
            _Part(
                experiment,
                stem,
                tuple(_notes(meta.get(experiment, {}))),
                tuple(_Listed(t, f"tables/{t.name}.csv") for t in tables),
                tuple(_Figure(p, f"plots/{p.path.name}") for p in plots),
            )
        )
    return parts


def _modes(eps: Sequence[Episode], field: str) -> str:
    return ", ".join(sorted({str(getattr(e.row, field)) for e in eps}))


def _overview(episodes: Sequence[Episode]) -> Table:
    """Per experiment: its size and the modes it ran with (the provenance of its numbers:
    loop, success-detection table, perception, robot)."""
    rows = []
    for experiment in dict.fromkeys(e.row.experiment for e in episodes):
        eps = [e for e in episodes if e.row.experiment == experiment]
        rows.append(
            tuple(
                Cell(x)
                for x in (
                    experiment,
                    str(len(eps)),
                    str(len({e.row.task_id for e in eps})),
                    str(len(groups(eps))),
                    _modes(eps, "loop"),
                    _modes(eps, "track"),
                    _modes(eps, "perception"),
                    _modes(eps, "robot"),
                )
            )
        )
    columns = ("experiment", "episodes", "tasks", "variants", "loop", "track", "perception",
               "robot")  # fmt: skip
    return Table(
        "overview",
        "Experiments",
        columns,
        tuple(rows),
        "loop: paper = the authors' loop, trajgen = this project's; track: the success "
        "judge's table, paper = the authors' (every 20th frame), dense = this project's; "
        "perception: camera = detect_object over the simulated camera, ground-truth = the "
        "simulator's geometry. Success rates are in each experiment's tables, per variant.",
    )


_POPULATIONS = (
    ("model", "Language-model results", ""),
    ("reference", f"The {REFERENCE_LABEL}",
     "These rows come from per-task scripted replies, not from a language model: the "
     "scripted reference, and the controls (null, near-miss, labelled 'control:'), which are "
     "scripted to fail. They show that each task is solvable through the public API and "
     "that a failure is seen; they are never counted in a model's rows or totals. Their "
     "success verdict is the task's table-only scripted judge, which reads only the track "
     "table a model's judge receives, so their success-detection table measures the "
     "table, not a model."),
)  # fmt: skip


def _notes(meta: Mapping[str, Any]) -> list[str]:
    """What a reader must know about an experiment: its notes and its figures."""
    notes = [str(n) for n in meta.get("notes", [])]
    for f in meta.get("figures", []):
        notes.append(
            f"figure {f['name']}: {len(f['variants'])} variant(s) on {len(f['task_ids'])} "
            f"task(s); the paper: {f.get('paper') or '-'}"
        )
    return notes


def _section(
    kind: tuple[str, str, str],
    rows: Sequence[EpisodeRow],
    base_dir: Path,
    out: Path,
    meta: Mapping[str, Mapping[str, Any]],
) -> _Section:
    """The section of one population (kind: an entry of _POPULATIONS), its episode pages
    and plots written."""
    population, heading, banner = kind
    episodes, pages, thumbs = _episode_pages(rows, base_dir, out, population)
    parts = _parts(episodes, population, out, meta)
    overview = replace(_overview(episodes), name=f"{population}-overview")
    return _Section(
        population, heading, banner, overview, tuple(parts), _cards(episodes, thumbs), tuple(pages)
    )


def _markdown(title: str, sections: Sequence[_Section]) -> str:
    md = [f"# {title}\n"]
    for s in sections:
        md += [
            f"\n## {s.heading}\n",
            f"{s.banner}\n" if s.banner else "",
            table_markdown(s.overview),
        ]
        for part in s.parts:
            md.append(f"\n### Experiment {part.experiment}\n")
            md += [f"- {note}\n" for note in part.notes]
            md += [table_markdown(listed.table) for listed in part.tables]
            md += [f"\n![{f.plot.title}]({f.href})\n\n{f.plot.caption}\n" for f in part.figures]
    return "\n".join(md)


def _subtitle(rows: Sequence[EpisodeRow], model_rows: int, reference_rows: int) -> str:
    """How many episodes of each population, from which code, written when."""
    commits = sorted(
        {f"{r.git_commit or 'unknown'}{' (dirty)' if r.git_dirty else ''}" for r in rows}
    )
    return (
        f"{model_rows} model episodes, {reference_rows} scripted-reference episodes; "
        f"code: {', '.join(commits) or '-'}; written "
        f"{datetime.now(UTC).strftime('%Y-%m-%d %H:%M UTC')}"
    )


def build_report(
    rows: Sequence[EpisodeRow],
    base_dir: Path,
    out: Path,
    title: str,
    meta: Mapping[str, Mapping[str, Any]] | None = None,
) -> Report:
    """Write the report of rows to out; record and video paths are relative to base_dir.
    meta: per experiment, what the results database keeps beside its rows (notes, the
    figures of a combined experiment)."""
    out.mkdir(parents=True, exist_ok=True)
    (out / "tables").mkdir(exist_ok=True)
    model_rows, ref_rows = split_populations(rows)
    sections = [
        _section(kind, prows, base_dir, out, meta or {})
        for kind, prows in zip(_POPULATIONS, (model_rows, ref_rows), strict=True)
        if prows
    ]
    csvs = []
    for listed in (t for s in sections for part in s.parts for t in part.tables):
        csvs.append(out / listed.csv_href)
        csvs[-1].write_text(table_csv(listed.table))
    index = out / "index.html"
    index.write_text(
        render(
            "index.html.j2",
            title=title,
            sections=sections,
            subtitle=_subtitle(rows, len(model_rows), len(ref_rows)),
        )
    )
    markdown = out / "report.md"
    markdown.write_text(_markdown(title, sections))
    write_leaderboard_html(boards([Sourced(title, r) for r in rows]), out / "leaderboard.html")
    plots = tuple(f.plot.path for s in sections for part in s.parts for f in part.figures)
    pages = tuple(page for s in sections for page in s.pages)
    return Report(out, index, markdown, tuple(csvs), plots, pages, len(model_rows), len(ref_rows))


def write_report(db: Path, out: Path | None = None) -> Report:
    """The report of the results database db, in out (default: <db's directory>/report)."""
    rows = load_rows(db)
    return build_report(rows, db.parent, out or db.parent / "report", db.name, load_meta(db))
