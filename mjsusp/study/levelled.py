"""Table 6.5 and chapter 7 asked again of the truck as it drives: the levelled designs in the complex model.

The thesis answers its ride and energy questions at constant speed, and in the complex model (``nonlinear``: the CG
0.6 m above the hubs, the drive's own forces, a 7 % ramp) its ride-quality designs cannot hold the truck up in
pitch. The levelled designs (``controllers/*_levelled.toml``: the same weights on the driving plant, integral
action, gains scheduled on the sensed cargo) can, so the questions can be put to the truck as it drives:

* :func:`levelled_study` runs passive, ``ride_quality_quarter_levelled`` and ``ride_quality_half_levelled`` at each
  cargo on the custom road under cruise control at 20 m/s (one batch, :func:`mjsusp.sim.rollout.simulate_many`), each
  long enough to cover the stretch of road the constant-speed run of ``duration`` s covers (the truck slows on the
  ramp), and returns:
* the ride indices ZI = ∫z̈cg² dt and TI = ∫θ̈² dt over that stretch (Table 6.5;
  :func:`mjsusp.analysis.metrics.ride_indices`);
* chapter 7's damper energy per event and axle at ``energy_cargo`` (Tables 7.2/7.3): each axle's window runs from
  its wheel reaching the event to the wheel ``EVENT_SETTLE_DISTANCE`` m past its end (the constant-speed study's
  windows, in distance); energy saved against passive, the actuators' positive work and the net cost, all from
  the trace's ``work_*`` columns (every physics step);
* the engine's energy per event (the engine pays for everything): the drive-energy study's windows and columns.

:func:`levelled_section` writes report.md's section, beside the constant-speed values (the thesis's designs in
``limited`` mode) and the thesis's printed Table 6.5, each verdict restated for the truck as it drives.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from mjsusp.analysis import metrics
from mjsusp.core.progress import section
from mjsusp.design.thesis_tables import CARGOS
from mjsusp.model.road import custom_events
from mjsusp.sim.rollout import RunResult, RunSpec, simulate_many
from mjsusp.study import SPEED
from mjsusp.study.complex_model import EVENT_SETTLE_DISTANCE, _wheel_positions
from mjsusp.study.constant_speed import PRINTED_RIDE_INDICES, ride_index_crossover
from mjsusp.study.sweep import write_results
from mjsusp.study.tables import markdown_table

#: approach → (levelled design, the thesis's design it levels)
DESIGNS = {
    "passive": ("passive", "passive"),
    "quarter": ("ride_quality_quarter_levelled", "ride_quality_quarter"),
    "half": ("ride_quality_half_levelled", "ride_quality_half"),
}
#: The complex model's runs take this much longer than the constant-speed ones, to cover the same road (the loaded
#: truck falls to 12 m/s on the ramp: 2 247 m in 125 s at 18 t, measured).
DURATION_MARGIN = 1.15


def levelled_study(
    out: Path,
    duration: float = 120.0,
    cargos: Sequence[float] = CARGOS,
    energy_cargo: float = 0.0,
    progress: bool | None = None,
) -> tuple[list[dict[str, Any]], list[dict[str, Any]], list[dict[str, Any]], dict[tuple[str, float], RunResult]]:
    """Ride indices, damper energy by event and engine energy by event of the levelled designs (module docstring).

    Returns the three tables (lists of dict rows; also written as CSV into ``out``) and the runs by (approach,
    cargo).
    """
    cargos = tuple(float(c) for c in cargos)
    if energy_cargo not in cargos:
        cargos += (float(energy_cargo),)
    stretch = SPEED * duration  # m the CG travels in the constant-speed run
    driving = math.ceil(duration * DURATION_MARGIN)
    keys = [(approach, cargo) for approach in DESIGNS for cargo in cargos]
    specs = [RunSpec(controller=DESIGNS[a][0], cargo=m, road="custom", speed=SPEED, duration=driving) for a, m in keys]
    with section(f"{len(specs)} runs together: passive and levelled ride quality, custom road, cruise ({driving} s)"):
        results = dict(zip(keys, simulate_many(specs, progress=progress)))
    ride = [_ride_row(approach, cargo, results[(approach, cargo)], stretch) for approach, cargo in keys]
    energy = _energy_rows({a: results[(a, energy_cargo)] for a in DESIGNS}, stretch)
    engine = _engine_rows({a: results[(a, energy_cargo)] for a in DESIGNS}, stretch)
    out.mkdir(parents=True, exist_ok=True)
    write_results(ride, out / "ride_indices_driving.csv")
    write_results(energy, out / "energy_by_event_driving.csv")
    write_results(engine, out / "engine_by_event_driving.csv")
    return ride, energy, engine, results


def _ride_row(approach: str, cargo: float, result: RunResult, stretch: float) -> dict[str, Any]:
    keep = result.column("x") <= stretch
    if result.column("x")[-1] < stretch - 1.0:
        raise RuntimeError(f"{DESIGNS[approach][0]} at {cargo:g} kg covered {result.column('x')[-1]:.0f} m only")
    zi, ti = metrics.ride_indices({name: result.column(name)[keep] for name in ("t", "zddot_cg", "thetaddot")})
    law = result.summary["law"]
    return {
        "approach": approach,
        "controller": DESIGNS[approach][0],
        "cargo": cargo,
        "ZI": zi,
        "TI": ti,
        "cargo_sensed": law["cargo_estimated"],
        "stable": result.summary["driving"]["pitch_stability"]["stable"],
        "time_s": float(result.column("t")[keep][-1]),
    }


def _window(wheel: np.ndarray, start: float, end: float) -> tuple[int, int] | None:
    """The rows from ``wheel`` reaching ``start`` to its passing ``end``; None where the run stops before."""
    if wheel[-1] < end:
        return None
    return int(np.searchsorted(wheel, start)), int(np.searchsorted(wheel, end))


def _spent(result: RunResult, window: tuple[int, int], *names: str) -> float:
    first, last = window
    return float(sum(result.column(f"work_{n}")[last] - result.column(f"work_{n}")[first] for n in names))


def _energy_rows(results: dict[str, RunResult], stretch: float) -> list[dict[str, Any]]:
    """Damper energy per event and axle (Tables 7.2/7.3), saved against passive, actuator work, net cost."""
    table = []
    for event, (start, end) in custom_events().items():
        for side, axle in (("f", "front"), ("r", "rear")):
            windows = {}
            for approach, result in results.items():
                front, rear = _wheel_positions(result)
                wheel = front if side == "f" else rear
                travelled = wheel - wheel[0]
                window = _window(wheel, start, end + EVENT_SETTLE_DISTANCE)
                windows[approach] = window if window and travelled[window[1]] <= stretch + 1.0 else None
            if any(window is None for window in windows.values()):
                continue
            row: dict[str, Any] = {"event": event, "axle": axle}
            for approach, result in results.items():
                row[f"damper_J {approach}"] = _spent(result, windows[approach], f"damper_{side}")
            for approach in ("quarter", "half"):
                result = results[approach]
                row[f"actuator_positive_J {approach}"] = _spent(result, windows[approach], f"actuator_positive_{side}")
                row[f"saved_J {approach}"] = row["damper_J passive"] - row[f"damper_J {approach}"]
                row[f"net_cost_J {approach}"] = metrics.net_energy_cost(
                    row[f"actuator_positive_J {approach}"], row[f"damper_J {approach}"], row["damper_J passive"]
                )
            table.append(row)
    return table


def _engine_rows(results: dict[str, RunResult], stretch: float) -> list[dict[str, Any]]:
    """The engine's and the actuators' energy per event: from the front wheel reaching it to the rear wheel
    ``EVENT_SETTLE_DISTANCE`` past it (:func:`mjsusp.study.complex_model.drive_energy_study`'s windows)."""
    table = []
    for event, (start, end) in custom_events().items():
        rows = []
        for approach, result in results.items():
            front, rear = _wheel_positions(result)
            window = _window(rear, start, end + EVENT_SETTLE_DISTANCE)
            if window is None or rear[window[1]] - rear[0] > stretch + 1.0:
                break
            window = (int(np.searchsorted(front, start)), window[1])
            engine = _spent(result, window, "engine")
            positive = _spent(result, window, "actuator_positive_f", "actuator_positive_r")
            rows.append(
                {
                    "event": event,
                    "controller": DESIGNS[approach][0],
                    "engine_J": engine,
                    "actuator_positive_J": positive,
                    "engine_and_actuators_J": engine + positive,
                    "dampers_J": _spent(result, window, "damper_f", "damper_r"),
                    "speed_min": float(np.min(result.column("speed")[window[0] : window[1] + 1])),
                }
            )
        if len(rows) == len(results):
            for row in rows:
                row["extra_vs_passive_J"] = row["engine_and_actuators_J"] - rows[0]["engine_and_actuators_J"]
            table += rows
    return table


# ------------------------------------------------------------------------------------------------ verdicts


def _ride_verdict(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """:func:`mjsusp.study.constant_speed.ride_index_crossover` on rows named by the thesis's designs."""
    renamed = [
        {"controller": DESIGNS[r["approach"]][1], "cargo": r["cargo"], "ZI": r["ZI"], "TI": r["TI"]} for r in rows
    ]
    return ride_index_crossover(renamed)


def energy_totals(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Totals over the events (J) and the thesis's two energy claims, for the levelled designs as they drive."""
    keys = [k for k in rows[0] if k.startswith(("damper_J", "actuator_positive_J", "saved_J", "net_cost_J"))]
    total = {k: float(sum(r[k] for r in rows)) for k in keys}
    return total | {
        "active_saves_damper_energy": all(total[f"saved_J {a}"] > 0 for a in ("quarter", "half")),
        "active_costs_less_than_it_saves": all(total[f"net_cost_J {a}"] < 0 for a in ("quarter", "half")),
        "half_saves_more_than_quarter": total["saved_J half"] > total["saved_J quarter"],
    }


def _span(values: Sequence[float]) -> str:
    low, high = f"{min(values):.0f}", f"{max(values):.0f}"
    return low if low == high else f"{low}–{high}"


def _cargos(values: Sequence[float]) -> str:
    return ", ".join(f"{m:g}" for m in values) + " kg" if values else "no cargo mass"


# ------------------------------------------------------------------------------------------------ the section


def levelled_section(
    ride: list[dict[str, Any]],
    energy: list[dict[str, Any]],
    engine: list[dict[str, Any]],
    constant_ride: list[dict[str, Any]],
    constant_energy: list[dict[str, Any]],
    duration: float,
) -> str:
    """report.md's section: the levelled designs in the complex model beside the constant-speed values (the
    thesis's designs, ``limited`` mode: ``constant_ride`` from :func:`~mjsusp.study.constant_speed.
    ride_indices_study`, ``constant_energy`` from :func:`~mjsusp.study.constant_speed.energy_study`) and Table
    6.5 as printed."""
    by = {(r["controller"], r["cargo"]): r for r in constant_ride}
    table = []
    for row in ride:
        thesis = by.get((DESIGNS[row["approach"]][1], row["cargo"]), {})
        printed = PRINTED_RIDE_INDICES["ZI"][DESIGNS[row["approach"]][1]]
        column = CARGOS.index(row["cargo"]) if row["cargo"] in CARGOS and duration == 120.0 else None
        table.append(
            {
                "controller": row["controller"],
                "cargo": row["cargo"],
                "ZI driving": row["ZI"],
                "ZI constant speed": thesis.get("ZI"),
                "ZI printed": printed[column] if column is not None else None,
                "TI driving": row["TI"],
                "TI constant speed": thesis.get("TI"),
                "TI printed": PRINTED_RIDE_INDICES["TI"][DESIGNS[row["approach"]][1]][column]
                if column is not None
                else None,
            }
        )
    driving, constant = _ride_verdict(ride), ride_index_crossover(constant_ride)
    lines = [
        "## 3g. Table 6.5 and chapter 7 for the truck as it drives: the levelled designs, complex model",
        "",
        "The thesis's questions again in the complex model (nonlinear mode: the CG 0.6 m above the hubs, engine, "
        "cruise control at 20 m/s, tire slip, drag, bushings, ±70 kN and 40/75 hp), where its ride-quality designs "
        "cannot hold the truck up in pitch (3b). The levelled designs keep the thesis's weights on the plant as it "
        "drives, with integral action on both deflections and gains scheduled on the cargo the truck senses at rest "
        "(`controllers/*_levelled.toml`, README). *Constant speed* is the thesis's design of the same weights in "
        "limited mode (3b, 3c); *printed* is Table 6.5. The indices integrate over the same stretch of road as the "
        f"constant-speed runs' {duration:g} s ({SPEED * duration:,.0f} m), which the driving truck covers in "
        f"{_span([r['time_s'] for r in ride])} s (it slows on the ramp).",
        "",
        markdown_table(table, keys=("controller",)),
        "",
        f"* Half-car control has the lower TI at {_cargos(driving['TI_half_better_at'])} as the truck drives "
        f"(constant speed: {_cargos(constant['TI_half_better_at'])}; the thesis: above ~9000 kg).",
        "* Quarter-car control has the lower ZI at every cargo as the truck drives: "
        f"**{driving['ZI_quarter_better_everywhere']}** (constant speed: {constant['ZI_quarter_better_everywhere']}; "
        "the thesis: yes).",
        "* Every levelled run holds the truck up in pitch (`driving.pitch_stability`): "
        f"**{all(r['stable'] for r in ride)}**; the cargo each sensed: "
        + ", ".join(f"{r['cargo_sensed']:,.0f}" for r in ride if r["approach"] == "half")
        + " kg (of "
        + ", ".join(f"{r['cargo']:,.0f}" for r in ride if r["approach"] == "half")
        + ").",
    ]
    if energy and engine:
        lines += _energy_lines(energy, engine, constant_energy)
    return "\n".join(lines)


def _energy_lines(
    energy: list[dict[str, Any]], engine: list[dict[str, Any]], constant_energy: list[dict[str, Any]]
) -> list[str]:
    totals = energy_totals(energy)
    constant = {(r["event"], r["axle"]): r for r in constant_energy}
    events = {(r["event"], r["axle"]) for r in energy}
    beside = [r for key, r in constant.items() if key in events]
    # 3c's rows, named as ours: its limited runs are the thesis's designs with the levelled designs' limits
    renamed = [{k.removesuffix(" limited"): v for k, v in r.items() if not k.endswith("unlimited")} for r in beside]
    constant_totals = energy_totals(renamed) if renamed and len(beside) == len(events) else {}
    damper = [
        {"event": r["event"], "axle": r["axle"]}
        | {f"{a} driving": r[f"damper_J {a}"] for a in DESIGNS}
        | {
            f"{a} constant speed": constant.get((r["event"], r["axle"]), {}).get(
                "damper_J passive" if a == "passive" else f"damper_J {a} limited"
            )
            for a in DESIGNS
        }
        for r in energy
    ]
    costs = [
        {"event": r["event"], "axle": r["axle"]}
        | {
            f"{label} {a}": r[f"{key} {a}"]
            for a in ("quarter", "half")
            for label, key in (("saved", "saved_J"), ("actuator", "actuator_positive_J"), ("net cost", "net_cost_J"))
        }
        for r in energy
    ]
    names = ["damper_J passive"] + [
        f"{key} {a}"
        for key in ("damper_J", "saved_J", "actuator_positive_J", "net_cost_J")
        for a in ("quarter", "half")
    ]
    side_by_side = [
        {"quantity": name, "driving (J)": totals[name], "constant speed (J)": constant_totals.get(name)}
        for name in names
    ]
    active = [c for c in dict.fromkeys(r["controller"] for r in engine) if c != "passive"]
    spend = {c: sum(r["engine_and_actuators_J"] for r in engine if r["controller"] == c) for c in ["passive", *active]}
    cheaper = {c: [r["event"] for r in engine if r["controller"] == c and r["extra_vs_passive_J"] < 0] for c in active}
    claims = (
        ('"Active suspension is energy-efficient" (damper energy saved exceeds the actuators\' work)',
         "active_costs_less_than_it_saves"),
        ("Active control saves damper energy over the events", "active_saves_damper_energy"),
        ('"Half-car control saves more than quarter-car"', "half_saves_more_than_quarter"),
    )  # fmt: skip
    return [
        "",
        "**Chapter 7 as the truck drives** (empty truck, as 3c). Damper energy per event and axle (J), each axle's "
        f"window from its wheel reaching the event to {EVENT_SETTLE_DISTANCE:g} m past it, from the trace's "
        "`work_*` columns; beside it the constant-speed values of 3c (over the same events, in time windows):",
        "",
        markdown_table(damper, keys=("event", "axle")),
        "",
        "Saved against passive, the actuators' positive work and the net cost (actuator work − saved), as the "
        "truck drives (J):",
        "",
        markdown_table(costs, keys=("event", "axle")),
        "",
        "Totals over these events:",
        "",
        markdown_table(side_by_side, keys=("quantity",)),
        "",
        *[
            f"* {claim}: **{totals[key]}** as the truck drives (constant speed: "
            f"{constant_totals.get(key, 'not run over these events')})."
            for claim, key in claims
        ],
        "",
        "The engine pays for everything (cruise control; windows from the front wheel reaching each event to the "
        f"rear wheel {EVENT_SETTLE_DISTANCE:g} m past it; the actuators' positive work counted as drawn from the "
        "engine):",
        "",
        markdown_table(engine, keys=("event", "controller")),
        "",
        "* Engine and actuators over these events: "
        + ", ".join(f"{c} {v / 1e6:.3f} MJ" for c, v in spend.items())
        + ".",
        *[f"* {c} costs the engine less than passive in: {', '.join(cheaper[c]) or 'no event'}." for c in active],
    ]


# ------------------------------------------------------------------------------------------------ the figure


def deflection_figure(thesis: RunResult, levelled: RunResult, path: Path) -> Path:
    """Suspension deflection along the custom road, front and rear: a thesis design against its levelled design
    (complex model), the bushings' travel marked and the events shaded (the README's ``levelled_deflection.png``)."""
    from mjsusp.study.figures import ACTIVE_STYLE, pyplot, save_figure

    plt = pyplot()
    figure, axes = plt.subplots(2, 1, figsize=(11, 6), sharex=True)
    travel = thesis.spec.vehicle.bushings
    for axis, side, limit in zip(axes, ("f", "r"), (travel.travel_front, travel.travel_rear)):
        for result, colour, width in ((thesis, "tab:red", 1.6), (levelled, "navy", 1.1)):
            position = result.spec.vehicle.loaded(result.spec.cargo).cg_to_rear + result.column("x")
            name = getattr(result.spec.controller, "name", result.spec.controller)
            axis.plot(position, 1e3 * result.column(f"susp_defl_{side}"), color=colour, label=name,
                      **(ACTIVE_STYLE | {"lw": width}))  # fmt: skip
        for bound in (-limit, limit):
            axis.axhline(1e3 * bound, color="0.4", ls="--", lw=0.8)
        axis.text(0.005, 1e3 * limit, " bushing", transform=axis.get_yaxis_transform(), va="bottom", fontsize=7)
        for event, (start, end) in custom_events().items():
            axis.axvspan(start, end, color="0.92", zorder=0)
            if side == "f":
                axis.text(0.5 * (start + end), 1.0, event.replace("_", " "), transform=axis.get_xaxis_transform(),
                          ha="center", va="bottom", fontsize=7, rotation=0 if end - start > 100 else 90)  # fmt: skip
        axis.set_ylabel(f"{'front' if side == 'f' else 'rear'} deflection (mm)")
        axis.grid(alpha=0.25)
    axes[-1].set_xlabel("CG's position along the custom road (m)")
    handles, labels = axes[0].get_legend_handles_labels()
    figure.legend(handles, labels, loc="lower center", ncol=2, fontsize=8, frameon=False)
    figure.suptitle(
        f"custom road, cruise at {thesis.spec.speed:g} m/s, {thesis.spec.cargo:,.0f} kg, complex model: suspension "
        "deflection from static (+ extension)",
        fontsize=10,
        y=0.995,
    )
    figure.tight_layout(rect=(0, 0.04, 1, 0.96))
    return save_figure(figure, path)
