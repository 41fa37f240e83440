"""Report section 3h, what active suspension can achieve: :func:`mjsusp.study.achievable.study`'s answers in
tables and sentences (:mod:`mjsusp.study.achievable` says how each figure is made).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from typing import Any

from mjsusp.model.vehicle import Vehicle
from mjsusp.study.achievable import CONSTANT_SPEED_MODE, FOLDER, describe_settings, groups
from mjsusp.study.pareto_runs import SPEED
from mjsusp.study.pareto_settings import QUICK, REPRODUCE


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


#: kJ/km: the time step's error in a complex-model design's cost against passive at 1 ms, about 1 kJ/km (the full
#: search's 18 000 kg mild design on ISO C, against a regenerative passive truck: +0.8 kJ/km at 1 ms, −0.3 and −0.1
#: at 0.5 and 0.25 ms; ``scripts/step_error.py``), doubled: a difference within it is a tie at this step.
STEP_ERROR_KJ_KM = 2.0


def _tied(active: Sequence[dict[str, Any]], key: str) -> str:
    """ "; within the time step's error of passive: …" for the designs whose ``key`` (J/m = kJ/km) is that close."""
    tied = [r for r in active if abs(r[key]) < STEP_ERROR_KJ_KM]
    if not tied:
        return ""
    names = ", ".join(f"{r['design']} ({_where(r['cargo'], r['road'])})" for r in tied)
    return f"; within the time step's error of passive (±{STEP_ERROR_KJ_KM:g} kJ/km at 1 ms), a tie: {names}"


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
        f"* With the engine paying, per km, {_cheaper(active, 'vs_passive_J_per_m', 'design', per_km)}"
        f"{_tied(active, 'vs_passive_J_per_m')}.",
        "* Were both trucks' dampers regenerative too (as at constant speed: engine + supply − recoverable, "
        f"against passive's engine − recoverable), {regenerative}{_tied(active, 'vs_passive_regenerative_J_per_m')}.",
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


def _preview_lines(rows: Sequence[dict[str, Any]]) -> list[str]:
    """What road preview changes in the answers: the least energy for each target by the designs with a road sensor
    (the ``*_preview`` families) and by those without, at each cargo and road (none with a sensor: no lines)."""
    from mjsusp.study.achievable import least_energy
    from mjsusp.study.tables import markdown_table

    def sensed(row: dict[str, Any]) -> bool:
        return str(row["approach"]).endswith("_preview")

    if not any(sensed(r) for r in rows):
        return []
    passive = [r for r in rows if r["source"] == "passive"]
    with_sensor = least_energy(passive + [r for r in rows if sensed(r)])
    without = least_energy(passive + [r for r in rows if not sensed(r) and r["source"] != "passive"])
    table = []
    for a, b in zip(with_sensor, without):
        cell = lambda x: "none reaches it" if x["design"] is None else f"{x['energy_drawn'] / 1e3:.2f} ({x['design']})"  # noqa: E731
        table.append({"road": a["road"], "cargo_kg": a["cargo"], "target": f"{100 * a['target']:.0f} % better",
                      "with_preview_kJ": cell(a), "without_kJ": cell(b)})  # fmt: skip
    cheaper = sum(
        1 for a, b in zip(with_sensor, without)
        if a["design"] is not None and (b["design"] is None or a["energy_drawn"] < b["energy_drawn"])
    )  # fmt: skip
    reached = sum(1 for a in with_sensor if a["design"] is not None)
    return [
        "**With preview** (the designs with a road sensor, the `*_preview` families, against all the others): the "
        "least energy drawn for each target",
        "",
        markdown_table(table),
        "",
        f"* A preview design reaches {reached} of the {len(table)} targets, and reaches {cheaper} of them on less "
        "energy than any design without preview (or where none without preview reaches it).",
        "",
    ]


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
        *_preview_lines(result["rows"]),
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
        f"{SPEED:g} m/s: the search's own runs, made again): per km, the engine's work and the energy drawn "
        "from the supply; *vs passive* = total − passive's (its engine's work alone).",
        "",
        *_complex_lines(result["complex_model"]),
        "",
        f"The section took {result['seconds']:.0f} s.",
    ]
    return "\n".join(lines)
