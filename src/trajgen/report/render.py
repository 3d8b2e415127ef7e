"""Tables as Markdown, CSV and HTML; every piece of text is escaped for its format."""

from __future__ import annotations

import csv
import io

from markupsafe import Markup

from trajgen.report.tables import Cell, Table

__all__ = ["table_csv", "table_html", "table_markdown"]


def _md(text: str) -> str:
    return text.replace("\\", "\\\\").replace("|", "\\|").replace("\n", " ")


def _md_cell(cell: Cell, link_prefix: str) -> str:
    links = " ".join(f"[{_md(lk.text)}]({link_prefix}{lk.href})" for lk in cell.links)
    return _md(cell.text) + (f" {links}" if links else "")


def table_markdown(table: Table, link_prefix: str = "") -> str:
    """A GitHub-flavoured Markdown table with its title and note; links get link_prefix."""
    lines = [f"### {_md(table.title)}", "", "| " + " | ".join(_md(c) for c in table.columns) + " |"]
    lines.append("|" + "---|" * len(table.columns))
    lines += ["| " + " | ".join(_md_cell(c, link_prefix) for c in row) + " |" for row in table.rows]
    if table.note:
        lines += ["", _md(table.note)]
    return "\n".join(lines) + "\n"


def table_csv(table: Table) -> str:
    """The table's texts as CSV (links left out: they are pages of the HTML report)."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(table.columns)
    writer.writerows([c.text for c in row] for row in table.rows)
    return buf.getvalue()


def _html_cell(cell: Cell, tag: str) -> Markup:
    links = Markup(" ").join(
        Markup('<a href="{}" title="{}">{}</a>').format(lk.href, lk.title, lk.text)
        for lk in cell.links
    )
    body = Markup("{}").format(cell.text)
    if links:
        body += Markup('<span class="eps">{}</span>').format(links)
    cls = Markup(' class="{}"').format(cell.kind) if cell.kind else Markup("")
    return Markup("<{}{}>{}</{}>").format(Markup(tag), cls, body, Markup(tag))


def table_html(table: Table, csv_href: str | None = None) -> Markup:
    """A <table> with caption and note; csv_href adds a link to the CSV file."""
    head = Markup("").join(_html_cell(Cell(c), "th") for c in table.columns)
    body = Markup("").join(
        Markup("<tr>{}</tr>").format(
            Markup("").join(_html_cell(c, "th" if i == 0 else "td") for i, c in enumerate(row))
        )
        for row in table.rows
    )
    csv_link = Markup(' <a class="csv" href="{}">CSV</a>').format(csv_href) if csv_href else ""
    note = Markup('<p class="note">{}</p>').format(table.note) if table.note else ""
    return Markup(
        '<div class="tbl"><table><caption>{}{}</caption><thead><tr>{}</tr></thead>'
        "<tbody>{}</tbody></table>{}</div>"
    ).format(table.title, csv_link, head, body, note)
