"""``mjsusp reproduce``: the thesis's study end to end, its numbers beside ours, in ``DIR/report.md``."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

from mjsusp import experiments as ex
from mjsusp.errata import ERRATA
from mjsusp.gain_table import gain_table
from mjsusp.thesis_tables import CARGOS, TABLES


def _gain_tables() -> str:
    lines = ["## Gain tables (thesis variant, computed [printed]; ≠ marks a cell that does not reproduce)", ""]
    for table in TABLES:
        _, text = gain_table(table.approach, table.weights, "thesis")
        lines += ["```", text, "```", ""]
    return "\n".join(lines)


def _errata() -> str:
    rows = [{"erratum": e.key, "where": e.where, "printed": e.printed, "correct": e.correct, "handling": e.handling}
            for e in ERRATA]
    return "## Errata of the thesis and how the package handles them\n\n" + ex.markdown_table(rows)


def _gain_study_section(table: list[dict[str, Any]], duration: float) -> str:
    verdicts = ex.gain_set_verdicts(table)
    holds = [v for v in verdicts if v["max_cargo_gains_best"]]
    lines = [
        "## 3a. Gain-set study (§5.6.1, §6.5.1; Tables 5.4, 6.3)",
        "",
        f"Five truck models × five gain sets (designed at {', '.join(f'{c:g}' for c in sorted({r['gains_cargo'] for r in table}))} kg), "
        f"{duration:g} s on the rough road at 20 m/s, linear mode. EI = ∫P² dt, P = actuator force × suspension "
        "velocity, in hp²·s; the performance index J is the design's own cost at the run's end.",
        "",
        ex.markdown_table(table),
        "",
        "Which gain set gives the lowest energy index, per model:",
        "",
        ex.markdown_table(verdicts),
        "",
        f"**Verdict** on \"the gain set designed at maximum cargo is the most energy-efficient for every model\": it "
        f"holds in {len(holds)} of {len(verdicts)} model/scenario/variant cases.",
        "Our energy indices are far larger than the printed ones: the thesis does not give its rough road's "
        "amplitude; ours is calibrated to ~1.5 m/s² RMS heave acceleration of the empty passive truck "
        "(`scripts/calibrate_rough_road.py`). The ranking, not the magnitude, is what the claim is about.",
    ]
    return "\n".join(lines)


def _ride_section(table: list[dict[str, Any]], duration: float) -> str:
    crossover = ex.ride_index_crossover(table)
    return "\n".join([
        "## 3b. Ride indices (Table 6.5)",
        "",
        f"ZI = ∫z̈cg² dt, TI = ∫θ̈² dt, {duration:g} s on the custom road at 20 m/s, nonlinear mode (lift-off, "
        "±70 kN, 40/75 hp); gains designed at 18 t.",
        "",
        ex.markdown_table(table),
        "",
        "Half-car control has the lower TI at "
        + (", ".join(f"{m:g}" for m in crossover["TI_half_better_at"]) + " kg" if crossover["TI_half_better_at"]
           else "no cargo mass")
        + " (the thesis: above ~9000 kg); quarter-car control has the lower ZI at every cargo: "
        f"{crossover['ZI_quarter_better_everywhere']} (the thesis: yes).",
    ])


def _energy_section(table: list[dict[str, Any]], verdicts: dict[str, Any], duration: float) -> str:
    columns = ["event", "axle", "damper_J passive", "damper_J quarter unlimited", "damper_J quarter limited",
               "saved_J quarter", "actuator_positive_J quarter limited", "net_cost_J quarter",
               "damper_J half unlimited", "damper_J half limited", "saved_J half",
               "actuator_positive_J half limited", "net_cost_J half"]
    totals = {k: v for k, v in verdicts.items() if not isinstance(v, bool)}
    return "\n".join([
        "## 3c. Energy with realistic limits (chapter 7, Tables 7.2, 7.3)",
        "",
        f"Damper energy dissipated in each event of the custom road (J; the thesis's \"hp\" in Tables 7.2/7.3 are "
        f"read here as energies: divide by 745.7 for hp·s), cargo 0, {duration:g} s, nonlinear mode. Limited: "
        "±70 kN and 40/75 hp; unlimited runs stop before the ramp (see mjsusp.experiments.energy_study). Saved = "
        "passive − limited; net cost = actuator work − saved (positive: active spends more than it saves).",
        "",
        ex.markdown_table(table, columns),
        "",
        "Totals over the events:",
        "",
        ex.markdown_table([totals]),
        "",
        f"* \"Active suspension is energy-efficient\" (damper energy saved exceeds the actuator's work): "
        f"**{verdicts['active_costs_less_than_it_saves']}**. Active control saves damper energy over the events: "
        f"{verdicts['active_saves_damper_energy']}.",
        f"* \"Half-car control saves more than quarter-car\": **{verdicts['half_saves_more_than_quarter']}**.",
        "* The thesis counts the actuator's budget (25 % of the engine) as free; here the actuator's work is a "
        "cost. The bushings of Figure 7.9 are part of the complex model (not yet built).",
    ])


def reproduce(out: Path, quick: bool = False, scheduler: str | None = None, progress: bool | None = None) -> Path:
    """Run every experiment into ``out`` and write ``out/report.md``; return its path."""
    out.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    if quick:
        gain = dict(duration=20.0, cargos=(0.0, 18000.0), variants=("physical",),
                    scenarios=(("quarter", "ride_quality"), ("half", "ride_quality")))
        ride = dict(duration=40.0, cargos=(0.0, 18000.0))
        energy_duration = 40.0
    else:
        gain = dict(duration=180.0, cargos=CARGOS)
        ride = dict(duration=120.0, cargos=CARGOS)
        energy_duration = 120.0
    gain_rows = ex.gain_set_study(out / "gain_set_study", scheduler=scheduler, progress=progress, **gain)
    ride_rows = ex.ride_indices_study(out, progress=progress, **ride)
    energy_rows, results = ex.energy_study(out, duration=energy_duration, progress=progress)
    figures = ex.event_figures(results, out / "figures")
    sections = [
        "# mjsusp: the thesis's study, reproduced" + (" (quick)" if quick else ""),
        "Made by `mjsusp reproduce" + (" --quick" if quick else "") + f"` in {time.perf_counter() - started:.0f} s. "
        "Tables are also in the CSV files beside this report.",
        _gain_tables(),
        _gain_study_section(gain_rows, gain["duration"]),
        _ride_section(ride_rows, ride["duration"]),
        _energy_section(energy_rows, ex.energy_verdicts(energy_rows), energy_duration),
        "## 3d. Figures: passive against active ride quality (half car, limited), custom road events\n\n"
        + "\n".join(f"![{p.stem}]({p.relative_to(out)})" for p in figures),
        _errata(),
    ]
    path = out / "report.md"
    ex.write_report(path, sections)
    return path
