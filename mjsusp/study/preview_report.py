"""The preview study written up: ``preview.png`` (cost, comfort and energy drawn against the preview time) and the
report's section "What preview buys" (:func:`section`), from :func:`mjsusp.study.preview.preview_study`'s rows."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from mjsusp.study.tables import signed_percent

#: where a row without preview sits on the figure's time axis, s
NONE_AT = -0.08


def _time(row: dict[str, Any]) -> float:
    return NONE_AT if row["preview_time"] == "none" else float(row["preview_time"])


def curves(rows: Sequence[dict[str, Any]]) -> dict[tuple[str, float, str], list[dict[str, Any]]]:
    """The noise-free rows by (family, cargo, road), each in preview-time order (no preview first)."""
    out: dict[tuple[str, float, str], list[dict[str, Any]]] = {}
    for row in rows:
        if float(row["noise"]) == 0.0:
            out.setdefault((row["family"], float(row["cargo"]), row["road"]), []).append(row)
    return {key: sorted(group, key=_time) for key, group in out.items()}


def preview_figure(rows: Sequence[dict[str, Any]], path: Path) -> Path:
    """Cost, comfort and energy drawn against the preview time, a line for each family and cargo on the first road,
    each relative to the same family's without preview."""
    from mjsusp.study.figures import pyplot, save_figure

    plt = pyplot()
    figure, axes = plt.subplots(1, 3, figsize=(13, 4.2))
    road = rows[0]["road"]
    for (family, cargo, where), group in curves(rows).items():
        if where != road:
            continue
        times = [_time(r) for r in group]
        base = group[0]
        label = f"{family.removesuffix('_preview')}, {cargo / 1e3:g} t"
        style = "-" if "levelled" not in family else "--"
        for axis, key in zip(axes, ("cost", "comfort", "energy_drawn")):
            values = [r[key] / base[key] if base[key] else math.nan for r in group]
            axis.plot(times, values, style, marker="o", ms=3, label=label)
    for axis, title in zip(axes, ("cost (the design's own)", "comfort (Wk RMS at the cab)", "energy drawn")):
        axis.set_title(f"{title} ÷ no preview")
        axis.set_xlabel("preview time, s (left: none; 0: wheelbase only)")
        axis.axvline(0.0, color="0.8", lw=0.8)
        axis.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    figure.suptitle(f"What preview buys: {road}, 20 m/s (solid: constant speed, linear; dashed: complex model)")
    figure.tight_layout()
    return save_figure(figure, path)


def gains_table(rows: Sequence[dict[str, Any]], cargo: float, road: str) -> str:
    """Each family's cost, comfort and energy drawn at each preview time, at ``cargo`` on ``road``, against no
    preview."""
    from mjsusp.study.tables import markdown_table

    table = []
    for (family, at, where), group in curves(rows).items():
        if at != cargo or where != road:
            continue
        base = group[0]
        for row in group:
            predicted = row["cost_predicted"]
            time = row["preview_time"]
            table.append(
                [
                    family,
                    time if time == "none" else f"{float(time):.3g}",
                    f"{row['cost']:.4g} ({signed_percent(row['cost'] / base['cost'] - 1)})",
                    "" if predicted is None else f"{predicted:.4g}",
                    f"{row['comfort']:.4f} ({signed_percent(row['comfort'] / base['comfort'] - 1)})",
                    f"{row['energy_drawn'] / 1e3:,.1f} "
                    f"({signed_percent(row['energy_drawn'] / base['energy_drawn'] - 1)})",
                ]
            )
    header = ["family", "preview s", "cost (vs none)", "predicted", "comfort m/s² (vs none)", "drawn kJ (vs none)"]
    return markdown_table([dict(zip(header, values)) for values in table], header, keys=header[:2])


def noise_table(rows: Sequence[dict[str, Any]]) -> str:
    """The noise rows beside the same family's noise-free row at the same distance and its no-preview row."""
    from mjsusp.study.tables import markdown_table

    table = []
    for row in rows:
        if float(row["noise"]) == 0.0:
            continue
        same = [
            r
            for r in rows
            if r["family"] == row["family"] and r["cargo"] == row["cargo"] and r["road"] == row["road"]
            and float(r["noise"]) == 0.0
        ]  # fmt: skip
        clean = next(r for r in same if r["distance"] == row["distance"])
        none = next(r for r in same if r["preview_time"] == "none")
        kept = (none["cost"] - row["cost"]) / (none["cost"] - clean["cost"])
        table.append(
            [
                row["family"], f"{row['noise'] * 1e3:g}", f"{row['cost']:.4g}", f"{clean['cost']:.4g}",
                f"{none['cost']:.4g}", f"{100 * kept:.0f} %",
            ]
        )  # fmt: skip
    header = ["family", "noise mm RMS", "cost", "noise-free", "no preview", "gain kept"]
    return markdown_table([dict(zip(header, values)) for values in table], header, keys=header[:2])


def agreement(rows: Sequence[dict[str, Any]]) -> tuple[float, int]:
    """The largest |cost / cost_predicted − 1| over the rows with a prediction, and their count."""
    pairs = [(r["cost"], r["cost_predicted"]) for r in rows if r["cost_predicted"] is not None]
    return max((abs(c / p - 1) for c, p in pairs), default=math.nan), len(pairs)


def section(rows: Sequence[dict[str, Any]], out: Path, figure: Path, duration: float) -> str:
    """Report section "What preview buys"."""
    worst, count = agreement(rows)
    cargos = sorted({float(r["cargo"]) for r in rows})
    middle = cargos[len(cargos) // 2]
    road = rows[0]["road"]
    text = [
        "## 3i. What preview buys",
        "",
        "A preview law knows the road before its wheels do: a sensor sees it ahead of the front axle, and the rear "
        "axle meets the road the front axle has just met (wheelbase preview). Its gains are the design's own "
        "feedback plus a feedforward on the road's heights ahead from the same Riccati solution "
        "(`mjsusp/design/preview.py`; docs/design.md, section 10.16). Each row is one run of "
        f"{duration:g} s at 20 m/s; `cost` is the design's own quadratic cost per second, `predicted` the cost "
        "the closed loop alone predicts on the road's spectrum (constant speed).",
        "",
        f"![cost, comfort and energy against preview time]({figure.relative_to(out)})",
        "",
        f"At {middle:,.0f} kg on {road}:",
        "",
        gains_table(rows, middle, road),
        "",
        f"The simulated cost lies within {100 * worst:.1f} % of its prediction over the {count} rows that have one.",
        "",
        "The sensor's noise (a fixed error at every point of the road's grid, m RMS), at the shipped distance; "
        "*gain kept* is the share of the noise-free preview's cost reduction that survives:",
        "",
        noise_table(rows),
    ]
    return "\n".join(text) + "\n"
