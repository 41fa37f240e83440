"""The thesis's energy questions put to the complex model (``nonlinear`` mode), with their figures.

* :func:`speed_drop_study` — §1.7/§2.9: with the throttle held at what keeps 20 m/s on a flat road, how much
  speed the truck loses on the rough road, passive against active; with cruise control, how much more engine
  energy the rough road costs.
* :func:`drive_energy_study` — chapter 7 under cruise control: where the engine's energy goes in each event of
  the custom road, passive against active.

Each returns its tables (lists of dict rows) and writes CSV and PNG files into its folder.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from mjsusp.core.progress import section
from mjsusp.model.road import custom_events
from mjsusp.model.vehicle import Vehicle
from mjsusp.sim.rollout import RunResult, RunSpec, simulate, simulate_many
from mjsusp.study import EVENT_SETTLE, SPEED
from mjsusp.study.figures import ACTIVE_STYLE, PASSIVE_STYLE, pyplot, save_figure
from mjsusp.study.sweep import write_results

# ---------------------------------------------------------------------------------------- speed-drop study

SPEED_DROP_CONTROLLERS = ("passive", "ride_quality_half", "road_holding_half")


def speed_drop_study(
    out: Path,
    duration: float = 60.0,
    cargo: float = 0.0,
    controllers: Sequence[str] = SPEED_DROP_CONTROLLERS,
    road: str = "rough",
    progress: bool | None = None,
) -> tuple[list[dict[str, Any]], dict[tuple[str, str, str], RunResult]]:
    """The forward-speed drop on ``road`` against a flat road, passive against active (§1.7, §2.9).

    First the engine torque that holds 20 m/s on the flat road is found (the passive truck under cruise control,
    its mean torque over the second half of the run). Every controller then runs both roads twice: with that
    torque held (``throttle held``: the speed falls where the road takes energy) and under cruise control
    (``cruise``: the speed is held and the engine pays). ``engine + actuators`` counts the actuators' positive
    work as drawn from the engine (Table 7.1) with nothing regenerated; ``engine + supply`` counts instead what
    the actuators drew from their supply (the vehicle's ``[actuator]`` efficiencies, net of what it got back).

    Returns the table (one row a controller × road × drive) and the runs by (controller, road, drive).
    """
    with section(f"passive, flat road, cruise: the torque that holds {SPEED:g} m/s ({duration:g} s)", 1, 2):
        flat_cruise = simulate(
            RunSpec(controller="passive", cargo=cargo, road="flat", speed=SPEED, duration=duration, mode="nonlinear"),
            progress,
        )
    t = flat_cruise.column("t")
    held_torque = float(np.mean(flat_cruise.column("engine_torque")[t >= 0.5 * duration]))
    specs = {
        (controller, surface, drive): RunSpec(
            controller=controller,
            cargo=cargo,
            road=surface,
            speed=SPEED,
            duration=duration,
            mode="nonlinear",
            engine_torque=torque,
        )
        for controller in controllers
        for surface in ("flat", road)
        for drive, torque in (("cruise", None), ("throttle held", held_torque))
    }
    with section(f"{len(specs)} runs together: {', '.join(controllers)} x flat/{road} x cruise/throttle held", 2, 2):
        results = dict(zip(specs, simulate_many(list(specs.values()), progress=progress)))
    table = []
    for (controller, surface, drive), result in results.items():
        energy, driving_summary = result.summary["energy"], result.summary["driving"]
        kilometres = driving_summary["distance"] / 1000.0
        positive = energy["actuator_positive_f"] + energy["actuator_positive_r"]
        table.append(
            {
                "controller": controller,
                "road": surface,
                "drive": drive,
                "engine_torque_Nm": driving_summary["engine_torque_mean"],
                "speed_end": driving_summary["speed_end"],
                "speed_mean": driving_summary["speed_mean"],
                "distance_m": driving_summary["distance"],
                "engine_J_per_km": energy["engine"] / kilometres,
                "engine_and_actuators_J_per_km": (energy["engine"] + positive) / kilometres,
                "dampers_J_per_km": (energy["damper_f"] + energy["damper_r"]) / kilometres,
                "tire_dampers_J_per_km": (energy["tire_damper_f"] + energy["tire_damper_r"]) / kilometres,
                "actuator_positive_J_per_km": positive / kilometres,
                "actuator_net_J_per_km": (energy["actuator_f"] + energy["actuator_r"]) / kilometres,
                "drag_J_per_km": energy["drag"] / kilometres,
                "rolling_J_per_km": (energy["rolling_f"] + energy["rolling_r"]) / kilometres,
                "slip_J_per_km": (energy["slip_f"] + energy["slip_r"]) / kilometres,
                "balance_residual": energy["balance_residual"],
                "actuator_drawn_J_per_km": energy["actuator_drawn"] / kilometres,
                "actuator_regenerated_J_per_km": energy["actuator_regenerated"] / kilometres,
                "engine_and_supply_J_per_km": (energy["engine"] + energy["actuator_drawn"]) / kilometres,
            }
        )
    for row in table:
        (flat,) = [
            r for r in table if (r["controller"], r["road"], r["drive"]) == (row["controller"], "flat", row["drive"])
        ]
        row["speed_drop"] = flat["speed_end"] - row["speed_end"]
        row["extra_engine_J_per_km"] = row["engine_J_per_km"] - flat["engine_J_per_km"]
        row["extra_engine_and_actuators_J_per_km"] = (
            row["engine_and_actuators_J_per_km"] - flat["engine_and_actuators_J_per_km"]
        )
        row["extra_engine_and_supply_J_per_km"] = row["engine_and_supply_J_per_km"] - flat["engine_and_supply_J_per_km"]
    out.mkdir(parents=True, exist_ok=True)
    write_results(table, out / "speed_drop.csv")
    speed_drop_figure(results, road, out / "speed_drop.png")
    return table, results


def speed_drop_figure(results: dict[tuple[str, str, str], RunResult], road: str, path: Path) -> Path:
    """Speed against distance with the throttle held (rough and flat), and the cruise runs' engine energy."""
    return save_figure(speed_drop_plot(results, road), path)


def speed_drop_plot(results: dict[tuple[str, str, str], RunResult], road: str):
    """The figure of :func:`speed_drop_figure` (a matplotlib Figure)."""
    plt = pyplot()
    controllers = list(dict.fromkeys(key[0] for key in results))
    figure, (speeds, energies) = plt.subplots(1, 2, figsize=(12, 5), gridspec_kw={"width_ratios": [1.6, 1]})
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    line_colours = {"passive": PASSIVE_STYLE["color"]}
    others = iter(c for c in ("navy", "tab:green", "tab:purple", "tab:brown", "tab:gray") if c not in line_colours)
    for controller in controllers:
        line_colours.setdefault(controller, next(others, "k"))
        style = PASSIVE_STYLE if controller == "passive" else ACTIVE_STYLE
        for surface, dash in (("flat", ":"), (road, "-")):
            result = results[(controller, surface, "throttle held")]
            speeds.plot(
                result.column("x"),
                result.column("speed"),
                dash,
                label=f"{controller}, {surface}",
                **(style | {"color": line_colours[controller]}),
            )
    speeds.set_xlabel("distance (m)")
    speeds.set_ylabel("forward speed (m/s)")
    speeds.set_title("throttle held at the flat road's 20 m/s torque", fontsize=10)
    speeds.grid(alpha=0.25)
    speeds.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=2, frameon=False)
    width = 0.38
    tops = []
    for i, surface in enumerate(("flat", road)):
        wheels, actuators = [], []
        for controller in controllers:
            result = results[(controller, surface, "cruise")]
            metres = result.summary["driving"]["distance"]  # J/m = kJ/km
            wheels.append(result.summary["energy"]["engine"] / metres)
            energy = result.summary["energy"]
            actuators.append((energy["actuator_positive_f"] + energy["actuator_positive_r"]) / metres)
        where = np.arange(len(controllers)) + (i - 0.5) * width
        energies.bar(where, wheels, width, color=colours[i], label=f"{surface}: engine to the wheels")
        energies.bar(
            where,
            actuators,
            width,
            bottom=wheels,
            color=colours[i],
            alpha=0.4,
            hatch="//",
            label=f"{surface}: actuators' positive work",
        )
        tops += [w + a for w, a in zip(wheels, actuators)]
    energies.set_ylim(0.0, 1.1 * max(tops, default=1.0))
    energies.set_xticks(np.arange(len(controllers)), controllers, fontsize=8)
    energies.set_ylabel("energy (kJ/km)")
    energies.set_title("cruise control at 20 m/s", fontsize=10)
    energies.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=2, frameon=False)
    figure.tight_layout()
    return figure


EVENT_SETTLE_DISTANCE = EVENT_SETTLE * SPEED  # m past an event's end over which its energy is counted
ENGINE_SHARES = (
    ("drag", ("drag",)),
    ("rolling", ("rolling_f", "rolling_r")),
    ("slip", ("slip_f", "slip_r")),
    ("dampers", ("damper_f", "damper_r")),
    ("tire dampers", ("tire_damper_f", "tire_damper_r")),
)


def drive_energy_study(
    out: Path,
    cargo: float = 0.0,
    controllers: Sequence[str] = SPEED_DROP_CONTROLLERS,
    progress: bool | None = None,
) -> tuple[list[dict[str, Any]], dict[str, RunResult]]:
    """Where the engine's energy goes in each event of the custom road, passive against active (complex model).

    Each controller drives the whole custom road under cruise control at 20 m/s (and, for the speed figure
    ``custom_road_speed.png``, the passive truck with ``LOADED_CARGO``: the 7 % ramp slows it). An event's
    window runs from the front wheel reaching its start to the rear wheel passing ``EVENT_SETTLE_DISTANCE`` m
    beyond its end; its energies are differences of the trace's ``work_*`` columns (integrated at every physics
    step). The actuators' positive work is counted as drawn from the engine, with nothing regenerated (Table 7.1);
    the ``supply`` columns count instead what the actuators drew from their supply (``work_actuator_drawn``: the
    vehicle's ``[actuator]`` efficiencies, net of what it got back).
    """
    events = custom_events()
    truck = Vehicle().loaded(cargo)
    distance = events["rough"][1] + EVENT_SETTLE_DISTANCE + truck.wheelbase
    duration = math.ceil(distance / SPEED * 1.15)  # room for the speed lost on the ramp
    specs = [
        RunSpec(controller=c, cargo=cargo, road="custom", speed=SPEED, duration=duration, mode="nonlinear")
        for c in controllers
    ]
    loaded_spec = dataclasses.replace(specs[0], controller="passive", cargo=LOADED_CARGO)
    with section(f"{len(specs) + 1} runs together on the custom road, cruise ({duration:g} s)"):
        *runs, loaded = simulate_many([*specs, loaded_spec], progress=progress)
    results = dict(zip(controllers, runs))
    table = []
    for event, (start, end) in events.items():
        for controller, result in results.items():
            front, rear = _wheel_positions(result)
            first = int(np.searchsorted(front, start))
            last = min(int(np.searchsorted(rear, end + EVENT_SETTLE_DISTANCE)), rear.size - 1)

            def spent(*names: str, result: RunResult = result, first: int = first, last: int = last) -> float:
                columns = [result.column(f"work_{n}") for n in names]
                return float(sum(column[last] - column[first] for column in columns))

            row: dict[str, Any] = {
                "event": event,
                "controller": controller,
                "window_m": f"{start - truck.cg_to_front:.0f}-{end + EVENT_SETTLE_DISTANCE:.0f}",
            }
            row["engine_J"] = spent("engine")
            row["actuator_positive_J"] = spent("actuator_positive_f", "actuator_positive_r")
            row["engine_and_actuators_J"] = row["engine_J"] + row["actuator_positive_J"]
            for label, names in ENGINE_SHARES:
                row[f"{label}_J"] = spent(*names)
            # what the engine and the actuators gave and was not lost: height climbed, speed, springs
            row["stored_J"] = (
                row["engine_J"]
                + spent("actuator_f", "actuator_r", "bushing_f", "bushing_r")
                - sum(row[f"{label}_J"] for label, _ in ENGINE_SHARES)
            )
            row["speed_min"] = float(np.min(result.column("speed")[first : last + 1]))
            row["actuator_drawn_J"] = spent("actuator_drawn")
            row["actuator_regenerated_J"] = spent("actuator_regenerated")
            row["engine_and_supply_J"] = row["engine_J"] + row["actuator_drawn_J"]
            table.append(row)
    for row in table:
        passive = next(r for r in table if r["event"] == row["event"] and r["controller"] == "passive")
        row["extra_vs_passive_J"] = row["engine_and_actuators_J"] - passive["engine_and_actuators_J"]
        row["extra_vs_passive_supply_J"] = row["engine_and_supply_J"] - passive["engine_and_supply_J"]
    out.mkdir(parents=True, exist_ok=True)
    write_results(table, out / "drive_energy_by_event.csv")
    drive_energy_figure(table, out / "drive_energy_by_event.png")
    speed_figure(
        {**{f"{c}, {cargo:g} kg": r for c, r in results.items()}, f"passive, {LOADED_CARGO:g} kg": loaded},
        out / "custom_road_speed.png",
    )
    return table, results


LOADED_CARGO = 18000.0  # kg, the loaded truck the speed figure adds


def speed_figure(results: dict[str, RunResult], path: Path) -> Path:
    """Speed and gear against distance on the custom road, the events shaded: the climb and its recovery."""
    return save_figure(speed_plot(results), path)


def speed_plot(results: dict[str, RunResult]):
    """The figure of :func:`speed_figure` (a matplotlib Figure); passive runs drawn thick under the others."""
    plt = pyplot()
    figure, (speeds, gears) = plt.subplots(2, 1, figsize=(11, 6), sharex=True, gridspec_kw={"height_ratios": [2, 1]})
    colours = iter(("tab:orange", "navy", "tab:green", "tab:purple", "tab:brown", "tab:red"))
    for label, result in results.items():
        _, rear = _wheel_positions(result)
        colour = next(colours, "k")
        passive = getattr(result.spec.controller, "name", result.spec.controller) == "passive"
        style = (PASSIVE_STYLE if passive else ACTIVE_STYLE) | {"color": colour}
        speeds.plot(rear, result.column("speed"), label=label, **style)
        gears.step(rear, result.column("gear"), where="post", **style)
    for name, (start, end) in custom_events().items():
        for axis in (speeds, gears):
            axis.axvspan(start, end, color="0.9", zorder=0)
        narrow = end - start < 100.0  # the bumps: labels upright beside them
        speeds.text(
            end + 5.0 if narrow else 0.5 * (start + end),
            0.02,
            name.replace("_", " "),
            transform=speeds.get_xaxis_transform(),
            ha="left" if narrow else "center",
            va="bottom",
            rotation=90 if narrow else 0,
            fontsize=7,
        )
    speeds.set_ylabel("forward speed (m/s)")
    speeds.legend(fontsize=8, loc="lower left", bbox_to_anchor=(0.0, 1.01), ncol=len(results), frameon=False)
    gears.set_ylabel("gear (–)")
    gears.set_xlabel("rear wheel's position on the custom road (m)")
    figure.tight_layout()
    return figure


def _wheel_positions(result: RunResult) -> tuple[np.ndarray, np.ndarray]:
    """Road x of the front and rear hubs at every trace row, m (the CG's start is the road's start + b)."""
    truck = result.spec.vehicle.loaded(result.spec.cargo)
    cg = truck.cg_to_rear + result.column("x")
    return cg + truck.cg_to_front, cg - truck.cg_to_rear


def drive_energy_figure(table: list[dict[str, Any]], path: Path) -> Path:
    """Per event and controller: the engine's energy split into where it went, the actuators' work on top."""
    return save_figure(drive_energy_plot(table), path)


def drive_energy_plot(table: list[dict[str, Any]]):
    """The figure of :func:`drive_energy_figure` (a matplotlib Figure).

    Wide bars: the engine's energy and the actuators' positive work on it; narrow bars, stacked: where it went
    (losses up from zero, a negative stored energy down from it). Each panel's y-limits hold every stack.
    """
    plt = pyplot()
    events = list(dict.fromkeys(r["event"] for r in table))
    controllers = list(dict.fromkeys(r["controller"] for r in table))
    figure, axes = plt.subplots(1, len(events), figsize=(3.2 * len(events), 4.6), squeeze=False)
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    shares = [(f"lost: {label}", f"{label}_J") for label, _ in ENGINE_SHARES] + [("stored: climb, speed", "stored_J")]
    for axis, event in zip(axes[0], events):
        rows = [next(r for r in table if r["event"] == event and r["controller"] == c) for c in controllers]
        where = np.arange(len(controllers))
        engine = np.array([r["engine_J"] / 1e3 for r in rows])
        actuators = np.array([r["actuator_positive_J"] / 1e3 for r in rows])
        axis.bar(where, engine, 0.6, color="0.8", label="engine to the wheels")
        axis.bar(where, actuators, 0.6, bottom=engine, color="0.55", hatch="//", label="actuators' positive work")
        up, down = np.zeros(len(rows)), np.zeros(len(rows))
        for colour, (label, key) in zip(colours, shares):
            values = np.array([r[key] / 1e3 for r in rows])
            bottom = np.where(values >= 0, up, down)
            axis.bar(where, values, 0.25, bottom=bottom, color=colour, label=label)
            up, down = up + np.maximum(values, 0), down + np.minimum(values, 0)
        top = max(float(np.max(engine + actuators)), float(np.max(up)), 0.0)
        low = min(float(np.min(down)), 0.0)
        span = (top - low) or 1.0
        axis.set_ylim(low - (0.05 * span if low < 0 else 0.0), top + 0.1 * span)
        axis.set_xticks(where, controllers, rotation=20, fontsize=7)
        axis.set_title(event.replace("_", " "), fontsize=9)
        axis.set_ylabel("energy (kJ)", fontsize=8)
        axis.tick_params(axis="y", labelsize=7)
    handles, labels = axes[0, 0].get_legend_handles_labels()
    figure.legend(handles, labels, loc="lower center", ncol=len(labels), fontsize=7, frameon=False)
    figure.suptitle(
        "custom road, cruise control at 20 m/s: the engine's energy per event (wide bars) and where "
        "it went (narrow bars)",
        fontsize=10,
    )
    figure.tight_layout(rect=(0, 0.07, 1, 1))
    return figure
