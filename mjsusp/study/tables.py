"""report.md's Markdown tables: one number format a column, wide tables split into parts led by their keys."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from mjsusp.sim.rollout import write_atomically

MAX_COLUMNS = 8  # widest table of the report
MISSING = "–"  # a cell with no value


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float | np.integer | np.floating) and not isinstance(value, bool | np.bool_)


def column_format(values: Sequence[Any]) -> Callable[[Any], str]:
    """One format for every number of a table column, chosen from the magnitudes in it.

    Whole numbers (ints) get thousands separators. Floats get thousands separators and fixed decimals: none
    from a largest magnitude of 10 000 up; below it, enough for four significant digits at the largest
    magnitude or two at the smallest (non-zero) one, whichever needs more, but at most two more than the first
    and four in all. A column whose largest magnitude is under 0.001 or at least 1e10 is scientific throughout.
    None is "–"; text and booleans are as they are.
    """
    numbers = [abs(float(v)) for v in values if _is_number(v) and math.isfinite(float(v))]
    integral = all(isinstance(v, int | np.integer) for v in values if _is_number(v))
    largest = max(numbers, default=0.0)
    if integral or largest == 0.0 or 1e4 <= largest < 1e10:
        style, decimals = "fixed", 0
    elif largest < 1e-3 or largest >= 1e10:
        style, decimals = "scientific", 3
    else:
        smallest = min(v for v in numbers if v > 0)
        at_largest = max(0, 3 - math.floor(math.log10(largest)))
        at_smallest = max(0, 1 - math.floor(math.log10(smallest)))
        style, decimals = "fixed", min(max(at_largest, at_smallest), at_largest + 2, 4)

    def format_cell(value: Any) -> str:
        if value is None:
            return MISSING
        if not _is_number(value):
            return str(value)
        number = float(value)
        if not math.isfinite(number):
            return MISSING if math.isnan(number) else ("∞" if number > 0 else "−∞")
        if style == "scientific":
            return f"{number:.{decimals}e}"
        text = f"{number:,.{decimals}f}"
        return text[1:] if text.startswith("-") and float(text[1:].replace(",", "")) == 0 else text

    return format_cell


def format_columns(rows: Sequence[dict[str, Any]], columns: Sequence[str]) -> dict[str, list[str]]:
    """The cells of each column as text, each column in one format (:func:`column_format`)."""
    cells = {}
    for column in columns:
        values = [r.get(column) for r in rows]
        format_cell = column_format(values)
        cells[column] = [format_cell(v) for v in values]
    return cells


def split_columns(columns: Sequence[str], keys: Sequence[str] = (), max_columns: int = MAX_COLUMNS) -> list[list[str]]:
    """The columns in groups of at most ``max_columns``, each group led by the ``keys`` (which name a row).

    Every column is in one group (the keys in each); the groups keep the columns' order.
    """
    keys = [k for k in keys if k in columns]
    rest = [c for c in columns if c not in keys]
    room = max_columns - len(keys)
    if room < 1:
        raise ValueError(f"{len(keys)} key columns leave no room in a table of {max_columns}")
    if not rest:
        return [list(keys)]
    return [keys + rest[i : i + room] for i in range(0, len(rest), room)]


def signed_percent(fraction: float) -> str:
    """A change as a signed percentage, one decimal: 0.123 → "+12.3 %"."""
    return f"{100 * fraction:+.1f} %"


def markdown_table(
    rows: list[dict[str, Any]],
    columns: Sequence[str] | None = None,
    keys: Sequence[str] | None = None,
    max_columns: int = MAX_COLUMNS,
) -> str:
    """Rows as a Markdown table, one number format a column; wider than ``max_columns``: several tables.

    A wide table is split by :func:`split_columns`, each part led by ``keys`` (by default the leading columns
    of text, at most three) and the parts separated by a blank line.
    """
    columns = list(columns or rows[0])
    if keys is None:
        keys = []
        for column in columns[:3]:
            if not all(isinstance(r.get(column), str) for r in rows):
                break
            keys.append(column)
    cells = format_columns(rows, columns)
    tables = []
    for group in split_columns(columns, keys, max_columns):
        lines = ["| " + " | ".join(group) + " |", "|" + "---|" * len(group)]
        lines += ["| " + " | ".join(cells[c][i] for c in group) + " |" for i in range(len(rows))]
        tables.append("\n".join(lines))
    return "\n\n".join(tables)


def transposed_table(row: dict[str, Any], name: str = "quantity", value: str = "value") -> str:
    """One row as a two-column Markdown table (a line per column of the row), one number format."""
    numbers = [v for v in row.values() if _is_number(v) or v is None]
    format_cell = column_format(numbers)
    lines = [f"| {name} | {value} |", "|---|---|"]
    lines += [f"| {k} | {format_cell(v)} |" for k, v in row.items()]
    return "\n".join(lines)


def write_report(path: Path, sections: list[str]) -> None:
    """report.md, written atomically."""
    write_atomically(path, "\n\n".join(sections) + "\n")
