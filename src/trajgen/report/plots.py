"""Figures in the manner of the paper's: success bars with 95% Wilson intervals, one per study.

Each study is drawn only when the episodes hold the rows it compares (e.g. the output-mode
plot needs both the main prompt and the numbers-output variant). Agg backend, PNG files.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from trajgen.bench.rows import EpisodeRow, not_run
from trajgen.prompts import ABLATIONS, GRIPPER_BINARY, MAIN, OUTPUT_NUMBERS
from trajgen.report.stats import Rate, rate
from trajgen.report.tables import Episode, group_label

__all__ = ["PLOTS", "Plot", "draw_plots"]

_COLOURS = ("#3b6ea8", "#e08a2c", "#4f9a56", "#c44e52", "#8172b3", "#937860", "#da8bc3",
            "#8c8c8c", "#ccb974", "#64b5cd")  # fmt: skip


@dataclass(frozen=True)
class Plot:
    """name: file stem; path: the PNG written; caption: what it shows."""

    name: str
    title: str
    path: Path
    caption: str


def _ok(r: EpisodeRow) -> bool:
    return r.success_ground_truth is True


def _rate(rows: Sequence[EpisodeRow], ok: Callable[[EpisodeRow], bool] = _ok) -> Rate:
    return rate(sum(ok(r) for r in rows), len(rows))


def _bars(ax: Axes, categories: Sequence[str], series: dict[str, list[Rate]]) -> None:
    """Grouped bars: one group per category, one bar per series, Wilson intervals as whiskers."""
    n = max(1, len(series))
    width = 0.8 / n
    for i, (label, rates) in enumerate(series.items()):
        xs = [c + (i - (n - 1) / 2) * width for c in range(len(categories))]
        values = [100 * (r.value or 0.0) for r in rates]
        err = [  # no whisker where there is no episode
            [100 * ((r.value or 0.0) - r.low) if r.n else 0.0 for r in rates],
            [100 * (r.high - (r.value or 0.0)) if r.n else 0.0 for r in rates],
        ]
        for x, r in zip(xs, rates, strict=True):
            if r.n == 0:
                ax.text(x, 1, "n/a", ha="center", va="bottom", fontsize=7, color="#666")
        ax.bar(
            xs,
            values,
            width * 0.92,
            label=label,
            color=_COLOURS[i % len(_COLOURS)],
            yerr=err,
            capsize=2,
            error_kw={"elinewidth": 0.8, "ecolor": "#333"},
        )
    ax.set_xticks(range(len(categories)))
    rotate = max((len(c) for c in categories), default=0) * len(categories) > 60
    ax.set_xticklabels(
        categories, rotation=35 if rotate else 0, ha="right" if rotate else "center", fontsize=8
    )
    ax.set_ylim(0, 122 if len(series) > 1 else 105)
    ax.set_yticks(range(0, 101, 20))
    ax.set_ylabel("success rate (%)")
    ax.grid(axis="y", alpha=0.3)
    ax.set_axisbelow(True)
    for side in ("top", "right"):
        ax.spines[side].set_visible(False)
    if len(series) > 1:
        # below the axes, one label per line when labels are long (readable variant names)
        long = max(len(k) for k in series) > 24
        ax.legend(
            fontsize=8,
            frameon=False,
            ncol=1 if long else min(4, len(series)),
            loc="upper center",
            bbox_to_anchor=(0.5, -0.12),
        )


def _figure(width: float = 8.0, height: float = 3.6, ncols: int = 1) -> tuple[Figure, list[Axes]]:
    fig, axes = plt.subplots(1, ncols, figsize=(width, height), squeeze=False)
    return fig, list(axes[0])


def _by(
    rows: Sequence[EpisodeRow], key: Callable[[EpisodeRow], str]
) -> dict[str, list[EpisodeRow]]:
    out: dict[str, list[EpisodeRow]] = {}
    for r in rows:
        out.setdefault(key(r), []).append(r)
    return out


def _per_task(rows: Sequence[EpisodeRow], key: Callable[[EpisodeRow], str],
              ax: Axes) -> None:  # fmt: skip
    tasks = list(dict.fromkeys(r.task_id for r in rows))
    series = {
        label: [_rate([r for r in rs if r.task_id == t]) for t in tasks]
        for label, rs in _by(rows, key).items()
    }
    _bars(ax, tasks, series)


def plot_per_task(rows: Sequence[EpisodeRow]) -> Figure | None:
    if not rows:
        return None
    tasks = {r.task_id for r in rows}
    fig, (ax,) = _figure(
        max(6.0, 0.55 * len(tasks) * max(1, len({group_label(r) for r in rows})) ** 0.5 + 2), 3.8
    )
    _per_task(rows, group_label, ax)
    ax.set_title("Success per task and variant", fontsize=10)
    return fig


def _two_modes(rows: Sequence[EpisodeRow], a: str, b: str, what: str) -> Figure | None:
    chosen = [r for r in rows if r.prompt_variant in (a, b)]
    if {r.prompt_variant for r in chosen} != {a, b}:
        return None
    fig, (left, right) = _figure(10.0, 3.8, 2)
    _per_task(chosen, lambda r: r.prompt_variant, left)
    left.set_title(f"{what}: success per task", fontsize=10)
    by = _by(chosen, lambda r: r.prompt_variant)
    labels = list(by)
    _bars(
        right,
        ["success", "executable output"],
        {m: [_rate(by[m]), _rate(by[m], lambda r: r.executable)] for m in labels},
    )
    right.set_ylabel("rate (%)")
    right.set_title(f"{what}: over all tasks", fontsize=10)
    fig.tight_layout()
    return fig


def plot_output_modes(rows: Sequence[EpisodeRow]) -> Figure | None:
    return _two_modes(rows, MAIN.name, OUTPUT_NUMBERS.name, "Output mode (code vs numbers)")


def plot_gripper_modes(rows: Sequence[EpisodeRow]) -> Figure | None:
    return _two_modes(rows, MAIN.name, GRIPPER_BINARY.name, "Gripper mode (functions vs binary)")


def plot_ablation(rows: Sequence[EpisodeRow]) -> Figure | None:
    present = [v for v in ABLATIONS.values() if any(r.prompt_variant == v.name for r in rows)]
    if not present:
        return None
    cats, rates = [], []
    main = [r for r in rows if r.prompt_variant == MAIN.name]
    if main:
        cats.append("full")
        rates.append(_rate(main))
    for v in present:
        cats.append(str(v.paper_column))
        rates.append(_rate([r for r in rows if r.prompt_variant == v.name]))
    fig, (ax,) = _figure(8.0, 3.6)
    _bars(ax, cats, {"success": rates})
    ax.set_xlabel("prompt-ablation column (one part of the prompt removed)")
    ax.set_title("Prompt ablation: success over the ablation tasks", fontsize=10)
    return fig


def plot_llms(rows: Sequence[EpisodeRow]) -> Figure | None:
    by = _by(rows, lambda r: r.llm)
    if len(by) < 2:
        return None
    fig, (ax,) = _figure(max(6.0, 1.3 * len(by) + 2), 3.6)
    labels = list(by)
    _bars(
        ax,
        labels,
        {
            "success": [_rate(by[m]) for m in labels],
            "executable output": [_rate(by[m], lambda r: r.executable) for m in labels],
        },
    )
    ax.set_ylabel("rate (%)")
    ax.set_title("LLM comparison", fontsize=10)
    return fig


def plot_replanning(rows: Sequence[EpisodeRow]) -> Figure | None:
    if {r.replanning for r in rows} != {True, False}:
        return None
    fig, (ax,) = _figure(max(6.0, 0.6 * len({r.task_id for r in rows}) + 2), 3.8)
    _per_task(rows, lambda r: "re-planning on" if r.replanning else "re-planning off", ax)
    ax.set_title("Failure detection and re-planning: success per task", fontsize=10)
    return fig


def plot_methods(rows: Sequence[EpisodeRow]) -> Figure | None:
    if len({r.method for r in rows}) < 2:
        return None
    by = _by(rows, lambda r: r.variant if r.variant != r.method else r.method)
    fig, (ax,) = _figure(max(6.0, 1.3 * len(by) + 2), 3.6)
    labels = list(by)
    _bars(ax, labels, {"success": [_rate(by[m]) for m in labels]})
    ax.set_title(
        "Code-as-Policies-style baseline vs zero-shot: success over all tasks", fontsize=10
    )
    return fig


def plot_failures(rows: Sequence[EpisodeRow]) -> Figure | None:
    failed = [r for r in rows if not _ok(r) and not not_run(r)]
    if not failed:
        return None
    by = _by(failed, lambda r: r.failure_category or "not categorised")
    labels = sorted(by, key=lambda k: -len(by[k]))
    fig, (pie, bar) = _figure(10.0, 3.6, 2)
    sizes = [len(by[k]) for k in labels]
    colours = [_COLOURS[i % len(_COLOURS)] for i in range(len(labels))]
    wedge = {"linewidth": 1, "edgecolor": "white"}
    pie.pie(
        sizes,
        labels=labels,
        colors=colours,
        autopct="%1.0f%%",
        startangle=90,
        textprops={"fontsize": 8},
        wedgeprops=wedge,
    )
    pie.set_title(f"Failure modes, rule-based ({len(failed)} failed episodes)", fontsize=10)
    bar.barh(labels[::-1], sizes[::-1], color=colours[::-1])
    bar.set_xlabel("failed episodes")
    for side in ("top", "right"):
        bar.spines[side].set_visible(False)
    bar.tick_params(labelsize=8)
    fig.tight_layout()
    return fig


PLOTS: dict[str, tuple[str, str, Callable[[Sequence[EpisodeRow]], Figure | None]]] = {
    "per_task": ("Success per task", "ground-truth success per task and variant", plot_per_task),
    "ablation": ("Prompt ablation", "success with one part of the prompt removed per column "
                 "(columns as in the paper's figure)", plot_ablation),
    "output_modes": ("Output mode", "code that generates poses vs poses as numbers",
                     plot_output_modes),
    "gripper_modes": ("Gripper mode", "open/close functions vs a binary pose value",
                      plot_gripper_modes),
    "llms": ("LLM comparison", "success and executable-output rate per model", plot_llms),
    "replanning": ("Re-planning", "success with failure detection and re-planning on vs off",
                   plot_replanning),
    "methods": ("Baseline vs zero-shot", "Code-as-Policies-style prompt vs the zero-shot prompt",
                plot_methods),
    "failures": ("Failure modes", "failure category of every failed episode, assigned by "
                 "trajgen's rules (the paper's were assigned by people: not comparable with its "
                 "shares)", plot_failures),
}  # fmt: skip
"""name -> (title, caption, draw); draw returns None when the rows do not hold the study."""


def draw_plots(
    episodes: Sequence[Episode],
    out_dir: Path,
    stem: str,
    *,
    only: Sequence[str] | None = None,
    stamp: str | None = None,
) -> list[Plot]:
    """Every study the episodes hold (or those named in only), as out_dir/<stem>-<name>.png.

    stamp: a line written across the bottom of every figure (e.g. who produced the rows).
    """
    rows = [e.row for e in episodes]
    out_dir.mkdir(parents=True, exist_ok=True)
    plots = []
    for name, (title, caption, draw) in PLOTS.items():
        fig = draw(rows) if only is None or name in only else None
        if fig is None:
            continue
        path = out_dir / f"{stem}-{name}.png"
        fig.tight_layout()
        if stamp:
            fig.subplots_adjust(bottom=max(fig.subplotpars.bottom, 0.22))
            fig.text(0.5, 0.01, stamp, ha="center", va="bottom", fontsize=8, color="#9a6700")
        fig.savefig(path, dpi=110, bbox_inches="tight")
        plt.close(fig)
        plots.append(Plot(name, title, path, caption))
    return plots
