"""The MPC study written up: ``mpc.png`` (cost, energy drawn and peak travel against the horizon and the rate, each
relative to the clipped LQR) and the report's section (:func:`section`), from :func:`mjsusp.study.mpc.mpc_study`'s
rows."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from mjsusp.study.tables import signed_percent


def groups(rows: Sequence[dict[str, Any]]) -> dict[tuple[str, str, float], list[dict[str, Any]]]:
    """The rows by (family, road, cargo), the clipped LQR first."""
    out: dict[tuple[str, str, float], list[dict[str, Any]]] = {}
    for row in rows:
        out.setdefault((row["family"], row["road"], float(row["cargo"])), []).append(row)
    return out


def _shipped(group: Sequence[dict[str, Any]]) -> dict[str, Any] | None:
    """The row of the shipped plan of a group's family (its horizon, rate and moves), None where the grid lacks it."""
    from mjsusp.laws.designs import load_design

    settings = load_design(group[0]["family"]).parameters.settings
    plan = (settings.horizon, float(settings.rate), len(settings.moves))
    return next((r for r in group if r["horizon"] and (r["horizon"], float(r["rate"]), r["moves"]) == plan), None)


def _on_line(row: dict[str, Any]) -> bool:
    """Whether a row is on the grid's lines (a move a step)."""
    return bool(row["horizon"]) and row["moves"] == row["horizon"]


def mpc_figure(rows: Sequence[dict[str, Any]], path: Path, grid_rate: float, grid_horizon: int) -> Path:
    """Cost, energy drawn and peak travel against the horizon's time (s, at ``grid_rate``) and the rate (at
    ``grid_horizon``), each ÷ the clipped LQR's, for each family on the custom road at its heaviest cargo; the
    shipped plan a star on the horizon's row."""
    from mjsusp.study.figures import pyplot, save_figure

    plt = pyplot()
    figure, axes = plt.subplots(2, 3, figsize=(13, 7))
    heaviest = max(float(r["cargo"]) for r in rows if r["road"] == rows[0]["road"])
    for (family, road, cargo), group in groups(rows).items():
        if road != rows[0]["road"] or cargo != heaviest:
            continue
        lqr = group[0]
        lines = [r for r in group if _on_line(r)]
        by_horizon = sorted((r for r in lines if r["rate"] == grid_rate), key=lambda r: r["horizon"])
        by_rate = sorted((r for r in lines if r["horizon"] == grid_horizon), key=lambda r: r["rate"])
        shipped = _shipped(group)
        for axis_row, (series, key) in enumerate(((by_horizon, "horizon"), (by_rate, "rate"))):
            for axis, quantity in zip(axes[axis_row], ("cost", "energy_drawn", "peak_travel_f")):
                base = lqr[quantity]
                at = [r["horizon"] / r["rate"] if key == "horizon" else r["rate"] for r in series]
                (line,) = axis.plot(at, [r[quantity] / base if base else math.nan for r in series], marker="o", ms=3,
                                    label=family)  # fmt: skip
                if key == "horizon" and shipped is not None and base:
                    axis.plot(shipped["horizon"] / shipped["rate"], shipped[quantity] / base, marker="*", ms=11,
                              color=line.get_color(), ls="none")  # fmt: skip
    for axis_row, (key, unit) in enumerate((("horizon", f"s (at {grid_rate:g} Hz; ★ the shipped plan)"),
                                            ("rate", f"Hz (horizon {grid_horizon})"))):  # fmt: skip
        for axis, quantity in zip(axes[axis_row], ("cost", "energy drawn", "peak travel (front)")):
            axis.set_xscale("log")
            axis.axhline(1.0, color="0.6", lw=0.8)
            axis.set_xlabel(f"{key}, {unit}")
            axis.set_title(f"{quantity} ÷ the clipped LQR's")
            axis.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=7)
    figure.suptitle(f"MPC within the actuators' limits: {rows[0]['road']}, {heaviest:,.0f} kg, 20 m/s")
    figure.tight_layout()
    return save_figure(figure, path)


def horizon_table(rows: Sequence[dict[str, Any]], road: str, cargo: float) -> str:
    """Each family's clipped LQR and its horizons and rates at ``cargo`` on ``road``."""
    from mjsusp.study.tables import markdown_table

    table = []
    for (family, where, at), group in groups(rows).items():
        if where != road or at != cargo:
            continue
        lqr = group[0]
        for row in group:
            label = "clipped LQR" if not row["horizon"] else f"{row['horizon']} @ {row['rate']:g} Hz"
            if row["horizon"] and row["moves"] != row["horizon"]:
                label += f" in {row['moves']} moves"
            table.append({
                "family": family, "plan": label,
                "cost": f"{row['cost']:.4g} ({signed_percent(row['cost'] / lqr['cost'] - 1)})",
                "comfort m/s²": f"{row['comfort']:.4f}",
                "drawn kJ": f"{row['energy_drawn'] / 1e3:,.1f}",
                "peak travel mm": f"{1e3 * row['peak_travel_f']:.0f} / {1e3 * row['peak_travel_r']:.0f}",
                "bushings s": f"{row['bushing_time']:.2f}",
                "fallbacks": "" if row["qp_failures"] is None else str(row["qp_failures"]),
                "solve µs": "" if row["solve_time_mean"] is None else f"{1e6 * row['solve_time_mean']:.0f}",
            })  # fmt: skip
    return markdown_table(table, keys=["family", "plan"])


def verdicts(rows: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Over every road and cargo, each family's shipped plan against its clipped LQR: where its cost is lower, and
    the range of the change in cost and in energy drawn."""
    out: dict[str, Any] = {}
    for (family, _road, _cargo), group in groups(rows).items():
        lqr = group[0]
        shipped = _shipped(group)
        if shipped is None:  # a grid without the shipped plan
            continue
        entry = out.setdefault(family, {"lower": 0, "cases": 0, "cost": [], "energy": [], "inside": 0, "lqr_out": 0})
        entry["cases"] += 1
        entry["lower"] += shipped["cost"] < lqr["cost"]
        entry["cost"].append(shipped["cost"] / lqr["cost"] - 1)
        entry["energy"].append(shipped["energy_drawn"] / lqr["energy_drawn"] - 1 if lqr["energy_drawn"] else math.nan)
        entry["inside"] += shipped["bushing_time"] <= lqr["bushing_time"]
    return out


def section(rows: Sequence[dict[str, Any]], out: Path, figure: Path) -> str:
    """Report section "MPC within the actuators' limits"."""
    heaviest = (
        max(float(r["cargo"]) for r in rows if r["road"] == "custom")
        if any(r["road"] == "custom" for r in rows)
        else None
    )
    lines = [
        "## 3j. MPC within the actuators' limits",
        "",
        "Each MPC design plans every 1/rate s over its horizon on the sampled half car, with the LQR's cost-to-go as "
        "terminal cost, the actuators' force and power limits as constraints and the bushings' travel as a soft "
        "limit; DAQP solves each plan's QP from the compiled law (`mjsusp/laws/mpc.py`, docs/design.md section "
        "10.18). Each family is held against the clipped LQR of the same weights (and the same preview, where it "
        "has it). *fallbacks*: plans whose QP was not solved to optimality and took the clipped LQR; *solve µs*: "
        "DAQP's mean time a plan.",
        "",
        f"![cost, energy and travel against horizon and rate]({figure.relative_to(out)})",
        "",
    ]
    if heaviest is not None:
        lines += [f"On the custom road at {heaviest:,.0f} kg:", "", horizon_table(rows, "custom", heaviest), ""]
    lines.append("Over every road and cargo, each family's shipped plan against its clipped LQR:")
    lines.append("")
    for family, entry in verdicts(rows).items():
        cost = f"{signed_percent(min(entry['cost']))} to {signed_percent(max(entry['cost']))}"
        energy = f"{signed_percent(min(entry['energy']))} to {signed_percent(max(entry['energy']))}"
        lines.append(
            f"* {family}: its cost lower in {entry['lower']} of {entry['cases']} cases ({cost}), energy drawn "
            f"{energy}; no longer beyond the bushings than the LQR in {entry['inside']} of {entry['cases']}."
        )
    return "\n".join(lines) + "\n"
