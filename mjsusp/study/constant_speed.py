"""The thesis's constant-speed experiments on the MuJoCo truck, with its printed numbers beside ours.

* :func:`gain_set_study` — §5.6.1/§6.5.1: five truck models (cargo 0 … 18 000 kg) × five gain sets (designed at
  those cargos), 180 s on the rough road at 20 m/s in ``linear`` mode (the thesis's linear half car): the energy
  indices EI_F, EI_R and the performance index, in the form of Tables 5.4/6.3, and the verdict on "the gain set
  designed at maximum cargo is the most energy-efficient for every model".
* :func:`ride_indices_study` — Table 6.5: ZI and TI for passive, quarter-car and half-car ride-quality control at
  the five cargo masses on the custom road (``limited`` mode: constant speed, lift-off and the design's limits).
* :func:`energy_study` — chapter 7, Tables 7.2/7.3: damper energy in each event of the custom road, passive,
  active without limits and active with ±70 kN and 40/75 hp, quarter-car and half-car; energy saved, actuator
  energy, net cost, and the verdicts on "active suspension is energy-efficient" and "half-car control saves
  more than quarter-car" (``limited`` mode).
* :func:`event_figures` — passive against active time series for each event of the custom road.

Table 6.5 and chapter 7 run at constant speed (``limited``): their event windows are times, and in the complex
model the thesis's ride-quality gains cannot hold the truck up in pitch once its CG stands 0.6 m above the
hubs (:func:`mjsusp.design.pitch_stability.pitch_stability`), so that there the bushings and force limits, not the
controller,
set the outcome.

Each returns its tables (lists of dict rows) and writes CSV and PNG files into its folder.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from mjsusp.analysis import metrics
from mjsusp.core.progress import section
from mjsusp.design.thesis_tables import CARGOS
from mjsusp.laws.designs import ControllerDesign, load_design
from mjsusp.model.road import custom_events
from mjsusp.model.vehicle import Vehicle
from mjsusp.sim.rollout import RunResult, RunSpec, simulate_many
from mjsusp.study import EVENT_SETTLE, SPEED
from mjsusp.study.figures import ACTIVE_STYLE, PASSIVE_STYLE, pyplot, save_figure
from mjsusp.study.sweep import run_sweep, write_results

#: Rear energy indices as printed (Table 5.4 quarter car, Table 6.3 half car; ride quality): [model][gain set]
PRINTED_EI_R = {
    "quarter": (
        (172.7588, 103.0163, 63.8079, 37.9467, 19.3130),
        (183.7089, 120.6653, 81.4992, 53.2877, 31.5688),
        (202.3722, 137.6571, 96.6151, 66.3597, 42.6151),
        (222.8639, 154.0624, 115.2604, 82.1805, 53.1029),
        (243.5568, 171.1507, 135.0158, 98.2340, 63.1898),
    ),
    "half": (
        (132.5266, 97.8432, 83.5307, 62.3209, 40.5487),
        (179.1505, 135.5154, 115.2154, 89.2644, 61.0051),
        (226.1540, 168.9507, 142.2645, 116.2662, 81.5970),
        (275.0482, 208.2644, 173.0115, 142.0481, 105.5562),
        (316.6096, 242.2605, 203.5465, 175.2405, 124.0254),
    ),
}
#: Table 6.5 as printed: {index: {controller: values at CARGOS}}
PRINTED_RIDE_INDICES = {
    "TI": {
        "passive": (1546.53, 169.20, 89.95, 101.43, 127.62),
        "ride_quality_quarter": (22.53, 8.68, 7.28, 8.60, 10.91),
        "ride_quality_half": (23.66, 13.82, 10.48, 8.28, 6.63),
    },
    "ZI": {
        "passive": (3446.57, 1655.29, 649.58, 591.42, 746.48),
        "ride_quality_quarter": (67.82, 27.14, 11.33, 6.5, 5.74),
        "ride_quality_half": (71.36, 34.11, 24.03, 19.51, 16.22),
    },
}


def design_at(
    approach: str, weights: str, cargo: float, variant: str = "physical", limits: bool = True
) -> ControllerDesign:
    """A design of ``approach``/``weights`` with gains designed at ``cargo`` kg (limits as the shipped ones)."""
    shipped = load_design(f"{weights}_{approach}")
    return dataclasses.replace(
        shipped,
        name=f"{weights}_{approach}@{cargo:g}"
        + ("" if variant == "physical" else f"[{variant}]")
        + ("" if limits else "[unlimited]"),
        design_cargo=float(cargo),
        variant=variant,
        force_limit=shipped.force_limit if limits else None,
        power_limits=shipped.power_limits if limits else None,
    )


# ------------------------------------------------------------------------------------------ gain-set study


def gain_set_study(
    out: Path,
    duration: float = 180.0,
    cargos: Sequence[float] = CARGOS,
    variants: Sequence[str] = ("physical", "thesis"),
    scenarios: Sequence[tuple[str, str]] = (
        ("quarter", "ride_quality"),
        ("half", "ride_quality"),
        ("quarter", "road_holding"),
        ("half", "road_holding"),
    ),
    scheduler: str | None = None,
    progress: bool | None = None,
) -> list[dict[str, Any]]:
    """EI_R, EI_F (hp²·s) and the final performance index of each model × gain set; the verdict per model."""
    specs = [
        RunSpec(
            controller=design_at(approach, weights, gains, variant),
            cargo=float(model),
            road="rough",
            speed=SPEED,
            duration=duration,
            mode="linear",
            seed=0,
        )
        for variant in variants
        for approach, weights in scenarios
        for model in cargos
        for gains in cargos
    ]
    with section(f"{len(specs)} runs: rough road, {duration:g} s each, linear mode"):
        rows = run_sweep(specs, out / "runs", scheduler=scheduler, progress=progress)
    table = []
    for spec, row in zip(specs, rows):
        design = spec.design()
        approach, weights = design.approach, design.weights.name
        model_index, gains_index = list(cargos).index(spec.cargo), list(cargos).index(design.design_cargo)
        printed = None
        if weights == "ride_quality" and tuple(cargos) == CARGOS and duration == 180.0:
            printed = PRINTED_EI_R[approach][model_index][gains_index]
        table.append(
            {
                "variant": design.variant,
                "approach": approach,
                "weights": weights,
                "model_cargo": spec.cargo,
                "gains_cargo": design.design_cargo,
                "EI_F_hp2s": row["EI_F_hp2s"],
                "EI_R_hp2s": row["EI_R_hp2s"],
                "EI_R_printed_hp2s": printed,
                "performance_index": row["performance_index"],
            }
        )
    write_results(table, out / "gain_set_study.csv")
    return table


def gain_set_verdicts(table: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """For each variant, scenario and model: which gain set gives the lowest EI_R and EI_F."""
    verdicts = []
    keys = sorted({(r["variant"], r["approach"], r["weights"], r["model_cargo"]) for r in table})
    for variant, approach, weights, model in keys:
        rows = [
            r
            for r in table
            if (r["variant"], r["approach"], r["weights"], r["model_cargo"]) == (variant, approach, weights, model)
        ]
        top = max(r["gains_cargo"] for r in rows)
        best_rear = min(rows, key=lambda r: r["EI_R_hp2s"])["gains_cargo"]
        best_front = min(rows, key=lambda r: r["EI_F_hp2s"])["gains_cargo"]
        verdicts.append(
            {
                "variant": variant,
                "approach": approach,
                "weights": weights,
                "model_cargo": model,
                "lowest_EI_R_gains": best_rear,
                "lowest_EI_F_gains": best_front,
                "max_cargo_gains_best": best_rear == top and best_front == top,
            }
        )
    return verdicts


# ------------------------------------------------------------------------------------------- ride indices


def ride_indices_study(
    out: Path, duration: float = 120.0, cargos: Sequence[float] = CARGOS, progress: bool | None = None
) -> list[dict[str, Any]]:
    """ZI and TI (eqs 6-48/49) on the custom road, passive and ride-quality control, beside Table 6.5."""
    controllers = ("passive", "ride_quality_quarter", "ride_quality_half")
    specs = [
        RunSpec(controller=c, cargo=float(m), road="custom", speed=SPEED, duration=duration, mode="limited")
        for c in controllers
        for m in cargos
    ]
    with section(f"{len(specs)} runs: custom road, {duration:g} s each, limited mode"):
        results = simulate_many(specs, progress=progress)
    table = []
    for spec, result in zip(specs, results):
        zi, ti = metrics.ride_indices(result)
        column = CARGOS.index(spec.cargo) if spec.cargo in CARGOS else None
        printed = PRINTED_RIDE_INDICES
        table.append(
            {
                "controller": spec.controller,
                "cargo": spec.cargo,
                "ZI": zi,
                "TI": ti,
                "ZI_printed": printed["ZI"][spec.controller][column]
                if column is not None and duration == 120.0
                else None,
                "TI_printed": printed["TI"][spec.controller][column]
                if column is not None and duration == 120.0
                else None,
            }
        )
    write_results(table, out / "ride_indices.csv")
    return table


def ride_index_crossover(table: list[dict[str, Any]]) -> dict[str, Any]:
    """Where half-car control starts to beat quarter-car control on TI (the thesis: near 9000 kg)."""
    by = {(r["controller"], r["cargo"]): r for r in table}
    cargos = sorted({r["cargo"] for r in table})
    half_better = [m for m in cargos if by[("ride_quality_half", m)]["TI"] < by[("ride_quality_quarter", m)]["TI"]]
    quarter_zi_better = all(by[("ride_quality_quarter", m)]["ZI"] < by[("ride_quality_half", m)]["ZI"] for m in cargos)
    return {"TI_half_better_at": half_better, "ZI_quarter_better_everywhere": quarter_zi_better}


# ------------------------------------------------------------------------------------------ energy study


def event_windows(duration: float, wheelbase: float) -> dict[str, dict[str, tuple[float, float]]]:
    """Time windows (s) in which each custom-road event acts on the front and on the rear wheel."""
    windows = {}
    for name, (start, end) in custom_events().items():
        front = ((start - wheelbase) / SPEED, (end - wheelbase) / SPEED + EVENT_SETTLE)
        rear = (start / SPEED, end / SPEED + EVENT_SETTLE)
        if rear[0] < duration:
            windows[name] = {"f": (max(front[0], 0.0), min(front[1], duration)), "r": (rear[0], min(rear[1], duration))}
    return windows


def energy_study(
    out: Path, duration: float = 120.0, cargo: float = 0.0, progress: bool | None = None
) -> tuple[list[dict[str, Any]], dict[str, RunResult]]:
    """Damper energy per event, passive / active unlimited / active limited, quarter and half (Tables 7.2/7.3).

    The unlimited designs run only up to the ramp: their near-cancelled springs (ride quality's G1 ≈ −ks)
    cannot carry the body up the 7 % ramp, and the suspension runs past a metre of travel (the constant-speed
    model has no bushings; the complex one has); their later events read n/a.
    """
    designs = {"passive": load_design("passive")}
    for approach in ("quarter", "half"):
        designs[f"{approach} limited"] = design_at(approach, "ride_quality", 18000.0)
    unlimited = {f"{a} unlimited": design_at(a, "ride_quality", 18000.0, limits=False) for a in ("quarter", "half")}
    before_ramp = min(duration, math.floor(custom_events()["ramp"][0] / SPEED))
    runs = [
        (label, RunSpec(controller=d, cargo=cargo, road="custom", speed=SPEED, duration=duration, mode="limited"))
        for label, d in designs.items()
    ]
    runs += [
        (label, RunSpec(controller=d, cargo=cargo, road="custom", speed=SPEED, duration=before_ramp, mode="limited"))
        for label, d in unlimited.items()
    ]
    results = {}
    parts = ((0, len(designs), f"{duration:g} s"), (len(designs), len(runs), f"{before_ramp:g} s, up to the ramp"))
    for first, last, what in parts:
        labels = [label for label, _ in runs[first:last]]
        with section(f"{', '.join(labels)}: custom road, {what}"):
            results |= dict(zip(labels, simulate_many([spec for _, spec in runs[first:last]], progress=progress)))
    table = []
    for event, windows in event_windows(duration, Vehicle().wheelbase).items():
        for axle, window in windows.items():
            row: dict[str, Any] = {
                "event": event,
                "axle": "front" if axle == "f" else "rear",
                "window_s": f"{window[0]:.2f}-{window[1]:.2f}",
            }
            for label, result in results.items():
                covered = result.spec.duration >= window[1]
                row[f"damper_J {label}"] = _window_energy(result, f"damper_power_{axle}", window) if covered else None
                if label != "passive":
                    row[f"actuator_positive_J {label}"] = _window_actuator(result, axle, window) if covered else None
                    row[f"actuator_drawn_J {label}"] = _window_drawn(result, axle, window) if covered else None
            passive_supply = results["passive"].spec.vehicle.actuator
            row["recoverable_J passive"] = passive_supply.regenerated(row["damper_J passive"])
            for approach in ("quarter", "half"):
                saved = row["damper_J passive"] - row[f"damper_J {approach} limited"]
                row[f"saved_J {approach}"] = saved
                row[f"net_cost_J {approach}"] = metrics.net_energy_cost(
                    row[f"actuator_positive_J {approach} limited"],
                    row[f"damper_J {approach} limited"],
                    row["damper_J passive"],
                )
                row[f"net_cost_drawn_J {approach}"] = metrics.net_energy_cost(
                    row[f"actuator_drawn_J {approach} limited"],
                    row[f"damper_J {approach} limited"],
                    row["damper_J passive"],
                )
            table.append(row)
    write_results(table, out / "energy_by_event.csv")
    return table, results


def _window_energy(result: RunResult, name: str, window: tuple[float, float]) -> float:
    t = result.column("t")
    keep = (t >= window[0]) & (t <= window[1])
    return float(np.trapezoid(result.column(name)[keep], t[keep]))


def _window_actuator(result: RunResult, axle: str, window: tuple[float, float]) -> float:
    t = result.column("t")
    keep = (t >= window[0]) & (t <= window[1])
    return metrics.actuator_energy(result.column(f"act_power_{axle}")[keep], t[keep])[0]


def _window_drawn(result: RunResult, axle: str, window: tuple[float, float]) -> float:
    """What the actuator drew from its supply in the window (J; the run's vehicle's ``[actuator]``), from the
    trace's power as :func:`_window_actuator` takes it."""
    t = result.column("t")
    keep = (t >= window[0]) & (t <= window[1])
    positive, negative = metrics.actuator_energy(result.column(f"act_power_{axle}")[keep], t[keep])
    return float(result.spec.vehicle.actuator.drawn(positive, -negative))


def energy_verdicts(table: list[dict[str, Any]]) -> dict[str, Any]:
    """Totals over the events (J) and the verdicts on the thesis's two claims."""
    prefixes = ("damper_J", "actuator_positive_J", "actuator_drawn_J", "recoverable_J", "saved_J", "net_cost_")
    keys = [k for k in table[0] if k.startswith(prefixes)]
    total = {k: sum(r[k] for r in table) if all(r[k] is not None for r in table) else None for k in keys}
    verdicts = {
        "active_saves_damper_energy": all(total[f"saved_J {a}"] > 0 for a in ("quarter", "half")),
        "active_costs_less_than_it_saves": all(total[f"net_cost_J {a}"] < 0 for a in ("quarter", "half")),
        "half_saves_more_than_quarter": total["saved_J half"] > total["saved_J quarter"],
    }
    drawn = [total.get(f"net_cost_drawn_J {a}") for a in ("quarter", "half")]
    if all(cost is not None for cost in drawn):  # the supply's energy counted in place of the positive work
        verdicts["active_draws_less_than_it_saves"] = all(cost < 0 for cost in drawn)
    return total | verdicts


#: The event figures' panels: a column for the body, the front axle and the rear axle; (trace column, axis
#: label, scale from the trace's SI unit to the label's)
FIGURE_QUANTITIES = (
    (
        ("zddot_cg", "heave acceleration (m/s²)", 1.0),
        ("thetaddot", "pitch acceleration (rad/s²)", 1.0),
        ("theta", "pitch angle (rad)", 1.0),
    ),
    (
        ("tire_defl_f", "front tire deflection (m)", 1.0),
        ("damper_power_f", "front damper power (kW)", 1e-3),
        ("act_power_f", "front actuator power (kW)", 1e-3),
    ),
    (
        ("tire_defl_r", "rear tire deflection (m)", 1.0),
        ("damper_power_r", "rear damper power (kW)", 1e-3),
        ("act_power_r", "rear actuator power (kW)", 1e-3),
    ),
)


def event_figure(passive: RunResult, other: RunResult, event: str, window: tuple[float, float], active: str):
    """The figure of one custom-road event (a matplotlib Figure): passive against ``active`` over ``window``."""
    plt = pyplot()
    t = passive.column("t")
    keep = (t >= window[0]) & (t <= window[1])
    t_other = other.column("t")
    keep_other = (t_other >= window[0]) & (t_other <= window[1])
    figure, axes = plt.subplots(3, 3, figsize=(14, 8.2), sharex=True)
    for column, (quantities, heading) in enumerate(zip(FIGURE_QUANTITIES, ("body", "front axle", "rear axle"))):
        axes[0, column].set_title(heading, fontsize=10)
        for row, (name, label, scale) in enumerate(quantities):
            axis = axes[row, column]
            axis.plot(t[keep], scale * passive.column(name)[keep], label="passive", **PASSIVE_STYLE)
            axis.plot(
                t_other[keep_other],
                scale * other.column(name)[keep_other],
                color="navy",
                label=f"active ({active})",
                **ACTIVE_STYLE,
            )
            axis.set_ylabel(label, fontsize=8)
            axis.tick_params(labelsize=7)
            axis.grid(alpha=0.25)
    for axis in axes[-1]:
        axis.set_xlabel("t (s)")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    figure.legend(handles, labels, loc="upper right", ncol=2, fontsize=9, frameon=False)
    figure.suptitle(f"custom road, {event.replace('_', ' ')}: passive against active ride quality", x=0.02, ha="left")
    figure.tight_layout(rect=(0, 0, 1, 0.97))
    return figure


def event_figures(results: dict[str, RunResult], out: Path, active: str = "half limited") -> list[Path]:
    """One PNG per custom-road event: passive against ``active``, the thesis's kind of figure."""
    passive, other = results["passive"], results[active]
    paths = []
    for event, windows in event_windows(passive.column("t")[-1], Vehicle().wheelbase).items():
        figure = event_figure(passive, other, event, (windows["f"][0], windows["r"][1]), active)
        paths.append(save_figure(figure, out / f"event_{event}.png", dpi=80))
    return paths
