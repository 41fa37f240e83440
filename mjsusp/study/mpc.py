"""What the limits cost the clipped LQR, and what MPC recovers (``mjsusp experiment mpc``; report section "MPC
within the actuators' limits").

Each shipped MPC family against the clipped LQR of the same weights (``horizon`` 0 in the rows: the LQR the family
plans on, with the same preview where the family has it): the horizons of ``HORIZONS`` at ``GRID_RATE``, and the
rates of ``RATES`` at ``GRID_HORIZON`` (a move a step), and the shipped plan where it is not on those lines; on the
custom road at 0 and 18 000 kg, ISO C and the rough road at 0, 9 000 and 18 000 kg and ISO D at 18 000 kg; the
constant-speed families in ``limited`` mode, the levelled ones in the complex model. The runs go through the sweep
(:func:`mjsusp.study.sweep.run_sweep`: cached, resumable, batched) under ``DIR/mpc_runs``. The shipped plans: without
preview, 0.25 s ahead at 1 kHz in 18 moves (``blocks``; at 200 Hz the force held 5 ms costs 3–13 % on the random
roads, where the limits hardly bind, and 20 ms ahead is too short to keep the travel within the bushings without
chattering); with preview, horizon 50 at 200 Hz (0.25 s of the road ahead: the best cost of the grid in every
case). ``moves`` is the number of moves a plan makes (its horizon, without blocks). A row's ``cost`` and
``comfort`` are the summary's, ``energy_drawn`` the supply's net draw (J), ``peak_travel_*`` the largest
|deflection| from static (m), ``bushing_time`` the time either axle spent beyond its bushings' travel (s),
``qp_failures`` the plans that fell back to the clipped LQR, ``solve_time_*`` DAQP's own clock over the plans (s;
empty for the LQR).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

from mjsusp.laws.designs import ControllerDesign, load_design
from mjsusp.sim.spec import RunSpec

HORIZONS = (1, 5, 10, 20, 50)
RATES = (100.0, 200.0, 500.0, 1000.0)
#: the horizons are swept at this rate, the rates at this horizon
GRID_RATE, GRID_HORIZON = 200.0, 20
#: (family, its clipped LQR, mode)
FAMILIES = (
    ("ride_quality_half_mpc", "ride_quality_half", "limited"),
    ("road_holding_half_mpc", "road_holding_half", "limited"),
    ("ride_quality_half_preview_mpc", "ride_quality_half_preview", "limited"),
    ("ride_quality_half_levelled_mpc", "ride_quality_half_levelled", "nonlinear"),
    ("road_holding_half_levelled_mpc", "road_holding_half_levelled", "nonlinear"),
)
#: the roads and cargos: the custom road's events empty and full, the random roads at three cargos
CASES = (
    ("custom", 0.0), ("custom", 18000.0), ("iso-C", 0.0), ("iso-C", 9000.0), ("iso-C", 18000.0), ("rough", 0.0),
    ("rough", 9000.0), ("rough", 18000.0), ("iso-D", 18000.0),
)  # fmt: skip
DURATIONS = {"custom": 130.0}  # s: the custom road's every event; the random roads take the study's duration
COLUMNS = (
    "family", "horizon", "rate", "preview", "cargo", "road", "mode", "cost", "comfort", "energy_drawn",
    "peak_travel_f", "peak_travel_r", "bushing_time", "qp_failures", "solve_time_mean", "solve_time_max", "moves",
)  # fmt: skip
FOLDER = "mpc_runs"


def design_at(family: str, horizon: int, rate: float) -> ControllerDesign:
    """``family``'s design at ``horizon`` steps and ``rate`` Hz, a move a step."""
    base = load_design(family)
    settings = replace(base.parameters.settings, horizon=horizon, rate=rate, blocks=None)
    return replace(base, name=f"{family}_h{horizon}_{rate:g}hz", parameters=replace(base.parameters, settings=settings))


def grid(
    cases: Sequence[tuple[str, float]] = CASES,
    duration: float = 60.0,
    families: Sequence[tuple[str, str, str]] = FAMILIES,
    horizons: Sequence[int] = HORIZONS,
    rates: Sequence[float] = RATES,
) -> list[dict[str, Any]]:
    """The rows before they run: at each road and cargo, each family's clipped LQR, its horizons at ``GRID_RATE``
    and its rates at ``GRID_HORIZON``, and its shipped plan where that is not among them."""
    rows = []
    for family, lqr, mode in families:
        points = [(h, GRID_RATE) for h in horizons] + [(GRID_HORIZON, r) for r in rates if r != GRID_RATE]
        shipped = load_design(family)
        settings = shipped.parameters.settings
        on_grid = settings.blocks is None and (settings.horizon, settings.rate) in points
        for road, cargo in cases:
            length = DURATIONS.get(road, duration)
            designs = [(0, 0.0, load_design(lqr))] + [(h, r, design_at(family, h, r)) for h, r in points]
            if not on_grid:
                designs.append((settings.horizon, settings.rate, shipped))
            for horizon, rate, design in designs:
                spec = RunSpec(controller=design, cargo=cargo, road=road, mode=mode, duration=length)
                moves = len(design.parameters.settings.moves) if horizon else None
                rows.append(dict(family=family, horizon=horizon, rate=rate, road=road, cargo=cargo, mode=mode,
                                 preview=design.preview is not None, moves=moves, spec=spec))  # fmt: skip
    return rows


def _row(planned: dict[str, Any], summary: dict[str, Any]) -> dict[str, Any]:
    plans = (summary["law"] or {}).get("mpc")
    bushing = summary["bushing_time"]
    return {
        "family": planned["family"],
        "horizon": planned["horizon"],
        "rate": planned["rate"] if planned["horizon"] else None,
        "preview": planned["preview"],
        "cargo": planned["cargo"],
        "road": planned["road"],
        "mode": planned["mode"],
        "cost": summary["cost"],
        "comfort": summary["comfort"],
        "energy_drawn": summary["energy"]["actuator_drawn"],
        "peak_travel_f": summary["peak"]["susp_defl_f"],
        "peak_travel_r": summary["peak"]["susp_defl_r"],
        "bushing_time": max(bushing["front"], bushing["rear"]),
        "qp_failures": None if plans is None else plans["qp_failures"],
        "solve_time_mean": None if plans is None else plans["solve_time_mean"],
        "solve_time_max": None if plans is None else plans["solve_time_max"],
        "moves": planned["moves"],
    }


def mpc_study(
    out: str | Path,
    cases: Sequence[tuple[str, float]] = CASES,
    duration: float = 60.0,
    families: Sequence[tuple[str, str, str]] = FAMILIES,
    horizons: Sequence[int] = HORIZONS,
    rates: Sequence[float] = RATES,
    scheduler: str | None = None,
    progress: bool | None = None,
) -> list[dict[str, Any]]:
    """Run the study into ``out`` (``mpc.csv``, ``mpc.png``, the runs in ``mpc_runs/``); its rows."""
    from mjsusp.study.mpc_report import mpc_figure
    from mjsusp.study.sweep import Store, run_key, run_sweep, write_results

    out = Path(out)
    planned = grid(cases, duration, families, horizons, rates)
    run_sweep([row["spec"] for row in planned], out / FOLDER, scheduler=scheduler, progress=progress)
    store = Store(out / FOLDER)
    rows = [_row(p, store.get(run_key(p["spec"]))["summary"]) for p in planned]
    write_results(rows, out / "mpc.csv")  # each row's keys are COLUMNS, in order
    mpc_figure(rows, out / "mpc.png", GRID_RATE, GRID_HORIZON)
    return rows
