"""report.md's sections of the thesis's experiments, 3a to 3f (at constant speed and in the complex model), and its
fixed parts: the thesis's gain tables and errata. Each section is Markdown made from its study's rows
(:mod:`mjsusp.study.experiments`); the study registry (:mod:`mjsusp.study.registry`) runs a study and its section.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from mjsusp.design.errata import ERRATA
from mjsusp.design.gain_table import gain_table
from mjsusp.design.thesis_tables import TABLES
from mjsusp.model.vehicle import Vehicle
from mjsusp.study import experiments as ex


def gain_tables() -> str:
    """The thesis's printed gain tables beside ours (thesis variant): Markdown, a code block a table."""
    lines = ["## Gain tables (thesis variant, computed [printed]; ≠ marks a cell that does not reproduce)", ""]
    for table in TABLES:
        _, text = gain_table(table.approach, table.weights, "thesis")
        lines += ["```", text, "```", ""]
    return "\n".join(lines)


def errata() -> str:
    """The thesis's errata and how the package handles each: a Markdown section with one table."""
    rows = [
        {"erratum": e.key, "where": e.where, "printed": e.printed, "correct": e.correct, "handling": e.handling}
        for e in ERRATA
    ]
    return "## Errata of the thesis and how the package handles them\n\n" + ex.markdown_table(rows)


def _pivot(table: list[dict[str, Any]], variant: str, approach: str, weights: str) -> str:
    """EI_R (hp²·s) as Tables 5.4/6.3 lay it out: a row per truck model, a column per gain set; [printed]."""
    rows = [r for r in table if (r["variant"], r["approach"], r["weights"]) == (variant, approach, weights)]
    models = sorted({r["model_cargo"] for r in rows})
    gains = sorted({r["gains_cargo"] for r in rows})
    lines = [
        "| model (cargo) | " + " | ".join(f"G{i + 1} ({g:g} kg)" for i, g in enumerate(gains)) + " |",
        "|" + "---|" * (len(gains) + 1),
    ]
    for number, model in enumerate(models, start=1):
        cells = []
        for gain in gains:
            (row,) = [r for r in rows if r["model_cargo"] == model and r["gains_cargo"] == gain]
            printed = f" [{row['EI_R_printed_hp2s']:.4f}]" if row["EI_R_printed_hp2s"] is not None else ""
            cells.append(f"{row['EI_R_hp2s']:,.0f}{printed}")
        lines.append(f"| #{number} ({model:g} kg) | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def gain_set_section(table: list[dict[str, Any]], duration: float) -> str:
    """Section 3a, the gain-set study (§5.6.1, §6.5.1; Tables 5.4, 6.3).

    Parameters
    ----------
    table : list of dict
        The study's rows (:func:`mjsusp.study.constant_speed.gain_set_study`): energy indices EI_F and EI_R in
        hp²·s, by variant, approach, weights, model cargo and gains' cargo (kg).
    duration : float
        Each run's length, s.
    """
    verdicts = ex.gain_set_verdicts(table)
    pivots = []
    for variant, approach, weights in sorted({(r["variant"], r["approach"], r["weights"]) for r in table}):
        number = {"quarter": "5.4", "half": "6.3"}[approach] if weights == "ride_quality" else None
        title = f"EI_R, {approach} car, {weights}, {variant} variant" + (
            f" (Table {number}: ours [printed])" if number else ""
        )
        pivots += [f"**{title}**", "", _pivot(table, variant, approach, weights), ""]
    holds = [v for v in verdicts if v["max_cargo_gains_best"]]
    gains_cargos = ", ".join(f"{c:g}" for c in sorted({r["gains_cargo"] for r in table}))
    lines = [
        "## 3a. Gain-set study (§5.6.1, §6.5.1; Tables 5.4, 6.3)",
        "",
        f"Five truck models × five gain sets (designed at {gains_cargos} kg), "
        f"{duration:g} s on the rough road at 20 m/s, linear mode. EI = ∫P² dt, P = actuator force × suspension "
        "velocity, in hp²·s; the performance index J is the design's own cost at the run's end.",
        "",
        *pivots,
        "Every run (EI_F, EI_R, J):",
        "",
        ex.markdown_table(
            [
                {"scenario": f"{r['approach']}, {r['weights']}, {r['variant']}"}
                | {k: v for k, v in r.items() if k not in ("approach", "weights", "variant")}
                for r in table
            ],
            keys=("scenario",),
        ),
        "",
        "Which gain set gives the lowest energy index, per model:",
        "",
        ex.markdown_table(verdicts),
        "",
        f'**Verdict** on "the gain set designed at maximum cargo is the most energy-efficient for every model": it '
        f"holds in {len(holds)} of {len(verdicts)} model/scenario/variant cases.",
        "Our energy indices are far larger than the printed ones: the thesis does not give its rough road's "
        "amplitude; ours is calibrated to ~1.5 m/s² RMS heave acceleration of the empty passive truck "
        "(`scripts/calibrate_rough_road.py`). The ranking, not the magnitude, is what the claim is about.",
    ]
    return "\n".join(lines)


def ride_section(table: list[dict[str, Any]], duration: float) -> str:
    """Section 3b, the ride indices of Table 6.5 (ZI in m²/s³, TI in rad²/s³) from the study's rows
    (:func:`mjsusp.study.constant_speed.ride_indices_study`), each run ``duration`` s long."""
    crossover = ex.ride_index_crossover(table)
    return "\n".join(
        [
            "## 3b. Ride indices (Table 6.5)",
            "",
            f"ZI = ∫z̈cg² dt, TI = ∫θ̈² dt, {duration:g} s on the custom road at 20 m/s, limited mode (constant "
            "speed, lift-off, ±70 kN, 40/75 hp); gains designed at 18 t. (In the complex model, with the CG 0.6 m "
            "above the hubs, the quarter-car ride-quality gains cannot hold the truck up in pitch at any cargo, nor "
            "the half-car ones at 18 t: see `mjsusp.design.pitch_stability.pitch_stability`.)",
            "",
            ex.markdown_table(table),
            "",
            "Half-car control has the lower TI at "
            + (
                ", ".join(f"{m:g}" for m in crossover["TI_half_better_at"]) + " kg"
                if crossover["TI_half_better_at"]
                else "no cargo mass"
            )
            + " (the thesis: above ~9000 kg); quarter-car control has the lower ZI at every cargo: "
            f"{crossover['ZI_quarter_better_everywhere']} (the thesis: yes).",
        ]
    )


def _captioned_tables(
    table: list[dict[str, Any]], keys: Sequence[str], groups: Sequence[tuple[str, Sequence[str]]]
) -> list[str]:
    """A table a group of columns, each under its caption and led by the ``keys`` (which name a row)."""
    lines: list[str] = []
    for caption, columns in groups:
        lines += [f"*{caption}*", "", ex.markdown_table(table, [*keys, *columns], keys=keys), ""]
    return lines


def _supply_note() -> str:
    """Which efficiencies the actuators' supply was counted with (the studies run the thesis's truck)."""
    actuator = Vehicle().actuator
    return (
        f"*Drawn* is what the actuators took from their supply, at motoring efficiency "
        f"{actuator.motoring_efficiency:g} and regenerating efficiency {actuator.regenerating_efficiency:g} (the "
        "vehicle file's `[actuator]`; `mjsusp/model/vehicle.py` gives their sources), less what it got back "
        "(*regenerated*); each step's power counts by its own sign."
    )


def energy_section(table: list[dict[str, Any]], verdicts: dict[str, Any], duration: float) -> str:
    """Section 3c, energy with realistic limits (chapter 7): the energy study's rows by event and axle (J), its
    ``verdicts`` (:func:`mjsusp.study.constant_speed.energy_verdicts`), runs ``duration`` s long."""
    groups = [
        (
            "Damper energy (J)",
            [
                "damper_J passive",
                "damper_J quarter unlimited",
                "damper_J quarter limited",
                "damper_J half unlimited",
                "damper_J half limited",
            ],
        ),
        (
            "Saved, actuator work and net cost, limited (J)",
            [
                "saved_J quarter",
                "actuator_positive_J quarter limited",
                "net_cost_J quarter",
                "saved_J half",
                "actuator_positive_J half limited",
                "net_cost_J half",
            ],
        ),
        (
            "Drawn from the actuators' supply and net cost with it, limited (J)",
            [
                "actuator_drawn_J quarter limited",
                "net_cost_drawn_J quarter",
                "actuator_drawn_J half limited",
                "net_cost_drawn_J half",
                "recoverable_J passive",
            ],
        ),
    ]
    totals = {k: v for k, v in verdicts.items() if not isinstance(v, bool)}
    supply = []
    if "active_draws_less_than_it_saves" in verdicts:
        supply = [
            "* Counting what the actuators draw from their supply in place of their positive work, active control "
            f"costs less than it saves: **{verdicts['active_draws_less_than_it_saves']}**."
        ]
    return "\n".join(
        [
            "## 3c. Energy with realistic limits (chapter 7, Tables 7.2, 7.3)",
            "",
            f'Damper energy dissipated in each event of the custom road (J; the thesis\'s "hp" in Tables 7.2/7.3 are '
            f"read here as energies: divide by 745.7 for hp·s), cargo 0, {duration:g} s, limited mode "
            "(constant speed). "
            "Limited: "
            "±70 kN and 40/75 hp; unlimited runs stop before the ramp (see mjsusp.study.experiments.energy_study). "
            "Saved = "
            "passive − limited; net cost = actuator work − saved (positive: active spends more than it saves). "
            + _supply_note()
            + " Net cost with it = drawn − saved; *recoverable* = what regenerative dampers of the same "
            "regenerating efficiency would give back on the passive truck. Per event these come from the trace's "
            "power at 100 Hz, like the actuator work.",
            "",
            *_captioned_tables(table, ("event", "axle"), groups),
            "Totals over the events:",
            "",
            ex.transposed_table(totals, "quantity", "total (J)"),
            "",
            f'* "Active suspension is energy-efficient" (damper energy saved exceeds the actuator\'s work): '
            f"**{verdicts['active_costs_less_than_it_saves']}**. Active control saves damper energy over the events: "
            f"{verdicts['active_saves_damper_energy']}.",
            f'* "Half-car control saves more than quarter-car": **{verdicts["half_saves_more_than_quarter"]}**.',
            *supply,
            "* The thesis counts the actuator's budget (25 % of the engine) as free; here the actuator's work is a "
            "cost. The bushings of Figure 7.9 are part of the complex model; section 3e follows the energy from the "
            "engine in it.",
        ]
    )


def speed_drop_section(table: list[dict[str, Any]], duration: float, out: Path) -> str:
    """Section 3e, the forward-speed drop in the complex model: the study's rows (speeds m/s, energies J/km), runs
    ``duration`` s long, its figure linked relative to the report's folder ``out``."""
    held = [r for r in table if r["drive"] == "throttle held" and r["road"] != "flat"]
    cruise = [r for r in table if r["drive"] == "cruise" and r["road"] != "flat"]
    passive = next(r for r in held if r["controller"] == "passive")
    less = [r["controller"] for r in held if r["controller"] != "passive" and r["speed_drop"] < passive["speed_drop"]]
    groups = [
        ("Speed and the engine's torque", ["engine_torque_Nm", "speed_end", "speed_drop", "balance_residual"]),
        (
            "Engine and actuators (J/km)",
            [
                "engine_J_per_km",
                "extra_engine_J_per_km",
                "actuator_positive_J_per_km",
                "extra_engine_and_actuators_J_per_km",
            ],
        ),
        (
            "The actuators' supply (J/km)",
            [
                "actuator_drawn_J_per_km",
                "actuator_regenerated_J_per_km",
                "engine_and_supply_J_per_km",
                "extra_engine_and_supply_J_per_km",
            ],
        ),
        (
            "Where the energy goes (J/km)",
            ["dampers_J_per_km", "tire_dampers_J_per_km", "drag_J_per_km", "rolling_J_per_km", "slip_J_per_km"],
        ),
    ]
    with_supply = all("extra_engine_and_supply_J_per_km" in r for r in cruise)
    lines = [
        "## 3e. Forward-speed drop on the rough road (§1.7, §2.9), complex model",
        "",
        f"Cargo 0, {duration:g} s from 20 m/s, nonlinear mode (engine, gearbox, cruise control, tire slip, drag, "
        "rolling resistance, bushings, limits). *Throttle held*: the engine torque that keeps 20 m/s on the flat "
        "road, held; *cruise*: the PD cruise control holds 20 m/s and the engine pays for the road. Speed drop = "
        "end speed on the flat road − on the rough road (same drive). Energies per km of road; the actuators' "
        "positive work is counted as drawn from the engine with nothing regenerated. The balance residual is "
        "the energy ledger's, as a fraction of the run's largest energy flow (at least 1 J). "
        + _supply_note()
        + " *Engine + supply* counts it in place of the positive work.",
        "",
        *_captioned_tables(table, ("controller", "road", "drive"), groups),
        f"![speed drop]({(out / 'speed_drop' / 'speed_drop.png').relative_to(out)})",
        "",
        f'* "A truck with active suspension loses less speed on a rough road" (Efatpenah, §2.9): '
        f"**{bool(less)}**" + (f" for {', '.join(less)}" if less else "") + ". With the throttle held the passive "
        f"truck loses {passive['speed_drop']:.3g} m/s; "
        + ", ".join(f"{r['controller']} {r['speed_drop']:.3g} m/s" for r in held if r["controller"] != "passive")
        + ".",
        "* Under cruise control the rough road costs the engine "
        + ", ".join(f"{r['controller']} {r['extra_engine_J_per_km'] / 1e3:,.0f} kJ/km" for r in cruise)
        + " more than the flat road; with the actuators' positive work, "
        + ", ".join(f"{r['controller']} {r['extra_engine_and_actuators_J_per_km'] / 1e3:,.0f} kJ/km" for r in cruise)
        + (
            "; with what the supply drew, "
            + ", ".join(f"{r['controller']} {r['extra_engine_and_supply_J_per_km'] / 1e3:,.0f} kJ/km" for r in cruise)
            if with_supply
            else ""
        )
        + ".",
        "* The speed is lost where the road takes energy: the tire's normal force leans back on every rising "
        "slope. Suspension dampers per km under cruise: "
        + ", ".join(f"{r['controller']} {r['dampers_J_per_km'] / 1e3:,.0f} kJ/km" for r in cruise)
        + ".",
    ]
    return "\n".join(lines)


def drive_energy_section(table: list[dict[str, Any]], out: Path) -> str:
    """Section 3f, chapter 7 in the complex model: the engine's and the actuators' energy by event (J), its figures
    linked relative to the report's folder ``out``."""
    controllers = list(dict.fromkeys(r["controller"] for r in table))
    active = [c for c in controllers if c != "passive"]
    totals = {c: sum(r["engine_and_actuators_J"] for r in table if r["controller"] == c) for c in controllers}
    with_supply = all("engine_and_supply_J" in r for r in table)
    supply_totals = {
        c: sum(r["engine_and_supply_J"] for r in table if r["controller"] == c) if with_supply else None
        for c in controllers
    }
    saving = {c: [r["event"] for r in table if r["controller"] == c and r["extra_vs_passive_J"] < 0] for c in active}
    groups = [
        (
            "Engine and actuators (J), lowest speed (m/s)",
            [
                "window_m",
                "engine_J",
                "actuator_positive_J",
                "engine_and_actuators_J",
                "extra_vs_passive_J",
                "speed_min",
            ],
        ),
        (
            "The actuators' supply (J)",
            ["actuator_drawn_J", "actuator_regenerated_J", "engine_and_supply_J", "extra_vs_passive_supply_J"],
        ),
        (
            "Where the energy went (J)",
            ["drag_J", "rolling_J", "slip_J", "dampers_J", "tire dampers_J", "stored_J"],
        ),
    ]
    return "\n".join(
        [
            "## 3f. Chapter 7 in the complex model: the engine pays for everything",
            "",
            "Cargo 0, cruise control at 20 m/s over the whole custom road, nonlinear mode (bushings, ±70 kN, "
            "40/75 hp). "
            "Each event's window runs from the front wheel reaching it to the rear wheel 80 m past it; energies (J) "
            "are differences of the trace's `work_*` columns, integrated at every physics step. *Stored* is what "
            "the engine and actuators gave and was not lost (height on the ramp, speed); *extra vs passive* counts "
            "the actuators' positive work as drawn from the engine. "
            + _supply_note()
            + " *Engine + supply* and *extra vs passive supply* count it in place of the positive work.",
            "",
            *_captioned_tables(table, ("event", "controller"), groups),
            f"![engine energy by event]({(out / 'drive_energy' / 'drive_energy_by_event.png').relative_to(out)})",
            "",
            "Speed and gear along the road (the loaded passive truck added: the ramp is what slows it):",
            "",
            f"![speed along the custom road]({(out / 'drive_energy' / 'custom_road_speed.png').relative_to(out)})",
            "",
            "* Engine and actuators over the five events: "
            + ", ".join(f"{c} {totals[c] / 1e6:.3f} MJ" for c in controllers)
            + (
                "; engine and supply: " + ", ".join(f"{c} {supply_totals[c] / 1e6:.3f} MJ" for c in controllers)
                if with_supply
                else ""
            )
            + ".",
            *[
                f"* {c} spends less than the passive truck in: {', '.join(saving[c]) if saving[c] else 'no event'}."
                for c in active
            ],
        ]
    )


def figures_section(figures: list[Path], out: Path) -> str:
    """Section 3d: the event figures (PNG files), linked relative to the report's folder ``out``."""
    return (
        "## 3d. Figures: passive against active ride quality (half car, limited), custom road events\n\n"
        "The body's heave and pitch, and at each axle the tire's deflection and the damper's and the actuator's "
        "power; the passive truck is the thick pale line under the active one.\n\n"
        + "\n".join(f"![{p.stem}]({p.relative_to(out)})" for p in figures)
    )
