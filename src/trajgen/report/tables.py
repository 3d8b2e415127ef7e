"""The report's tables as plain data: success, executable output, verdicts, failures, tokens.

Every builder takes the episodes of one population (model rows or reference rows, never
both) and returns a Table whose cells may link to episode pages.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

from trajgen.bench.rows import (
    FAILURE_CATEGORIES,
    EpisodeRow,
    allowed_attempts,
    not_run,
    success_within,
)
from trajgen.report.labels import readable_variant
from trajgen.report.stats import rate

__all__ = [
    "Cell",
    "Episode",
    "Link",
    "Table",
    "attempts_table",
    "confusion_counts",
    "confusion_table",
    "executable_table",
    "failure_table",
    "group_label",
    "groups",
    "judges",
    "success_table",
    "tokens_table",
    "verdict_matrix",
]


@dataclass(frozen=True)
class Episode:
    """A row and the report page that shows it (page: relative to the report directory)."""

    row: EpisodeRow
    page: str


@dataclass(frozen=True)
class Link:
    text: str
    href: str
    title: str = ""


@dataclass(frozen=True)
class Cell:
    """text, then links (one per episode behind the number); kind: a CSS hint ("ok", "bad")."""

    text: str
    links: tuple[Link, ...] = ()
    kind: str = ""


@dataclass(frozen=True)
class Table:
    """name: file stem; columns: header texts; rows: one Cell per column."""

    name: str
    title: str
    columns: tuple[str, ...]
    rows: tuple[tuple[Cell, ...], ...]
    note: str = ""


def group_label(row: EpisodeRow) -> str:
    """The row's variant as people read it (see readable_variant)."""
    return readable_variant(row.variant)


def groups(episodes: Sequence[Episode]) -> list[str]:
    """The variants present, in first-seen order."""
    return list(dict.fromkeys(group_label(e.row) for e in episodes))


def _mark(e: Episode) -> Link:
    r = e.row
    if not_run(r):
        sign, word = "!", f"not run ({r.error_class or r.end_reason} before the model answered)"
    elif r.success_ground_truth is None:
        sign, word = "!", f"crashed ({r.error_class or r.end_reason})"
    elif r.success_ground_truth:
        sign, word = "\u2713", "success"
    else:
        sign, word = "\u2717", f"failure ({r.failure_category or 'no category'})"
    return Link(f"{r.trial}{sign}", e.page, f"trial {r.trial}, seed {r.seed}: {word}")


def _rate_cell(
    eps: Sequence[Episode],
    ok: Callable[[EpisodeRow], bool],
    mark: Callable[[Episode], Link] = _mark,
) -> Cell:
    r = rate(sum(ok(e.row) for e in eps), len(eps))
    kind = "" if r.value is None else "ok" if r.value >= 0.8 else "bad" if r.value < 0.4 else "mid"
    return Cell(r.text(), tuple(mark(e) for e in eps), kind)


def _succeeded(row: EpisodeRow) -> bool:
    return row.success_ground_truth is True


def success_table(episodes: Sequence[Episode], name: str = "success") -> Table:
    """Success rate (ground truth) per task and variant, 95% Wilson interval; last row: all.
    Episodes that never reached the model (bench.rows.not_run) count in no rate: a last
    row gives how many there were, each linked, when there are any."""
    cols = groups(episodes)
    tasks = list(dict.fromkeys(e.row.task_id for e in episodes))
    ran = [e for e in episodes if not not_run(e.row)]
    rows = []
    for task in [*tasks, None]:
        cells = [Cell(task or "all tasks")]
        for g in cols:
            eps = [e for e in ran if group_label(e.row) == g and task in (None, e.row.task_id)]
            cells.append(
                _rate_cell(eps, _succeeded) if task else Cell(_rate_cell(eps, _succeeded).text)
            )
        rows.append(tuple(cells))
    if len(ran) < len(episodes):
        skipped = [[e for e in episodes if not_run(e.row) and group_label(e.row) == g]
                   for g in cols]  # fmt: skip
        rows.append(
            (Cell("not run"), *(Cell(str(len(x)), tuple(_mark(e) for e in x)) for x in skipped))
        )
    return Table(
        name,
        "Success rate per task (ground truth)",
        ("task", *cols),
        tuple(rows),
        "k/n successes, [95% Wilson interval] in %; each trial links to its episode "
        "(\u2713 success, \u2717 failure, ! crashed or not run). Not run: episodes that "
        "ended before the model answered once (its backend unreachable, or a crash first), "
        "in no rate.",
    )


def _succeeded_within(k: int) -> Callable[[EpisodeRow], bool]:
    def ok(row: EpisodeRow) -> bool:
        return success_within(row, k) is True

    return ok


def _mark_within(k: int) -> Callable[[Episode], Link]:
    """An episode's link marked with its result had it been allowed k attempts."""

    def mark(e: Episode) -> Link:
        r = e.row
        won = success_within(r, k) is True
        sign, word = ("\u2713", "success") if won else ("\u2717", "failure")
        title = f"trial {r.trial}, seed {r.seed}: {word} within {k} attempt(s)"
        return Link(f"{r.trial}{sign}", e.page, title)

    return mark


def attempts_table(episodes: Sequence[Episode], name: str = "attempts") -> Table | None:
    """Per variant allowing more than one attempt: success had it been allowed 1, 2, ...
    attempts (the ground truth of attempt min(k, used)), first try first; None when no
    variant re-plans. Episodes that never reached the model, or whose attempt k has no
    ground truth (older rows keep only the last), are left out of that column."""
    keyed = [(g, [e for e in episodes if group_label(e.row) == g]) for g in groups(episodes)]
    keyed = [(g, eps) for g, eps in keyed if max(allowed_attempts(e.row) for e in eps) > 1]
    if not keyed:
        return None
    most = max(allowed_attempts(e.row) for _, eps in keyed for e in eps)
    rows = []
    for g, eps in keyed:
        cells = [Cell(g)]
        for k in range(1, most + 1):
            known = [e for e in eps if not not_run(e.row) and success_within(e.row, k) is not None]
            cells.append(_rate_cell(known, _succeeded_within(k), _mark_within(k)))
        rows.append(tuple(cells))
    return Table(
        name,
        "Success within k attempts (k = 1: first try)",
        ("variant", *(f"within {k}" if k > 1 else "first try" for k in range(1, most + 1))),
        tuple(rows),
        "The ground truth of attempt k, or of the last attempt when the episode ended earlier: "
        "what the variant would score allowed only k attempts. The paper's figures other than "
        "re-planning are first-try results.",
    )


def executable_table(episodes: Sequence[Episode], name: str = "executable") -> Table:
    """Share of episodes whose output was executable (no attempt ended non-executable)."""
    rows = []
    for g in groups(episodes):
        eps = [e for e in episodes if group_label(e.row) == g]
        crashed = sum(e.row.error_class is not None for e in eps)
        rows.append((Cell(g), _rate_cell(eps, lambda r: r.executable), Cell(str(crashed))))
    return Table(
        name,
        "Executable output",
        ("variant", "executable output", "crashed episodes"),
        tuple(rows),
        "Executable: no attempt ended with code that still failed after the "
        "allowed corrections. Crashed: the harness raised (error class in the episode page).",
    )


_TRUTH = ("success", "failure", "no ground truth")
_VERDICT = ("completed", "failed", "no verdict")


def _truth(row: EpisodeRow) -> str:
    gt = row.success_ground_truth
    return _TRUTH[2] if gt is None else _TRUTH[0] if gt else _TRUTH[1]


def _verdict(row: EpisodeRow) -> str:
    m = row.success_model
    return _VERDICT[2] if m is None else _VERDICT[0] if m else _VERDICT[1]


def confusion_counts(rows: Sequence[EpisodeRow]) -> dict[tuple[str, str], int]:
    """(ground truth, model verdict) -> count, over every combination (zeros included).

    ground truth: success, failure, no ground truth; verdict: completed, failed, no verdict.
    """
    counts = {(t, v): 0 for t in _TRUTH for v in _VERDICT}
    for row in rows:
        counts[_truth(row), _verdict(row)] += 1
    return counts


def judges(episodes: Sequence[Episode]) -> list[str]:
    """The judge modes present (tracks, frames, both), in first-seen order."""
    return list(dict.fromkeys(e.row.judge for e in episodes))


def verdict_matrix(episodes: Sequence[Episode], name: str = "verdicts") -> Table:
    """The model's verdict (columns) against the ground truth (rows), one block of rows
    per judge mode (what the judge saw: the track table, frames or both)."""
    modes = judges(episodes)
    rows = []
    for mode in modes:
        of_mode = [e for e in episodes if e.row.judge == mode]
        counts = confusion_counts([e.row for e in of_mode])
        for t in _TRUTH:
            label = f"ground truth: {t}" if len(modes) == 1 else f"judge {mode}, truth: {t}"
            cells = [Cell(label)]
            for v in _VERDICT:
                eps = [e for e in of_mode if _truth(e.row) == t and _verdict(e.row) == v]
                agree = (t, v) in {("success", "completed"), ("failure", "failed")}
                kind = "ok" if agree and eps else "bad" if eps and t != _TRUTH[2] else ""
                cells.append(Cell(str(counts[t, v]), tuple(_mark(e) for e in eps), kind))
            rows.append(tuple(cells))
    return Table(
        name,
        "Success detection: the model's verdict vs the ground truth",
        ("", *(f"model: {v}" for v in _VERDICT)),
        tuple(rows),
        "The model judges from what its judge mode shows (tracks: the tracked object boxes, "
        "the paper's; frames: time-stamped camera images; both); the ground truth is the "
        "task's check over the simulator's trace.",
    )


def confusion_table(episodes: Sequence[Episode], name: str = "confusion") -> Table:
    """Per variant: its judge mode, the four verdict outcomes, no verdict, the agreement
    rate; then one row per judge mode over all its variants."""
    keyed = [(g, [e for e in episodes if group_label(e.row) == g]) for g in groups(episodes)]
    modes = judges(episodes)
    if len(modes) > 1:
        keyed += [(f"all with judge {m}", [e for e in episodes if e.row.judge == m]) for m in modes]
    rows = []
    for label, eps in keyed:
        c = confusion_counts([e.row for e in eps])
        judged = [e for e in eps if _truth(e.row) != _TRUTH[2] and _verdict(e.row) != _VERDICT[2]]
        agree = _rate_cell(judged, lambda r: r.success_model == r.success_ground_truth)
        no_verdict = sum(c[t, _VERDICT[2]] for t in _TRUTH)
        mode = ", ".join(dict.fromkeys(e.row.judge for e in eps))
        rows.append(
            (
                Cell(label),
                Cell(mode),
                Cell(str(c["success", "completed"])),
                Cell(str(c["failure", "completed"])),
                Cell(str(c["success", "failed"])),
                Cell(str(c["failure", "failed"])),
                Cell(str(no_verdict)),
                Cell(agree.text, agree.links),
            )
        )
    return Table(
        name,
        "Success detection per variant and judge mode",
        (
            "variant",
            "judge",
            "true success",
            "false success",
            "false failure",
            "true failure",
            "no verdict",
            "agreement",
        ),
        tuple(rows),
        "true/false success: the model said completed and the ground truth agreed/disagreed; "
        "agreement (with the ground truth) is over episodes with both verdicts. With several "
        "judge modes, the last rows pool each mode's variants.",
    )


def failure_table(episodes: Sequence[Episode], name: str = "failures") -> Table:
    """Failure categories of failed episodes per variant: count and share of the failures."""
    cols = groups(episodes)
    failed = [e for e in episodes if not _succeeded(e.row)]
    present = {e.row.failure_category for e in failed}
    cats: list[str | None] = [c for c in FAILURE_CATEGORIES if c in present]
    cats += sorted(c for c in present if c is not None and c not in FAILURE_CATEGORIES)
    if None in present:
        cats.append(None)
    rows = []
    for cat in cats:
        cells = [Cell(cat or "not categorised")]
        for g in cols:
            of_g = [e for e in failed if group_label(e.row) == g]
            eps = [e for e in of_g if e.row.failure_category == cat]
            share = f" ({100 * len(eps) / len(of_g):.0f}%)" if eps else ""
            cells.append(Cell(f"{len(eps)}{share}", tuple(_mark(e) for e in eps)))
        rows.append(tuple(cells))
    totals = [Cell("failed episodes")]
    totals += [Cell(str(sum(group_label(e.row) == g for e in failed))) for g in cols]
    rows.append(tuple(totals))
    return Table(
        name,
        "Failure categories (rule-based)",
        ("category", *cols),
        tuple(rows),
        "Share of each variant's failed episodes. Categories are assigned here by rules over "
        "the record (trajgen.bench.failures); the paper's were assigned by people watching "
        "the robot, so these shares are not comparable with the paper's 48.3% gripper pose "
        "and 25.9% task planning.",
    )


def tokens_table(episodes: Sequence[Episode], name: str = "tokens") -> Table:
    """Tokens (prompt, cached, completion) and cost per variant, totals and per episode."""
    rows = []
    for g in groups(episodes):
        rs = [e.row for e in episodes if group_label(e.row) == g]
        n = len(rs)
        prompt = sum(r.prompt_tokens for r in rs)
        cached = sum(r.cached_tokens for r in rs)
        completion = sum(r.completion_tokens for r in rs)
        priced = [r.cost_usd for r in rs if r.cost_usd is not None]
        cost = f"${sum(priced):.4f}" + ("" if len(priced) == n else f" ({len(priced)}/{n} priced)")
        rows.append(
            tuple(
                Cell(x)
                for x in (
                    g,
                    str(n),
                    f"{prompt:,}",
                    f"{cached:,}",
                    f"{completion:,}",
                    f"{(prompt + completion) / n:,.0f}",
                    cost if priced else "no price known",
                    f"{sum(r.wall_s for r in rs) / n:.1f}",
                )
            )
        )
    return Table(
        name,
        "Tokens and cost",
        (
            "variant",
            "episodes",
            "prompt tokens",
            "cached tokens",
            "completion tokens",
            "tokens per episode",
            "cost (USD)",
            "wall s per episode",
        ),
        tuple(rows),
        "Cached tokens are the part of the prompt tokens a provider served from its cache.",
    )
