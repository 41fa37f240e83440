"""What active suspension can achieve: the design search's answers (report section 3h, ``mjsusp experiment
achievable``).

The questions, each answered at every cargo and road of the comfort–energy design search
(:mod:`mjsusp.study.pareto`, whose rows this module reads):

* **Comfort for energy.** For 20 %, 40 % and 60 % better comfort than passive (``TARGETS``: the summary's
  ``comfort``, the Wk-weighted RMS acceleration of the cab, at most 0.8, 0.6 and 0.4 times passive's on the same
  road at the same cargo), the least energy drawn from the actuators' supply by a feasible active design
  (:func:`least_energy`). Ties in energy go to the better comfort, then to the name, so the design chosen is on
  the search's front. Where none reaches a target the answer is "none reaches it", with the best improvement a
  feasible active design does reach. *Active* is every design of the search but passive and the semi-active
  approaches (``SEMI_ACTIVE``: ``skyhook``).
* **Skyhook's place** (:func:`skyhook_places`), wherever the search has rows of the ``skyhook`` approach: each
  feasible skyhook design that no other one dominates (none feasible: the most comfortable, and why), its
  improvement and energy, the least energy a feasible active design of at least its comfort draws (less or more
  than skyhook's), and whether one dominates it.
* **Whether a design costs less than passive once regeneration is counted**, for the designs chosen above, in new
  runs through the sweep (:func:`mjsusp.study.sweep.run_sweep`: cached, resumable, batched; under ``DIR/achievable``):

  - *Constant speed* (``limited`` mode, the same road, speed, duration, seed and cargo). Passive draws nothing
    from a supply, but its dampers dissipate energy that regenerative dampers could give back (the ledger's
    ``damper_recoverable``, η_g of the damper work). So both trucks are counted with regenerative dampers of that
    efficiency in place of their dampers: the active truck's net energy is drawn − recoverable (its actuators'
    regeneration is in drawn already), the passive truck's −recoverable. An active design *costs less than
    passive* when ``vs_passive`` = drawn − recoverable + passive's recoverable is below 0. A design with integral
    action (a levelled one) cannot run at constant speed (:meth:`mjsusp.laws.designs.ControllerDesign.check_mode`); it
    runs there as its weights on the thesis's plant, designed at the run's cargo, without integral action
    (:func:`constant_speed_design`; for a searched levelled design that is the plain family's design at the same
    grid point, its power limits as the levelled files round them).
  - *The complex model* (``nonlinear``, cruise control holding 20 m/s, the engine paying for everything): the same
    runs as the search's rows, run again (they reproduce the rows' comfort and energy drawn), and per km of
    travel (J/m = kJ/km) the engine's work + the energy drawn from the supply, against passive's engine work;
    and, with regenerative dampers on both trucks as at constant speed, each one's recoverable taken off.

The rows: ``DIR/pareto.csv`` or ``DIR/pareto/pareto.csv`` when ``mjsusp experiment pareto`` wrote them there (the
full search: reused, not run again); otherwise a search of this module's own at
:data:`~mjsusp.study.pareto_settings.REPRODUCE` (``QUICK`` with ``--quick``) settings into ``DIR/achievable/search``.
The section says which, and at what settings.

Outputs in ``DIR/achievable``: ``targets.csv``, ``skyhook.csv``, ``constant_speed.csv``, ``complex_model.csv``,
and the runs in ``constant_speed/`` and ``complex_model/``. :func:`study` answers the questions;
:func:`mjsusp.study.achievable_report.section` writes them up.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from mjsusp.core.progress import section as progress_section
from mjsusp.design.linear import DEFAULT_PLANT
from mjsusp.laws.designs import ControllerDesign, load_design
from mjsusp.sim.rollout import RunSpec
from mjsusp.study import pareto
from mjsusp.study.pareto_settings import REPRODUCE  # section 3h's own search (QUICK with --quick)

TARGETS = (0.2, 0.4, 0.6)  # comfort better than passive's by these fractions
SEMI_ACTIVE = ("skyhook",)  # approaches that are not active suspension
CONSTANT_SPEED_MODE = "limited"
FOLDER = "achievable"  # under DIR


# ----------------------------------------------------------------------------------------------- selection


def is_active(row: dict[str, Any]) -> bool:
    """Whether the row is an active design: not passive, not semi-active."""
    return row["source"] != "passive" and row["approach"] != "passive" and row["approach"] not in SEMI_ACTIVE


def usable(row: dict[str, Any]) -> bool:
    """Feasible, with a comfort and an energy."""
    return bool(row["feasible"]) and math.isfinite(row["comfort"]) and math.isfinite(row["energy_drawn"])


def groups(rows: Sequence[dict[str, Any]]) -> dict[tuple[float, str], list[dict[str, Any]]]:
    """The rows by (cargo, road), in the rows' order."""
    out: dict[tuple[float, str], list[dict[str, Any]]] = {}
    for row in rows:
        out.setdefault((float(row["cargo"]), row["road"]), []).append(row)
    return out


def passive_of(group: Sequence[dict[str, Any]]) -> dict[str, Any] | None:
    found = [r for r in group if r["source"] == "passive" and math.isfinite(r["comfort"])]
    return found[0] if found else None


def improvement(comfort: float, passive: float) -> float:
    """How much better than passive's ``comfort`` is (a fraction: 0.2 for 20 % better)."""
    return 1.0 - comfort / passive


def _least(rows: Sequence[dict[str, Any]]) -> dict[str, Any] | None:
    """The row of least energy drawn; a tie goes to the better comfort, then to the name."""
    return min(rows, key=lambda r: (r["energy_drawn"], r["comfort"], r["design"]), default=None)


def least_energy(rows: Sequence[dict[str, Any]], targets: Sequence[float] = TARGETS) -> list[dict[str, Any]]:
    """At each cargo and road with a passive row, for each target: the feasible active design of least energy
    drawn whose comfort is at most (1 − target) times passive's, or none (``design`` None); and the best
    improvement a feasible active design reaches there (``best``, with its design ``best_design``)."""
    out = []
    for (cargo, road), group in groups(rows).items():
        passive = passive_of(group)
        if passive is None:
            continue
        active = [r for r in group if is_active(r) and usable(r)]
        best = min(active, key=lambda r: (r["comfort"], r["energy_drawn"], r["design"]), default=None)
        for target in targets:
            limit = (1.0 - target) * passive["comfort"]
            chosen = _least([r for r in active if r["comfort"] <= limit])
            out.append(
                {
                    "cargo": cargo,
                    "road": road,
                    "target": float(target),
                    "passive_comfort": passive["comfort"],
                    "design": chosen["design"] if chosen else None,
                    "comfort": chosen["comfort"] if chosen else math.nan,
                    "improvement": improvement(chosen["comfort"], passive["comfort"]) if chosen else math.nan,
                    "energy_drawn": chosen["energy_drawn"] if chosen else math.nan,
                    "best_design": best["design"] if best else None,
                    "best": improvement(best["comfort"], passive["comfort"]) if best else math.nan,
                    "row": chosen,
                }
            )
    return out


def _dominates(a: dict[str, Any], b: dict[str, Any]) -> bool:
    return (
        a["comfort"] <= b["comfort"]
        and a["energy_drawn"] <= b["energy_drawn"]
        and (a["comfort"] < b["comfort"] or a["energy_drawn"] < b["energy_drawn"])
    )


def skyhook_places(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """Each skyhook design at each cargo and road that no other usable skyhook design there dominates (where none
    is usable, the most comfortable, for its reason): its improvement and energy, the least energy a feasible active
    design of at least its comfort draws (``active_energy``, its design ``active_design``; None where none rides
    as well), and whether a feasible active design dominates it."""
    out = []
    for (cargo, road), group in groups(rows).items():
        passive = passive_of(group)
        skyhook = [r for r in group if r["approach"] in SEMI_ACTIVE]
        good = [r for r in skyhook if usable(r)]
        shown = [r for r in good if not any(_dominates(o, r) for o in good if o is not r)]
        if skyhook and not good:  # none feasible: the most comfortable, for its reason
            shown = [min(skyhook, key=lambda r: r["comfort"] if math.isfinite(r["comfort"]) else math.inf)]
        active = [r for r in group if is_active(r) and usable(r)]
        for row in shown:
            place: dict[str, Any] = {
                "cargo": cargo,
                "road": road,
                "design": row["design"],
                "feasible": usable(row),
                "reason": row.get("reason", ""),
                "skyhook_designs": len(skyhook),
                "comfort": row["comfort"],
                "improvement": improvement(row["comfort"], passive["comfort"]) if passive else math.nan,
                "energy_drawn": row["energy_drawn"],
                "active_design": None,
                "active_energy": math.nan,
                "dominated": False,
                "verdict": "infeasible" if not usable(row) else "no active design rides as well",
            }
            if usable(row):
                equal = _least([r for r in active if r["comfort"] <= row["comfort"]])
                place["dominated"] = any(_dominates(r, row) for r in active)
                if equal is not None:
                    place["active_design"], place["active_energy"] = equal["design"], equal["energy_drawn"]
                    difference = equal["energy_drawn"] - row["energy_drawn"]
                    more = "active needs more" if difference > 0 else "active needs less"
                    place["verdict"] = "the same" if difference == 0 else more
            out.append(place)
    return out


def chosen(selection: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """The designs :func:`least_energy` chose, once each (by design, cargo and road), with the targets they meet
    (``targets``) and their row (``row``)."""
    out: dict[tuple, dict[str, Any]] = {}
    for item in selection:
        if item["row"] is None:
            continue
        key = (item["design"], item["cargo"], item["road"])
        out.setdefault(key, {"row": item["row"], "targets": []})["targets"].append(item["target"])
    return list(out.values())


# ----------------------------------------------------------------------------------------- designs and runs


def resolve_design(row: dict[str, Any], rows: Sequence[dict[str, Any]], folder: Path) -> ControllerDesign:
    """The design a search row ran: passive and the shipped designs by name, a searched one from the search's
    ``designs/`` (every design on a front is written there) or else made again from its family and grid point
    (:func:`mjsusp.study.pareto.candidates`: a family's first n designs are the same in every search)."""
    if row["source"] in ("passive", "thesis"):
        return load_design(row["design"])
    path = folder / "designs" / f"{row['design']}.toml"
    if path.is_file():
        return load_design(path)
    same = {r["design"] for r in rows if r["approach"] == row["approach"] and r["cargo"] == row["cargo"]}
    settings = pareto.Settings(cargos=(float(row["cargo"]),), designs=len(same), families=(row["approach"],))
    for candidate in pareto.candidates(settings):
        if candidate.name == row["design"] and candidate.cargo == row["cargo"]:
            return candidate.design()
    raise RuntimeError(f"design {row['design']} at {row['cargo']:g} kg is neither in {folder / 'designs'} nor made")


def constant_speed_design(design: ControllerDesign, cargo: float) -> ControllerDesign:
    """The design as the constant-speed modes can run it: itself, or, with integral action or another plant than
    the thesis's, its weights on the thesis's plant designed at ``cargo``, without integral action or a schedule
    (named ``<name>_unlevelled``)."""
    if design.integral is None and design.plant == DEFAULT_PLANT:
        return design
    changes = dict(plant=DEFAULT_PLANT, integral=None, schedule=None, design_cargo=float(cargo))
    if design.approach == "mpc":  # its plan is made on its LQR twin: unlevelled alike
        twin = dataclasses.replace(design.parameters.lqr, **changes)
        changes["parameters"] = dataclasses.replace(design.parameters, lqr=twin)
    return dataclasses.replace(design, name=f"{design.name}_unlevelled", **changes)


def _spec(design: ControllerDesign, row: dict[str, Any], mode: str, dt: float) -> RunSpec:
    return RunSpec(
        controller=design,
        cargo=float(row["cargo"]),
        road=row["road"],
        speed=float(row["speed"]),
        duration=float(row["duration"]),
        mode=mode,
        seed=int(row["seed"]),
        dt=dt,
    )


def _summaries(specs: Sequence[RunSpec], folder: Path, scheduler, progress) -> list[dict[str, Any] | None]:
    """The runs' summaries through the sweep in ``folder`` (None for a run that diverged)."""
    from mjsusp.study import sweep

    diverged = pareto.simulate(specs, folder, scheduler, progress)
    store = sweep.Store(folder)
    keys = [sweep.run_key(spec) for spec in specs]
    return [None if key in diverged else store.get(key)["summary"] for key in keys]


def run_chosen(
    picked: Sequence[dict[str, Any]],
    rows: Sequence[dict[str, Any]],
    search: Path,
    out: Path,
    dt: float,
    scheduler: str | None = None,
    progress: bool | None = None,
) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """The chosen designs and passive, at each of their cargos and roads, at constant speed and in the complex
    model (the module's docstring): the rows of ``constant_speed.csv`` and ``complex_model.csv``."""
    cases = []  # (pareto row, the design it ran, targets)
    for cargo, road in groups([p["row"] for p in picked]):
        passive = passive_of(groups(rows)[(cargo, road)])
        cases.append((passive, load_design("passive"), []))
        for item in picked:
            if (item["row"]["cargo"], item["row"]["road"]) == (cargo, road):
                cases.append((item["row"], resolve_design(item["row"], rows, search), item["targets"]))
    constant_specs = [_spec(constant_speed_design(d, r["cargo"]), r, CONSTANT_SPEED_MODE, dt) for r, d, _ in cases]
    complex_specs = [_spec(d, r, pareto.MODE, dt) for r, d, _ in cases]
    with progress_section(f"{len(cases)} runs at constant speed ({CONSTANT_SPEED_MODE})"):
        constant = _summaries(constant_specs, out / "constant_speed", scheduler, progress)
    with progress_section(f"{len(cases)} runs in the complex model ({pareto.MODE})"):
        driving = _summaries(complex_specs, out / "complex_model", scheduler, progress)
    constant_rows, complex_rows = [], []
    passive_constant = passive_complex = None
    for (row, _, targets), spec, summary, drive in zip(cases, constant_specs, constant, driving):
        base = {
            "design": row["design"],
            "road": row["road"],
            "cargo": float(row["cargo"]),
            "targets": " ".join(f"{100 * t:.0f}%" for t in targets),
        }
        if row["source"] == "passive":
            passive_constant, passive_complex = summary, drive
        constant_rows.append(base | {"ran_as": spec.design().name} | _constant_figures(summary, passive_constant))
        complex_rows.append(base | _complex_figures(drive, passive_complex, row))
    return constant_rows, complex_rows


def _constant_figures(summary: dict[str, Any] | None, passive: dict[str, Any] | None) -> dict[str, Any]:
    if summary is None or passive is None:
        return {"diverged": True}
    energy, recoverable = summary["energy"], passive["energy"]["damper_recoverable"]
    net = energy["actuator_drawn"] - energy["damper_recoverable"]
    return {
        "diverged": False,
        "comfort": summary["comfort"],
        "comfort_vs_passive": summary["comfort"] / passive["comfort"],
        "drawn_J": energy["actuator_drawn"],
        "recoverable_J": energy["damper_recoverable"],
        "net_J": net,
        "vs_passive_J": net + recoverable,
        "dampers_J": energy["damper_f"] + energy["damper_r"],
    }


def cost_per_metre(summary: dict[str, Any]) -> tuple[float, float]:
    """A complex-model run's cost, J/m (= kJ/km): the engine's work plus the actuators' supply, and the same less
    what regenerative dampers would recover."""
    energy, distance = summary["energy"], summary["driving"]["distance"]
    total = (energy["engine"] + energy["actuator_drawn"]) / distance
    return total, total - energy["damper_recoverable"] / distance


def _complex_figures(
    summary: dict[str, Any] | None, passive: dict[str, Any] | None, row: dict[str, Any]
) -> dict[str, Any]:
    if summary is None or passive is None:
        return {"diverged": True}
    energy, distance = summary["energy"], summary["driving"]["distance"]
    total, regenerative = cost_per_metre(summary)
    passive_total, passive_regenerative = cost_per_metre(passive)
    return {
        "diverged": False,
        "comfort": summary["comfort"],
        "comfort_vs_passive": summary["comfort"] / passive["comfort"],
        "drawn_J": energy["actuator_drawn"],
        "distance_m": distance,
        "engine_J_per_m": energy["engine"] / distance,
        "drawn_J_per_m": energy["actuator_drawn"] / distance,
        "total_J_per_m": total,
        "vs_passive_J_per_m": total - passive_total,
        "recoverable_J_per_m": energy["damper_recoverable"] / distance,
        "vs_passive_regenerative_J_per_m": regenerative - passive_regenerative,
        "search_comfort": row["comfort"],
        "search_drawn_J": row["energy_drawn"],
    }


# ------------------------------------------------------------------------------------------ the experiment


def _written_search(out: Path) -> Path | None:
    """Where ``mjsusp experiment pareto`` left its rows in ``out`` (``out`` itself or ``out/pareto``), if it did."""
    for folder in (out, out / "pareto"):
        if (folder / "pareto.csv").is_file():
            return folder
    return None


def study(
    out: Path,
    settings: pareto.Settings = REPRODUCE,
    scheduler: str | None = None,
    progress: bool | None = None,
    targets: Sequence[float] = TARGETS,
    reuse: bool = True,
) -> dict[str, Any]:
    """Everything the section reports (module's docstring), its tables also as CSV in ``out/achievable``.

    The rows are the ones ``mjsusp experiment pareto`` left in ``out`` when ``reuse`` and there are some; else
    the search runs at ``settings`` into ``out/achievable/search``.
    """
    from mjsusp.study.sweep import write_results

    here = out / FOLDER
    here.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    written = _written_search(out) if reuse else None
    if written is not None:
        search, reused = written, True
        rows = pareto.read_csv(written / "pareto.csv")
    else:
        search, reused = here / "search", False
        with progress_section(f"design search: {describe_settings(settings)}"):
            rows = pareto.run(search, settings, scheduler, progress)
    search_seconds = time.perf_counter() - started
    selection = least_energy(rows, targets)
    places = skyhook_places(rows)
    picked = chosen(selection)
    constant: list[dict[str, Any]] = []
    driving: list[dict[str, Any]] = []
    if picked:
        constant, driving = run_chosen(picked, rows, search, here, settings.dt, scheduler, progress)
    tables = {"targets": selection, "skyhook": places, "constant_speed": constant, "complex_model": driving}
    for name, table in tables.items():
        if table:
            write_results([{k: v for k, v in r.items() if k != "row"} for r in table], here / f"{name}.csv")
    return tables | {
        "rows": rows,
        "search": search,
        "reused": reused,
        "out": out,
        "settings": settings,
        "search_seconds": search_seconds,
        "seconds": time.perf_counter() - started,
    }


def describe_settings(settings: pareto.Settings) -> str:
    """A search's settings in words: designs a family, cargos (kg), roads and each run's duration (s)."""
    return (
        f"{settings.designs} designs a family at {', '.join(f'{c:,.0f}' for c in settings.cargos)} kg on "
        f"{', '.join(settings.roads)}, {settings.duration:g} s each"
    )
