"""Reports of experiments: tables with Wilson intervals, the paper's figures, and an HTML page
linking every number to its episodes; the scripted reference is always reported apart."""

from trajgen.report.build import Report, build_report, split_populations, write_report
from trajgen.report.episode_page import REFERENCE_LABEL, episode_html
from trajgen.report.plots import PLOTS, Plot, draw_plots
from trajgen.report.render import table_csv, table_html, table_markdown
from trajgen.report.source import load_rows
from trajgen.report.stats import Z_95, Rate, mcnemar_exact, rate, wilson_interval
from trajgen.report.tables import (
    Cell,
    Episode,
    Link,
    Table,
    confusion_counts,
    confusion_table,
    executable_table,
    failure_table,
    success_table,
    tokens_table,
    verdict_matrix,
)

__all__ = [
    "PLOTS",
    "REFERENCE_LABEL",
    "Z_95",
    "Cell",
    "Episode",
    "Link",
    "Plot",
    "Rate",
    "Report",
    "Table",
    "build_report",
    "confusion_counts",
    "confusion_table",
    "draw_plots",
    "episode_html",
    "executable_table",
    "failure_table",
    "load_rows",
    "mcnemar_exact",
    "rate",
    "split_populations",
    "success_table",
    "table_csv",
    "table_html",
    "table_markdown",
    "tokens_table",
    "verdict_matrix",
    "wilson_interval",
    "write_report",
]
