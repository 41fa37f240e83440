"""The design search's runs and rows: each candidate screened (a stabilising LQR solution, pitch stability), run
through the sweep at every road, its row of ``pareto.csv`` filled in, the constraints against passive checked and
the front marked (:mod:`mjsusp.study.pareto` says what is measured).
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from mjsusp.core.errors import InputError, SimulationDiverged
from mjsusp.core.files import write_atomically
from mjsusp.model.vehicle import Vehicle
from mjsusp.sim.spec import RunSpec
from mjsusp.study.pareto_settings import Settings
from mjsusp.study.pareto_space import Candidate, candidates

SPEED = 20.0  # m/s
MODE = "nonlinear"
SEED = 0  # the roads' seed


def screen(candidate: Candidate, vehicle: Vehicle) -> str:
    """Why the design cannot run at its cargo ("" if it can): no stabilising LQR solution, or unstable in pitch."""
    from mjsusp.design.pitch_stability import pitch_stability

    design = candidate.design()
    if not design.feedback:  # passive and skyhook: no LQR, no gains to hold the pitch
        return ""
    truck = vehicle.loaded(candidate.cargo)
    try:
        gain, integral = design.law_gains(truck)
    except (InputError, ValueError, np.linalg.LinAlgError) as error:
        return f"no stabilising LQR solution ({str(error).splitlines()[0]})"
    stability = pitch_stability(truck, gain, integral if design.integral is not None else None, SPEED)
    if not stability["stable"]:
        return f"unstable in pitch in the complex model (largest real part {stability['max_real_part']:.3g} 1/s)"
    return ""


def spec_of(candidate: Candidate, road: str, settings: Settings) -> RunSpec:
    return RunSpec(
        controller=candidate.design(),
        cargo=candidate.cargo,
        road=road,
        speed=SPEED,
        duration=settings.duration,
        mode=MODE,
        seed=SEED,
        dt=settings.dt,
    )


def simulate(specs: Sequence[RunSpec], folder: Path, scheduler: str | None, progress: bool | None) -> dict[str, str]:
    """Run ``specs`` through the sweep in ``folder``; return the keys of the runs that diverged, with the reason.

    A batch that diverges is run again one run at a time, so that the others are kept."""
    from mjsusp.study import sweep

    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "diverged.json"
    diverged: dict[str, str] = json.loads(path.read_text(encoding="utf-8")) if path.is_file() else {}
    todo = [spec for spec in specs if sweep.run_key(spec) not in diverged]
    try:
        sweep.run_sweep(todo, folder, scheduler=scheduler, progress=progress)
        return diverged
    except SimulationDiverged:
        pass
    store = sweep.Store(folder)
    for spec in todo:
        key = sweep.run_key(spec)
        if key in diverged or store.has(key):
            continue
        try:
            sweep.run_sweep([spec], folder, progress=False)
        except SimulationDiverged as error:
            diverged[key] = str(error).splitlines()[0]
            write_atomically(path, json.dumps(diverged, indent=1) + "\n")
    sweep.run_sweep([s for s in todo if sweep.run_key(s) not in diverged], folder, progress=False)  # results.csv
    return diverged


def evaluate(
    settings: Settings,
    out: Path,
    scheduler: str | None = None,
    progress: bool | None = None,
    extra: Sequence[Candidate] = (),
) -> list[dict[str, Any]]:
    """Run the search into ``out`` and return the rows of ``pareto.csv`` (feasibility and the front marked)."""
    from mjsusp.study import sweep

    vehicle = Vehicle()
    chosen = list(candidates(settings)) + list(extra)
    reasons = {(c.name, c.cargo): screen(c, vehicle) for c in chosen}
    runnable = [(c, road) for c in chosen for road in settings.roads if not reasons[(c.name, c.cargo)]]
    specs = [spec_of(c, road, settings) for c, road in runnable]
    diverged = simulate(specs, out / "sweep", scheduler, progress)
    store = sweep.Store(out / "sweep")
    measured = {}
    for (candidate, road), spec in zip(runnable, specs):
        key = sweep.run_key(spec)
        measured[(candidate.name, candidate.cargo, road)] = (
            {"diverged": diverged[key]} if key in diverged else store.get(key)
        )
    rows = []
    for candidate in chosen:
        for road in settings.roads:
            rows.append(_row(candidate, road, settings, reasons, measured, vehicle))
    mark(rows)
    return rows


def _row(candidate, road, settings, reasons, measured, vehicle) -> dict[str, Any]:
    sky = candidate.approach == "skyhook"
    point = [math.nan] * 3 if sky else list(candidate.point) + [math.nan] * (3 - len(candidate.point))
    row: dict[str, Any] = {
        "design": candidate.name,
        "approach": candidate.approach,
        "source": candidate.source,
        "cargo": candidate.cargo,
        "road": road,
        "speed": SPEED,
        "duration": settings.duration,
        "seed": SEED,
        "mode": MODE,
        "reason": reasons[(candidate.name, candidate.cargo)],
        "log10_body": point[0],
        "log10_wheel": point[1],
        "log10_pitch": point[2],
        "log10_sky": candidate.point[0] if sky and candidate.point else math.nan,
    }
    for name in ("comfort", "energy_drawn", "dtlc_f", "dtlc_r", "sws_f", "sws_r"):
        row[name] = math.nan
    entry = measured.get((candidate.name, candidate.cargo, road))
    if entry is not None and "diverged" in entry:
        row["reason"] = f"diverged ({entry['diverged']})"
    elif entry is not None:
        summary, figures = entry["summary"], entry["row"]
        row["comfort"] = summary["comfort"]
        row["energy_drawn"] = summary["energy"]["actuator_drawn"]
        row["dtlc_f"], row["dtlc_r"] = figures["dtlc_f"], figures["dtlc_r"]
        row["sws_f"], row["sws_r"] = summary["peak"]["susp_defl_f"], summary["peak"]["susp_defl_r"]
        bushings = vehicle.bushings
        for axle, travel in (("f", bushings.travel_front), ("r", bushings.travel_rear)):
            if row[f"sws_{axle}"] > travel and not row["reason"]:
                row["reason"] = f"sws_{axle} {row[f'sws_{axle}']:.4g} m beyond the bushing travel {travel:g} m"
    row["dtlc"] = max(row["dtlc_f"], row["dtlc_r"])
    row["sws"] = max(row["sws_f"], row["sws_r"])
    return row


def mark(rows: list[dict[str, Any]]) -> None:
    """Fill in ``comfort_vs_passive``, ``feasible`` (the DTLC constraint against passive's row of the same cargo
    and road added to the reasons) and ``on_front`` (:func:`front`), per cargo and road."""
    for group in groups(rows).values():
        passive = [r for r in group if r["source"] == "passive" and math.isfinite(r["comfort"])]
        for row in group:
            reference = passive[0] if passive else None
            if reference is not None and not row["reason"]:
                for axle in ("f", "r"):
                    if row[f"dtlc_{axle}"] > reference[f"dtlc_{axle}"] * (1 + 1e-12):
                        row["reason"] = (
                            f"dtlc_{axle} {row[f'dtlc_{axle}']:.4g} above passive's {reference[f'dtlc_{axle}']:.4g}"
                        )
                        break
            elif reference is None and not row["reason"]:
                row["reason"] = "no passive run to hold the tire load against"
            row["comfort_vs_passive"] = row["comfort"] / reference["comfort"] if reference else math.nan
            row["feasible"] = not row["reason"]
        for row, on in zip(group, front([(r["comfort"], r["energy_drawn"], r["feasible"]) for r in group])):
            row["on_front"] = on


def front(points: Sequence[tuple[float, float, bool]]) -> list[bool]:
    """For each (comfort, energy, feasible): whether it is feasible and no other feasible point dominates it
    (comfort ≤ and energy ≤, one of them <)."""
    feasible = [(c, e) for c, e, ok in points if ok]
    return [
        bool(ok) and not any(c2 <= c and e2 <= e and (c2 < c or e2 < e) for c2, e2 in feasible) for c, e, ok in points
    ]


def groups(rows: Sequence[dict[str, Any]]) -> dict[tuple, list[dict[str, Any]]]:
    """The rows by (cargo kg, road), in the rows' order."""
    groups: dict[tuple, list[dict[str, Any]]] = {}
    for row in rows:
        groups.setdefault((row["cargo"], row["road"]), []).append(row)
    return groups
