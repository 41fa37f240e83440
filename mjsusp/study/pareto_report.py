"""What the design search shows: ``pareto.png`` (the front per cargo and road) and its report section."""

from __future__ import annotations

import io
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from mjsusp.core.files import write_atomically
from mjsusp.study.pareto_runs import SPEED, groups
from mjsusp.study.pareto_settings import Settings
from mjsusp.study.pareto_space import SKYHOOK_DESIGNS

SKYHOOK_COLOUR = "tab:green"  # the skyhook designs' triangles in pareto.png


def write_figure(rows: Sequence[dict[str, Any]], path: Path) -> Path:
    """The front per cargo (columns) and road (rows): every feasible design, the front, passive, the thesis's designs
    and the skyhook designs (green triangles: the shipped one large, an infeasible one hollow)."""
    from mjsusp.study.figures import pyplot

    plt = pyplot()
    roads = list(dict.fromkeys(r["road"] for r in rows))
    cargos = list(dict.fromkeys(r["cargo"] for r in rows))
    figure, axes = plt.subplots(len(roads), len(cargos), figsize=(4.2 * len(cargos), 3.4 * len(roads)), squeeze=False)
    colours = {}
    for (cargo, road), group in groups(rows).items():
        ax = axes[roads.index(road)][cargos.index(cargo)]
        for row in group:
            if row["approach"] == "skyhook":
                if math.isfinite(row["comfort"]):
                    size = 10 if row["source"] == "shipped" else 6
                    face = SKYHOOK_COLOUR if row["feasible"] else "none"
                    ax.plot(row["energy_drawn"] / 1e3, row["comfort"], "^", ms=size, mec=SKYHOOK_COLOUR, mfc=face)
            elif row["feasible"] and row["source"] == "search":
                colour = colours.setdefault(row["approach"], f"C{len(colours)}")
                ax.plot(row["energy_drawn"] / 1e3, row["comfort"], "o", ms=4, color=colour, alpha=0.7)
            elif row["source"] == "search" and math.isfinite(row["comfort"]):
                ax.plot(row["energy_drawn"] / 1e3, row["comfort"], "x", ms=4, color="0.7")
        on = sorted((r for r in group if r["on_front"]), key=lambda r: r["energy_drawn"])
        ax.plot([r["energy_drawn"] / 1e3 for r in on], [r["comfort"] for r in on], "k-", lw=1, drawstyle="steps-post")
        for row in group:
            if row["source"] == "thesis" and math.isfinite(row["comfort"]):
                style = "s" if row["feasible"] else "D"
                face = "none" if not row["feasible"] else "tab:red"
                ax.plot(row["energy_drawn"] / 1e3, row["comfort"], style, ms=6, mec="tab:red", mfc=face)
            if row["source"] == "passive":
                ax.plot(0.0, row["comfort"], "*", ms=12, color="k")
        ax.set_title(f"{road}, {cargo:g} kg", fontsize=9)
        ax.set_xlabel("energy drawn (kJ)")
        ax.set_ylabel("comfort: Wk RMS z̈ at the cab (m/s²)")
        ax.grid(alpha=0.3)
    handles = [plt.Line2D([], [], marker="o", ls="", color=c, label=f"searched: {n}") for n, c in colours.items()]
    handles += [
        plt.Line2D([], [], color="k", lw=1, label="front"),
        plt.Line2D([], [], marker="*", ls="", ms=10, color="k", label="passive"),
        plt.Line2D([], [], marker="s", ls="", mec="tab:red", mfc="tab:red", label="thesis's designs"),
        plt.Line2D([], [], marker="D", ls="", mec="tab:red", mfc="none", label="thesis's, infeasible"),
        plt.Line2D([], [], marker="x", ls="", color="0.7", label="searched, infeasible"),
        plt.Line2D([], [], marker="^", ls="", ms=10, color=SKYHOOK_COLOUR, label="skyhook (shipped)"),
        plt.Line2D([], [], marker="^", ls="", ms=6, color=SKYHOOK_COLOUR, label="skyhook (searched)"),
        plt.Line2D([], [], marker="^", ls="", ms=6, mec=SKYHOOK_COLOUR, mfc="none", label="skyhook, infeasible"),
    ]
    figure.legend(handles=handles, loc="lower center", ncol=4, fontsize=8, frameon=False)
    figure.tight_layout(rect=(0, 0.07 + 0.03 / len(roads), 1, 1))
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=90)
    plt.close(figure)
    write_atomically(path, buffer.getvalue())
    return path


def section(rows: Sequence[dict[str, Any]], settings: Settings, seconds: float) -> str:
    """The report's section: the settings, the designs evaluated, each front, the thesis's designs against it."""
    from mjsusp.study.tables import markdown_table

    designs = {(r["design"], r["cargo"]) for r in rows}
    infeasible = [r for r in rows if not r["feasible"]]
    causes: dict[str, int] = {}
    for row in infeasible:
        cause = row["reason"].split(" (")[0].split(" ")[0] if row["reason"].startswith(("dtlc", "sws")) else None
        cause = cause or row["reason"].split(" (")[0]
        causes[cause] = causes.get(cause, 0) + 1
    lines = [
        "## Comfort against energy: the design search (LQR and skyhook)",
        "",
        f"{len(designs)} designs ({settings.designs} searched per LQR family and "
        f"{min(settings.designs, SKYHOOK_DESIGNS)} skyhook ones at each cargo, the shipped ones and passive) "
        f"on {', '.join(settings.roads)} at {SPEED:g} m/s, {settings.duration:g} s each, at "
        f"{', '.join(f'{c:g}' for c in settings.cargos)} kg, in the complex model; {len(rows)} rows in "
        f"`pareto.csv`, made in {seconds:.0f} s. Comfort: ISO 2631-1 Wk-weighted RMS vertical acceleration of the "
        "cab over the front axle (m/s², every physics step); energy: drawn from the actuators' supply (kJ). A "
        "design is feasible when it holds the truck up in pitch, keeps each axle's dynamic tire load coefficient "
        "no worse than passive's and its suspension within the bushings' travel. Infeasible rows: "
        + (", ".join(f"{n} {cause}" for cause, n in sorted(causes.items())) or "none")
        + ".",
        "",
        "![comfort against energy](pareto.png)",
        "",
    ]
    for (cargo, road), group in groups(rows).items():
        on = sorted((r for r in group if r["on_front"]), key=lambda r: r["energy_drawn"])
        table = [
            {
                "design": r["design"],
                "source": r["source"],
                "comfort_m_s2": round(r["comfort"], 4),
                "vs_passive": round(r["comfort_vs_passive"], 3),
                "drawn_kJ": round(r["energy_drawn"] / 1e3, 2),
                "dtlc": round(r["dtlc"], 4),
                "sws_m": round(r["sws"], 4),
            }
            for r in on
        ]
        thesis = [r for r in group if r["source"] == "thesis"]
        on_thesis = [r["design"] for r in thesis if r["on_front"]]
        lines += [
            f"**{road}, {cargo:g} kg**: {len(on)} designs on the front; the thesis's designs on it: "
            + (", ".join(on_thesis) if on_thesis else "none")
            + f" (of {sum(r['feasible'] for r in thesis)} feasible, {len(thesis)} evaluated).",
            "",
            markdown_table(table) if table else "(no feasible design)",
            "",
        ]
    return "\n".join(lines).rstrip()
