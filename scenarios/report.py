"""Aligned text tables with units, for the printed report and its markdown twin.

A :class:`Table` holds a title, column headers (each with its unit in the header text, e.g.
``"RMS / mm"``), rows of cells and optional notes. ``str(table)`` / :meth:`Table.text` gives a
fixed-width table for the terminal: text columns left-aligned, numbers right-aligned on their
decimal point (every number in a column printed with that column's format); :meth:`Table.markdown`
gives a GitHub-flavoured markdown table for Rerun's ``TextDocument``. :class:`Report` collects
sections (tables and paragraphs) and renders both forms.

Numbers are formatted by column: ``formats`` maps a column index to a :func:`format` spec
(``".3f"``) or a callable; ``None`` cells print as ``"-"``; NaN prints as ``"n/a"``.
"""

from __future__ import annotations

import math
import textwrap
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from scenarios.errors import ScenarioInputError

__all__ = ["CONSOLE_WIDTH", "Report", "Table", "format_cell"]

#: What the console report fits in, columns (wide tables stay whole in report.md).
CONSOLE_WIDTH = 100


def _table_text(table: Table, width: int) -> str:
    """A table for the console: whole if it fits, else its leading columns that fit.

    The columns left out are named under the table; ``report.md`` holds every table whole.
    """
    notes = [textwrap.fill(n, width=width, break_on_hyphens=False) for n in table.notes]
    body = table.text().split("\n")[1 : 3 + len(table.rows)]
    if max((len(r) for r in body), default=0) > width:
        cells, _ = table._cells()
        widths = [max([len(h)] + [len(r[j]) for r in cells]) for j, h in enumerate(table.headers)]
        keep, used = 0, -2
        while keep < len(widths) and used + 2 + widths[keep] <= width:
            used += 2 + widths[keep]
            keep += 1
        keep = max(keep, 1)
        narrow = Table(
            table.title,
            list(table.headers[:keep]),
            [list(r[:keep]) for r in table.rows],
            {j: f for j, f in table.formats.items() if j < keep},
        )
        body = narrow.text().split("\n")[1:]
        left = ", ".join(table.headers[keep:])
        notes = [
            textwrap.fill(f"(not shown here, in report.md: {left})", width=width),
            *notes,
        ]
    return "\n".join([textwrap.fill(table.title, width=width), *body, *notes])


Formatter = str | Callable[[Any], str]


def format_cell(value: Any, fmt: Formatter | None = None) -> str:
    """Format a cell: numbers with ``fmt`` (default ``".4g"``), None as ``-``, NaN as ``n/a``."""
    if value is None:
        return "-"
    if callable(fmt):
        return fmt(value)
    if isinstance(value, bool | np.bool_):
        return "yes" if value else "no"
    if isinstance(value, int | np.integer) and (fmt is None or fmt.endswith("d")):
        return format(int(value), fmt or "d")
    if isinstance(value, float | int | np.floating | np.integer):
        v = float(value)
        if math.isnan(v):
            return "n/a"
        text = format(v, fmt or ".4g")
        if text.startswith("-") and not any(c in "123456789" for c in text.split("e")[0]):
            text = text[1:]  # a value that rounds to zero prints without a sign
        return text
    return str(value)


def _is_numeric(value: Any) -> bool:
    return isinstance(value, int | float | np.integer | np.floating) and not isinstance(
        value, bool | np.bool_
    )


@dataclass
class Table:
    """A titled table with units in its headers.

    Attributes:
        title: the caption printed above the table.
        headers: column headers, units included (``"max / mm"``).
        rows: one sequence of cells per row, ``len(headers)`` cells each.
        formats: per-column format spec or callable (index -> spec); default ``".4g"``.
        notes: lines printed under the table (sources, footnotes).
    """

    title: str
    headers: Sequence[str]
    rows: list[Sequence[Any]] = field(default_factory=list)
    formats: dict[int, Formatter] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)

    def add_row(self, *cells: Any) -> None:
        """Append a row; the number of cells must equal the number of headers."""
        if len(cells) != len(self.headers):
            raise ScenarioInputError(
                f"cells: table {self.title!r} has {len(self.headers)} columns, got "
                f"{len(cells)} cells"
            )
        self.rows.append(cells)

    def _cells(self) -> tuple[list[list[str]], list[bool]]:
        text = [[format_cell(c, self.formats.get(j)) for j, c in enumerate(r)] for r in self.rows]
        numeric = [
            bool(self.rows) and all(_is_numeric(r[j]) or r[j] is None for r in self.rows)
            for j in range(len(self.headers))
        ]
        return text, numeric

    def text(self) -> str:
        """Fixed-width rendering: title, header, rule, rows, notes."""
        cells, numeric = self._cells()
        widths = [max([len(h)] + [len(r[j]) for r in cells]) for j, h in enumerate(self.headers)]

        def line(items: Sequence[str], header: bool = False) -> str:
            parts = []
            for j, s in enumerate(items):
                right = numeric[j] and not (header and j == 0)
                parts.append(s.rjust(widths[j]) if right else s.ljust(widths[j]))
            return "  ".join(parts).rstrip()

        out = [self.title, line(self.headers, header=True), "  ".join("-" * w for w in widths)]
        out += [line(r) for r in cells]
        out += self.notes
        return "\n".join(out)

    def markdown(self) -> str:
        """GitHub-flavoured markdown rendering (bold title, pipe table, notes as text)."""
        cells, numeric = self._cells()
        esc = [h.replace("|", "\\|") for h in self.headers]
        align = ["---:" if n else ":---" for n in numeric]
        out = [f"**{self.title}**", "", "| " + " | ".join(esc) + " |", "|" + "|".join(align) + "|"]
        out += ["| " + " | ".join(c.replace("|", "\\|") for c in r) + " |" for r in cells]
        if self.notes:
            out += [""] + [f"{n}  " for n in self.notes]
        return "\n".join(out)

    def __str__(self) -> str:
        return self.text()


def _lines_text(text: str, width: int) -> str:
    """Each line wrapped on its own, continuations indented two more than the line."""
    out = []
    for line in text.splitlines():
        indent = " " * (len(line) - len(line.lstrip()) + 2)
        out.append(
            textwrap.fill(line, width=width, subsequent_indent=indent, break_on_hyphens=False)
        )
    return "\n".join(out)


@dataclass
class Report:
    """An ordered list of sections (headings, paragraphs, tables) with text and markdown forms."""

    title: str
    sections: list[tuple[str, Any]] = field(default_factory=list)

    def heading(self, text: str) -> None:
        """Start a new section with a heading."""
        self.sections.append(("heading", text))

    def paragraph(self, text: str) -> None:
        """Add a paragraph of plain text."""
        self.sections.append(("paragraph", text))

    def lines(self, text: str) -> None:
        """Add text whose line breaks matter (a list of items, one per line).

        Each line is wrapped on its own in the terminal, its continuation indented under it;
        markdown keeps every break.
        """
        self.sections.append(("lines", text))

    def table(self, table: Table) -> Table:
        """Add a table and return it."""
        self.sections.append(("table", table))
        return table

    def text(self, width: int = CONSOLE_WIDTH) -> str:
        """Terminal rendering within ``width`` columns, with underlined headings.

        Paragraphs and table notes are wrapped; a table wider than ``width`` is shown by its
        title and a pointer to ``report.md``, which holds every table whole.
        """
        out = [self.title, "=" * len(self.title)]
        for kind, item in self.sections:
            out.append("")
            if kind == "heading":
                out += [item, "-" * len(item)]
            elif kind == "paragraph":
                out.append(textwrap.fill(item, width=width, break_on_hyphens=False))
            elif kind == "lines":
                out.append(_lines_text(item, width))
            else:
                out.append(_table_text(item, width))
        return "\n".join(out) + "\n"

    def markdown(self) -> str:
        """Markdown rendering (for ``rr.TextDocument(..., media_type=rr.MediaType.MARKDOWN)``)."""
        out = [f"# {self.title}"]
        for kind, item in self.sections:
            out.append("")
            if kind == "heading":
                out.append(f"## {item}")
            elif kind == "paragraph":
                out.append(item)
            elif kind == "lines":
                out.append("  \n".join(item.splitlines()))  # markdown's hard line break
            else:
                out.append(item.markdown())
        return "\n".join(out) + "\n"

    def __str__(self) -> str:
        return self.text()
