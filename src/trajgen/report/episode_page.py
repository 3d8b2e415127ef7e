"""One HTML page per episode: both verdicts, the video, and every attempt's conversation,
code, outputs, errors, detections and object tracks. Model text is escaped everywhere."""

from __future__ import annotations

import json
from collections.abc import Iterable
from typing import Any

from markupsafe import Markup

from trajgen.agent.record import AttemptRecord, BlockRecord, EpisodeRecord, TurnRecord
from trajgen.bench.rows import EpisodeRow
from trajgen.report.labels import readable_variant
from trajgen.report.pictures import EpisodePictures
from trajgen.report.style import head, script

__all__ = ["REFERENCE_LABEL", "episode_html"]

REFERENCE_LABEL = "scripted reference policy (not a language model)"

_EMPTY = Markup("")


def _join(parts: Iterable[Markup]) -> Markup:
    return Markup("").join(parts)


def _pre(text: str, cls: str = "") -> Markup:
    return Markup('<pre class="{}">{}</pre>').format(cls, text)


def _kv(items: Iterable[tuple[str, object]]) -> Markup:
    return Markup('<dl class="kv">{}</dl>').format(
        _join(Markup("<dt>{}</dt><dd>{}</dd>").format(k, "-" if v is None else v) for k, v in items)
    )


def _yes_no(value: bool | None, yes: str, no: str, none: str) -> tuple[str, str]:
    if value is None:
        return none, ""
    return (yes, "ok") if value else (no, "bad")


def _verdicts(row: EpisodeRow, record: EpisodeRecord | None) -> Markup:
    gt_text, gt_cls = _yes_no(row.success_ground_truth, "success", "failure", "no ground truth")
    m_text, m_cls = _yes_no(row.success_model, "completed", "failed", "no verdict")
    last = record.attempts[-1] if record and record.attempts else None
    reason = last.ground_truth.reason if last and last.ground_truth else ""
    measured = (
        ", ".join(f"{k} = {v:.4g}" for k, v in last.ground_truth.measured.items())
        if last and last.ground_truth else ""
    )  # fmt: skip
    judged = last.judgement.verdict if last and last.judgement else None
    return Markup(
        '<div class="verdicts"><div class="verdict {}"><div class="role">ground truth (the task\'s '
        'check, never shown to the model)</div><b>{}</b><div>{}</div><div class="note">{}</div>'
        '</div><div class="verdict {}"><div class="role">the model\'s verdict (from the tracked '
        "objects)</div><b>{}</b><div>{}</div></div></div>"
    ).format(gt_cls, gt_text, reason, measured, m_cls, m_text,
             f"last judgement: {judged}" if judged else "")  # fmt: skip


def _arguments(args: list[Any], kwargs: dict[str, Any]) -> str:
    text = ", ".join(
        [json.dumps(a) for a in args] + [f"{k}={json.dumps(v)}" for k, v in kwargs.items()]
    )
    return text if len(text) <= 300 else text[:300] + "…"


def _block(b: BlockRecord, i: int) -> Markup:
    calls = _join(
        Markup("<li><code>{}({})</code>{}</li>").format(
            c.name,
            _arguments(c.args, c.kwargs),
            Markup(' <span class="note">error: {}</span>').format(c.error) if c.error else "",
        )
        for c in b.calls
    )  # fmt: skip
    return Markup(
        '<div class="block"><div class="role">executed {} block {} ({:.2f} s{})</div>{}'
        "{}{}{}</div>"
    ).format(
        b.kind, i + 1, b.duration_s, ", worker restarted" if b.worker_restarted else "",
        _pre(b.code),
        Markup("<div class=\"role\">output</div>{}").format(_pre(b.output)) if b.output else "",
        Markup("<div class=\"role\">error</div>{}").format(_pre(b.error, "err")) if b.error else "",
        Markup('<div class="role">calls</div><ul>{}</ul>').format(calls) if b.calls else "",
    )  # fmt: skip


def _turn(t: TurnRecord) -> Markup:
    blocks = _join(_block(b, i) for i, b in enumerate(t.blocks))
    feedback = (
        Markup('<div class="msg user"><div class="role">user (feedback)</div>{}</div>').format(
            _pre(t.feedback)
        )
        if t.feedback is not None
        else _EMPTY
    )
    return Markup(
        '<div class="msg assistant"><div class="role">assistant, turn {} ({} prompt / {} cached / '
        "{} completion tokens, {:.2f} s{})</div>{}{}</div>{}"
    ).format(t.index + 1, t.tokens.prompt, t.tokens.cached, t.tokens.completion, t.llm_latency_s,
             ", from cache" if t.from_cache else "", _pre(t.reply), blocks, feedback)  # fmt: skip


def _attempt(a: AttemptRecord) -> Markup:
    opening = _join(
        Markup("<details><summary>{} message ({} characters)</summary>{}</details>").format(
            m.role, len(m.content), _pre(m.content)
        )
        if m.role == "system"
        else Markup('<div class="msg {}"><div class="role">{}</div>{}</div>').format(
            m.role, m.role, _pre(m.content)
        )
        for m in a.messages[:2]
    )
    turns = _join(_turn(t) for t in a.turns)
    j = a.judgement
    judgement = (
        Markup(
            "<h4>Success detection</h4><details><summary>the prompt the model judged from"
            '</summary>{}</details><div class="msg assistant"><div class="role">verdict: {}'
            "</div>{}</div>"
        ).format(_pre(j.prompt), j.verdict, _pre(j.reply))
        if j
        else Markup("<p>The model gave no verdict in this attempt.</p>")
    )
    tracks = _pre(a.tracks) if a.tracks else Markup("<p>No object tracks.</p>")
    summary = (
        Markup("<h4>Summary for the re-plan</h4>{}").format(_pre(a.summary)) if a.summary else ""
    )
    gt = a.ground_truth
    return Markup(
        '<section><h3 id="attempt-{}">Attempt {} <span class="note">({}, {:.1f} s simulated)</span>'
        "</h3>{}{}<h4>Detections</h4><p>Objects asked for: {}</p><h4>Object tracks</h4>{}{}"
        "<p>Ground truth of this attempt: {}</p>{}</section>"
    ).format(
        a.index + 1, a.index + 1, a.end_reason, a.sim_time_s, opening, turns,
        ", ".join(a.detected) or "none", tracks, judgement,
        "-" if gt is None else f"{'success' if gt.success else 'failure'}: {gt.reason}", summary,
    )  # fmt: skip


def _figure(name: str | None, caption: str) -> Markup:
    if name is None:
        return Markup("")
    return Markup('<figure><img src="../media/{}" alt="{}"><figcaption>{}</figcaption>'
                  "</figure>").format(name, caption, caption)  # fmt: skip


def _pictures(p: EpisodePictures | None) -> Markup:
    """The episode's pictures: top view at start and end, frame strip, plan, tracks."""
    if p is None:
        return Markup("")
    scene = _join([
        _figure(p.start, "top view at the start, with the boxes detect_object printed"),
        _figure(p.end, "top view at the end: planned (blue to yellow) and executed (magenta) "
                "path, gripper"),
    ])  # fmt: skip
    strip = _join(
        Markup('<img src="../media/{}" alt="frame {}">').format(name, i + 1)
        for i, name in enumerate(p.strip)
    )
    plots = _join([
        _figure(p.plan, "planned poses of the last attempt: from above over the detected "
                "boxes, and height over the poses"),
        _figure(p.tracks, "tracked objects over time (last attempt)"),
    ])  # fmt: skip
    if not (scene or strip or plots):
        return Markup("")
    return Markup(
        '<h2>Pictures</h2><div class="plots">{}</div>{}<div class="plots">{}</div>'
    ).format(
        scene,
        Markup('<div class="strip">{}</div>').format(strip) if strip else "",
        plots,
    )


def episode_html(
    row: EpisodeRow,
    record: EpisodeRecord | None,
    *,
    video_href: str | None,
    index_href: str,
    missing: str | None = None,
    pictures: EpisodePictures | None = None,
) -> str:
    """The page of one episode; record None shows the row only, with missing as the reason."""
    title = f"{row.task_id} trial {row.trial} - {readable_variant(row.variant)}"
    ref = (
        Markup('<div class="banner">This episode was run by the {}; its verdict is scripted. '
               "Its rows are reported apart from every model's.</div>").format(REFERENCE_LABEL)
        if row.scripted_reference else ""
    )  # fmt: skip
    facts = _kv([
        ("instruction", record.instruction if record else None),
        ("task from", record.task_source if record else None),
        ("experiment", row.experiment), ("variant", readable_variant(row.variant)),
        ("variant id", row.variant),
        ("model", REFERENCE_LABEL if row.scripted_reference else row.llm),
        ("method / prompt", f"{row.method} / {row.prompt_variant}"),
        ("re-planning", "on" if row.replanning else "off"),
        ("trial / seed", f"{row.trial} / {row.seed}"),
        ("perception", row.perception),
        ("loop / track / between attempts",
         f"{row.loop} / {row.track} / {row.between_attempts}"),
        ("robot", row.robot),
        ("ground truth per attempt", " ".join(row.attempt_truths) or None),
        ("end reason", row.end_reason),
        ("failure category", None if row.failure_category is None
         else f"{row.failure_category} (rule-based)"),
        ("executable output", "yes" if row.executable else "no"),
        ("attempts / turns", f"{row.attempts} / {row.turns}"),
        ("tokens (prompt / cached / completion)",
         f"{row.prompt_tokens:,} / {row.cached_tokens:,} / {row.completion_tokens:,}"),
        ("cost (USD)", None if row.cost_usd is None else f"{row.cost_usd:.4f}"),
        ("wall time", f"{row.wall_s:.1f} s"), ("error class", row.error_class),
        ("code", (row.git_commit or "unknown") + (" (uncommitted)" if row.git_dirty else "")),
    ])  # fmt: skip
    video = (
        Markup('<h2>Video</h2><video controls muted preload="auto" src="{}"></video>'
               '<p class="note"><a href="{}">open the video file</a></p>').format(
            video_href, video_href)
        if video_href else Markup("<p class=\"note\">No video was recorded for this episode.</p>")
    )  # fmt: skip
    if record is None:
        body = Markup("<h2>Conversation</h2><p>{}</p>").format(missing or "No record stored.")
    else:
        nav = _join(
            Markup('<a href="#attempt-{}">attempt {}</a>').format(a.index + 1, a.index + 1)
            for a in record.attempts
        )
        body = Markup("<h2>Conversation</h2><nav>{}</nav>{}").format(
            nav, _join(_attempt(a) for a in record.attempts)
        )
    page = Markup(
        '<!doctype html><html lang="en">{}<body><header><h1>{}</h1><p><a href="{}">\u2190 '
        "report</a></p></header><main>{}<h2>Verdicts</h2>{}{}<h2>Episode</h2>{}{}</main>{}"
        "</body></html>"
    ).format(head(title), title, index_href, ref, _verdicts(row, record),
             _pictures(pictures) + video, facts, body, script())  # fmt: skip
    return str(page)
