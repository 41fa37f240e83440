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
full search: reused, not run again); otherwise a search of this module's own at ``REPRODUCE`` (``QUICK`` with
``--quick``) settings into ``DIR/achievable/search``. The section says which, and at what settings.

Outputs in ``DIR/achievable``: ``targets.csv``, ``skyhook.csv``, ``constant_speed.csv``, ``complex_model.csv``,
and the runs in ``constant_speed/`` and ``complex_model/``.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections import Counter
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from mjsusp.core.progress import section as progress_section
from mjsusp.design.linear import DEFAULT_PLANT
from mjsusp.laws.designs import ControllerDesign, load_design
from mjsusp.model.vehicle import Vehicle
from mjsusp.sim.rollout import RunSpec
from mjsusp.study import pareto

TARGETS = (0.2, 0.4, 0.6)  # comfort better than passive's by these fractions
SEMI_ACTIVE = ("skyhook",)  # approaches that are not active suspension
CONSTANT_SPEED_MODE = "limited"
#: The search reproduce runs when no rows of ``mjsusp experiment pareto`` are there: three cargos, both roads
REPRODUCE = pareto.Settings(duration=15.0, cargos=(0.0, 9000.0, 18000.0), designs=8)
QUICK = pareto.QUICK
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


def _complex_figures(
    summary: dict[str, Any] | None, passive: dict[str, Any] | None, row: dict[str, Any]
) -> dict[str, Any]:
    if summary is None or passive is None:
        return {"diverged": True}
    energy, distance = summary["energy"], summary["driving"]["distance"]
    total = (energy["engine"] + energy["actuator_drawn"]) / distance
    passive_distance = passive["driving"]["distance"]
    passive_total = (passive["energy"]["engine"] + passive["energy"]["actuator_drawn"]) / passive_distance
    regenerative = total - energy["damper_recoverable"] / distance
    passive_regenerative = passive_total - passive["energy"]["damper_recoverable"] / passive_distance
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
    return (
        f"{settings.designs} designs a family at {', '.join(f'{c:,.0f}' for c in settings.cargos)} kg on "
        f"{', '.join(settings.roads)}, {settings.duration:g} s each"
    )


def achievable_experiment(
    out: Path, quick: bool = False, scheduler: str | None = None, progress: bool | None = None
) -> str:
    """``mjsusp experiment achievable`` and reproduce's section 3h (Markdown)."""
    return section(study(out, QUICK if quick else REPRODUCE, scheduler, progress))


# ------------------------------------------------------------------------------------------------ the section


def _pct(fraction: float) -> str:
    return f"{100 * fraction:.1f} %"


def _kj(joules: float) -> str:
    return f"{joules / 1e3:,.2f} kJ"


def _where(cargo: float, road: str) -> str:
    return f"{road}, {cargo:,.0f} kg"


def _rows_note(result: dict[str, Any]) -> str:
    rows, out = result["rows"], result["out"]
    designs = {(r["design"], r["cargo"]) for r in rows}
    searched = Counter((r["approach"], r["cargo"], r["road"]) for r in rows if r["source"] == "search")
    cargos = sorted({float(r["cargo"]) for r in rows})
    roads = list(dict.fromkeys(r["road"] for r in rows))
    durations = sorted({float(r["duration"]) for r in rows})
    speeds = sorted({float(r["speed"]) for r in rows})
    where = (result["search"] / "pareto.csv").relative_to(out)
    thesis = "the thesis's designs " if any(r["source"] == "thesis" for r in rows) else ""
    what = (
        f"{len(designs)} designs (up to {max(searched.values(), default=0)} searched a family at each cargo, "
        f"{thesis}and passive) at {', '.join(f'{c:,.0f}' for c in cargos)} kg on {', '.join(roads)} at "
        f"{', '.join(f'{v:g}' for v in speeds)} m/s, {', '.join(f'{d:g}' for d in durations)} s each, complex model"
    )
    if result["reused"]:
        return (
            f"The rows are those `mjsusp experiment pareto` wrote in `{where}` (reused, not run again): {what}. "
            "Without them the section runs a search of its own"
            f" ({describe_settings(REPRODUCE)}; `--quick`: {describe_settings(QUICK)})."
        )
    return (
        f"The rows come from the design search run here (`{where}`, {result['search_seconds']:.0f} s): {what}. "
        "Rows that `mjsusp experiment pareto --out DIR` (or "
        "`--out DIR/pareto`) left in this folder would be used instead."
    )


def _targets_table(selection: Sequence[dict[str, Any]]) -> str:
    from mjsusp.study.tables import markdown_table

    table = [
        {
            "road": s["road"],
            "cargo_kg": s["cargo"],
            "target": f"{100 * s['target']:.0f} % better",
            "least_drawn_kJ": s["energy_drawn"] / 1e3 if s["design"] else None,
            "design": s["design"] or "none reaches it",
            "its_better_pct": 100 * s["improvement"] if s["design"] else None,
            "best_better_pct": 100 * s["best"] if s["best_design"] else None,
        }
        for s in selection
    ]
    return markdown_table(table, keys=("road",))


def _target_lines(selection: Sequence[dict[str, Any]]) -> list[str]:
    lines = []
    for (cargo, road), group in groups(selection).items():
        parts = []
        for s in group:
            if s["design"]:
                parts.append(
                    f"{100 * s['target']:.0f} %: least drawn {_kj(s['energy_drawn'])} ({s['design']}, "
                    f"{_pct(s['improvement'])} better)"
                )
            else:
                parts.append(f"{100 * s['target']:.0f} %: none reaches it")
        best = group[0]
        reach = (
            f"the best feasible active design, {best['best_design']}, is {_pct(best['best'])} better"
            if best["best_design"]
            else "no active design is feasible"
        )
        if best["best_design"] and best["best"] < 0:
            reach = f"no feasible active design rides better than passive (the best, {best['best_design']}, is "
            reach += f"{_pct(-best['best'])} worse)"
        lines.append(
            f"* **{_where(cargo, road)}** (passive {best['passive_comfort']:.4g} m/s²): "
            + "; ".join(parts)
            + f"; {reach}."
        )
    return lines


def _skyhook_lines(places: Sequence[dict[str, Any]]) -> list[str]:
    from mjsusp.study.tables import markdown_table

    if not places:
        return ["The search has no rows of the semi-active `skyhook` approach: its place is not given."]
    table = [
        {
            "road": p["road"],
            "cargo_kg": p["cargo"],
            "design": p["design"],
            "better_pct": 100 * p["improvement"],
            "drawn_kJ": p["energy_drawn"] / 1e3,
            "active_kJ": p["active_energy"] / 1e3,
            "active_design": p["active_design"] or "–",
            "verdict": p["verdict"],
        }
        for p in places
    ]
    lines = [
        "*Skyhook (semi-active) against the active designs: active_kJ is the least a feasible active design of at "
        "least skyhook's comfort draws.*",
        "",
        markdown_table(table, keys=("road",)),
        "",
    ]
    for p in places:
        where = _where(p["cargo"], p["road"])
        if not p["feasible"]:
            lines.append(
                f"* {where}: no skyhook design is feasible ({p['skyhook_designs']} evaluated); the most comfortable, "
                f"{p['design']} ({_pct(p['improvement'])} better), fails: {p['reason'] or 'no comfort or energy'}."
            )
            continue
        text = (
            f"* {where}: {p['design']} rides {_pct(p['improvement'])} better than passive for {_kj(p['energy_drawn'])}"
        )
        if p["active_design"]:
            text += (
                f"; the least an active design of at least its comfort draws is {_kj(p['active_energy'])} "
                f"({p['active_design']}): {p['verdict']}"
            )
        else:
            text += "; no feasible active design rides as well"
        text += "; an active design dominates it." if p["dominated"] else "; no active design dominates it."
        lines.append(text)
    return lines


def _cheaper(active: Sequence[dict[str, Any]], key: str, name: str, amount) -> str:
    """ "k of n cost less than passive: each with its amount; the others cost a to b more"."""
    cheaper = [r for r in active if r[key] < 0]
    dearer = [r for r in active if r[key] >= 0]
    text = f"{len(cheaper)} of {len(active)} chosen designs cost less than passive"
    if cheaper:
        text += ": " + ", ".join(f"{r[name]} ({_where(r['cargo'], r['road'])}) {amount(r[key])}" for r in cheaper)
    if dearer:
        low, high = min(r[key] for r in dearer), max(r[key] for r in dearer)
        text += f"; the others cost {amount(low)} to {amount(high)} more"
    return text


def _constant_lines(table: Sequence[dict[str, Any]]) -> list[str]:
    from mjsusp.study.tables import markdown_table

    rows = [r for r in table if not r["diverged"]]
    shown = [
        {
            "design": r["ran_as"],
            "road": r["road"],
            "cargo_kg": r["cargo"],
            "better_pct": 100 * (1 - r["comfort_vs_passive"]),
            "drawn_kJ": r["drawn_J"] / 1e3,
            "recoverable_kJ": r["recoverable_J"] / 1e3,
            "net_kJ": r["net_J"] / 1e3,
            "vs_passive_kJ": r["vs_passive_J"] / 1e3,
        }
        for r in rows
    ]
    active = [r for r in rows if r["design"] != "passive"]
    below_zero = [
        f"{r['ran_as']} ({_where(r['cargo'], r['road'])}) {_kj(r['drawn_J'])}" for r in active if r["drawn_J"] < 0
    ]
    lines = [
        markdown_table(shown, keys=("design",)),
        "",
        f"* At constant speed, counting regeneration, {_cheaper(active, 'vs_passive_J', 'ran_as', _kj)}.",
        "* Without regenerative dampers on either truck (passive then costs nothing), a design costs less than "
        f"passive only where it draws less than nothing: {', '.join(below_zero) or 'none does'}.",
    ]
    diverged = [r["design"] for r in table if r["diverged"]]
    return lines + ([f"* Diverged at constant speed: {', '.join(diverged)}."] if diverged else [])


def _complex_lines(table: Sequence[dict[str, Any]]) -> list[str]:
    from mjsusp.study.tables import markdown_table

    rows = [r for r in table if not r["diverged"]]
    shown = [
        {
            "design": r["design"],
            "road": r["road"],
            "cargo_kg": r["cargo"],
            "better_pct": 100 * (1 - r["comfort_vs_passive"]),
            "engine_kJ_km": r["engine_J_per_m"],
            "drawn_kJ_km": r["drawn_J_per_m"],
            "total_kJ_km": r["total_J_per_m"],
            "vs_passive_kJ_km": r["vs_passive_J_per_m"],
        }
        for r in rows
    ]
    active = [r for r in rows if r["design"] != "passive"]

    def per_km(value: float) -> str:
        return f"{value:,.1f} kJ/km"

    regenerative = _cheaper(active, "vs_passive_regenerative_J_per_m", "design", per_km)
    lines = [
        markdown_table(shown, keys=("design",)),
        "",
        f"* With the engine paying, per km, {_cheaper(active, 'vs_passive_J_per_m', 'design', per_km)}.",
        "* Were both trucks' dampers regenerative too (as at constant speed: engine + supply − recoverable, "
        f"against passive's engine − recoverable), {regenerative}.",
    ]
    if rows:
        comfort = max(abs(r["comfort"] / r["search_comfort"] - 1) for r in rows)
        drawn = max(abs(r["drawn_J"] - r["search_drawn_J"]) / max(abs(r["search_drawn_J"]), 1.0) for r in rows)
        lines.append(
            f"* These runs repeat the search's: they reproduce its comfort to {comfort:.1e} and its energy drawn to "
            f"{drawn:.1e} (relative)."
        )
    diverged = [r["design"] for r in table if r["diverged"]]
    return lines + ([f"* Diverged in the complex model: {', '.join(diverged)}."] if diverged else [])


def section(result: dict[str, Any]) -> str:
    """Report section 3h from :func:`study`'s result."""
    actuator = Vehicle().actuator
    picked = [r for r in result["constant_speed"] if r["design"] != "passive"]
    figure = (result["search"] / "pareto.png").relative_to(result["out"])
    lines = [
        "## 3h. What active suspension can achieve",
        "",
        _rows_note(result)
        + " Comfort: the summary's `comfort` (ISO 2631-1 Wk-weighted RMS vertical acceleration of the cab over the "
        "front axle); *better* is 1 − comfort/passive's on the same road at the same cargo. Energy: drawn from the "
        f"actuators' supply over the run, at motoring efficiency {actuator.motoring_efficiency:g} and regenerating "
        f"efficiency {actuator.regenerating_efficiency:g} (the vehicle's `[actuator]`), less what it got back. "
        "*Active* designs are all but passive and skyhook; only feasible ones count (pitch-stable, tire load no "
        "worse than passive's, suspension within the bushings' travel). `mjsusp/study/achievable.py` says how each "
        f"figure is made; the tables are also in `{FOLDER}/*.csv`.",
        "",
        f"![comfort against energy]({figure})",
        "",
        "**The least energy for 20, 40 and 60 % better comfort than passive** (*best* is the most a feasible active "
        "design improves on passive there)",
        "",
        _targets_table(result["targets"]),
        "",
        *_target_lines(result["targets"]),
        "",
        "**Where skyhook sits**",
        "",
        *_skyhook_lines(result["skyhook"]),
        "",
    ]
    if not picked:
        lines.append("No design meets a target, so none is run again at constant speed or in the complex model.")
        return "\n".join(lines)
    lines += [
        "**Does a chosen design cost less than passive once regeneration is counted? Constant speed** "
        f"(`{CONSTANT_SPEED_MODE}` mode, the search's roads, speed, duration and cargos). Passive draws nothing from "
        "a supply, but regenerative dampers in place of its dampers would give back *recoverable* "
        f"({actuator.regenerating_efficiency:g} of the damper work). So both trucks are counted with regenerative "
        "dampers: *net* = drawn − recoverable (the actuators' own regeneration is in drawn), passive's net = −its "
        "recoverable, and a design *costs less than passive* when *vs passive* = its net − passive's net is below 0. "
        "A levelled design (integral action) runs here as its weights on the thesis's plant designed at the cargo "
        "without integral action (`_unlevelled`; the constant-speed modes refuse integral action).",
        "",
        *_constant_lines(result["constant_speed"]),
        "",
        "**The complex model, the engine paying** (nonlinear mode, cruise control holding "
        f"{pareto.SPEED:g} m/s: the search's own runs, made again): per km, the engine's work and the energy drawn "
        "from the supply; *vs passive* = total − passive's (its engine's work alone).",
        "",
        *_complex_lines(result["complex_model"]),
        "",
        f"The section took {result['seconds']:.0f} s.",
    ]
    return "\n".join(lines)
