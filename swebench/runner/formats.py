"""Text output of commands: Markdown and LaTeX tables, aligned columns, number formats.

Below every command, so that the runner's commands and the analyses print alike.
"""

from __future__ import annotations

import math

import pandas as pd


def columns(header, rows) -> str:
    """Rows as left-aligned columns under ``header`` (the last column is not padded)."""
    rows = [tuple(str(c) for c in row) for row in rows]
    widths = [max([len(h), *(len(r[i]) for r in rows)]) for i, h in enumerate(header)]
    fmt = "  ".join(f"{{:{w}}}" for w in widths[:-1]) + "  {}"
    return "\n".join(fmt.format(*row).rstrip() for row in [tuple(header), *rows])


def integer(value) -> str:
    # A column with a failed run's missing value is float; print the counts as counts.
    try:
        return str(int(value))
    except (TypeError, ValueError):
        return ""


def seconds(value) -> str:
    try:
        value = float(value)
    except (TypeError, ValueError):
        return ""
    return "" if math.isnan(value) else f"{value:.2f} s"


# -- Markdown and LaTeX ------------------------------------------------------------------------------

def format_value(column: str, value) -> str:
    """3 significant digits in E format (5.98E-02); dev_* columns as signed percentages."""
    if _missing(value):
        return ""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return str(value).replace("|", "\\|")
    if column.startswith("dev_"):
        return f"{100 * value:+.1f} %"
    if isinstance(value, float):
        return f"{value:.2E}"
    return str(value)


def to_markdown(df: pd.DataFrame, formats: dict | None = None) -> str:
    """A GitHub-style Markdown table ending with a newline; ``formats`` maps a column to its
    own formatter."""
    formats = formats or {}
    columns = [str(c) for c in df.columns]
    body = [[formats.get(c, lambda v, c=c: format_value(c, v))(_plain(v)) for c, v in zip(columns, row)]
            for row in df.itertuples(index=False)]
    widths = [max([len(c)] + [len(r[i]) for r in body]) for i, c in enumerate(columns)]
    numeric = [all(_looks_numeric(r[i]) for r in body) and body != [] for i in range(len(columns))]

    def line(cells):
        return "| " + " | ".join(cell.rjust(w) if num else cell.ljust(w)
                                 for cell, w, num in zip(cells, widths, numeric)) + " |"

    rule = "|" + "|".join(("-" * (w + 1) + ":") if num else ("-" * (w + 2))
                          for w, num in zip(widths, numeric)) + "|"
    return "\n".join([line(columns), rule, *(line(r) for r in body)]) + "\n"


def _missing(value) -> bool:
    try:
        return value is None or bool(pd.isna(value))
    except (TypeError, ValueError):  # a list or array in a cell
        return False


def _plain(value):
    """numpy scalars as Python numbers, so that int columns print as ints."""
    return value.item() if hasattr(value, "item") else value


def _looks_numeric(cell: str) -> bool:
    if not cell:
        return True
    try:
        float(cell.replace(" %", ""))
        return True
    except ValueError:
        return False


_LATEX_SPECIAL = {"\\": r"\textbackslash{}", "&": r"\&", "%": r"\%", "$": r"\$", "#": r"\#", "_": r"\_",
                  "{": r"\{", "}": r"\}", "~": r"\textasciitilde{}", "^": r"\textasciicircum{}"}


def latex_escape(text: str) -> str:
    """Escape LaTeX's special characters in plain text."""
    return "".join(_LATEX_SPECIAL.get(ch, ch) for ch in str(text))


def to_latex(df: pd.DataFrame, formats: dict | None = None, group: tuple[str, ...] = ()) -> str:
    """A LaTeX ``tabular`` (no packages needed): text columns left-aligned, numeric ones
    right-aligned, a rule under the header and before every row where a ``group`` column
    changes to a non-empty value."""
    formats = formats or {}
    columns = [str(c) for c in df.columns]
    body = []
    for row in df.itertuples(index=False):
        cells = []
        for column, value in zip(columns, row):
            value = value.item() if hasattr(value, "item") else value
            text = formats[column](value) if column in formats else format_value(column, value)
            cells.append(text)
        body.append(cells)

    def numeric(i):
        for cells in body:
            text = cells[i]
            if text and not _is_float(text):
                return False
        return bool(body)

    spec = "".join("r" if numeric(i) else "l" for i in range(len(columns)))
    lines = [f"\\begin{{tabular}}{{{spec}}}", "\\hline",
             " & ".join(latex_escape(c) for c in columns) + r" \\", "\\hline"]
    group_index = [columns.index(g) for g in group if g in columns]
    for k, cells in enumerate(body):
        if k > 0 and any(cells[i] for i in group_index):
            lines.append("\\hline")
        lines.append(" & ".join(latex_escape(c) for c in cells) + r" \\")
    lines += ["\\hline", "\\end{tabular}"]
    return "\n".join(lines) + "\n"


def _is_float(text: str) -> bool:
    try:
        float(text)
        return True
    except ValueError:
        return False
