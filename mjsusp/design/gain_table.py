"""The five-cargo gain table in the layout of Tables 5.3/5.5/6.2/6.4, side by side with the printed values."""

from __future__ import annotations

from mjsusp.design.lqr import Gains, design_gains
from mjsusp.design.thesis_tables import CARGOS, printed_table
from mjsusp.model.vehicle import Vehicle

#: A computed gain matches its printed value within this many units or this fraction, whichever is larger.
MATCH_UNITS = 2.0
MATCH_FRACTION = 0.002


def matches_printed(computed: float, printed: float) -> bool:
    """Whether ``computed`` reproduces ``printed`` (±2 in the last digit or 0.2 %)."""
    return abs(computed - printed) <= max(MATCH_UNITS, MATCH_FRACTION * abs(printed))


def gain_table(
    approach: str, weights: str, variant: str = "physical", vehicle: Vehicle | None = None
) -> tuple[list[Gains], str]:
    """The gains at the thesis's five cargo masses and the table as text.

    With the thesis variant and a table the thesis prints, each cell reads ``computed [printed]``, and a
    cell that does not reproduce its printed value is marked ``≠``.
    """
    columns = [design_gains(approach, weights, cargo, variant, vehicle) for cargo in CARGOS]
    printed = printed_table(approach, weights) if variant == "thesis" and vehicle is None else None
    title = f"{weights} gains, {approach}-car approach, {variant} variant, u = -G x"
    if printed is not None:
        title = f"Table {printed.number}: {title}; computed [printed]"
    header = ["Gain", *(f"Cargo = {c:g} kg" for c in CARGOS)]
    rows = []
    for side in ("front", "rear"):
        for index in range(len(getattr(columns[0], side))):
            cells = [f"{side.capitalize()} G{index + 1}"]
            for column, cargo in enumerate(CARGOS):
                value = float(getattr(columns[column], side)[index])
                cell = f"{value:,.0f}"
                if printed is not None:
                    reference = printed.gains(cargo)[0 if side == "front" else 1][index]
                    mark = "" if matches_printed(value, reference) else " ≠"
                    cell += f" [{reference:,.0f}]{mark}"
                cells.append(cell)
            rows.append(cells)
    widths = [max(len(r[i]) for r in [header, *rows]) for i in range(len(header))]
    lines = [title, "  ".join(h.rjust(w) if i else h.ljust(w) for i, (h, w) in enumerate(zip(header, widths)))]
    lines += ["  ".join(c.rjust(w) if i else c.ljust(w) for i, (c, w) in enumerate(zip(r, widths))) for r in rows]
    if variant == "thesis" and printed is None:
        lines.append("(the thesis prints no table for these weights)")
    return columns, "\n".join(lines)
