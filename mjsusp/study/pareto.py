"""Comfort against energy: a search of the LQR weights and its Pareto front (``mjsusp experiment pareto``).

What is measured
----------------
* **Comfort** is the summary's ``comfort``: the ISO 2631-1 Wk-weighted RMS vertical acceleration of the cab over
  the front axle (``zddot_sf``), m/s², over every physics step (:meth:`mjsusp.sim.recorders.StatisticsRecorder.
  comfort`). The driver of a heavy truck sits over the front axle, and there the body's pitch adds to its heave;
  the CG, between the axles, has no seat and feels the least of the pitch.
* **Energy** is ``energy.actuator_drawn``: what both actuators drew from their supply, J, with the vehicle's
  ``[actuator]`` efficiencies (less what it got back).
* **Constraints.** A design is *feasible* when its LQR problem has a stabilising solution at the run's cargo, its
  closed loop holds the truck up in pitch in the complex model (:func:`mjsusp.design.pitch_stability.pitch_stability`:
  a design
  that does not leans on the bushings), its run does not diverge, its dynamic tire load coefficient (DTLC,
  :func:`mjsusp.analysis.metrics.dynamic_tire_load_coefficient`, from the trace) is no worse than the passive truck's at
  either axle, on the same road at the same cargo, and its suspension working space (the largest \\|deflection\\|
  over every physics step, the summary's ``peak.susp_defl_*``) stays inside the bushings' travel
  (``vehicle.bushings.travel_front``/``_rear``) at both axles. The CSV's ``dtlc`` and ``sws`` are the worse axle's.
* **The front.** ``on_front`` is true exactly for the feasible designs that no other feasible design of the same
  cargo and road dominates: none has comfort ≤ and energy ≤ with one of them <. Passive (energy 0), the thesis's
  designs and the semi-active skyhook designs (energy 0: they draw nothing from the supply) take part like any
  other; a skyhook design more comfortable than passive takes passive's place on the front.

The search
----------
Each family of designs is searched on a designed grid of log-scaled weights. The acceleration weight of Z̈s (Z̈cg)
stays 1 (LQR gains do not change when every weight is scaled alike); the state weights are the thesis's
ride-quality set times 10^b on the body's velocities (Żs; Żcg and θ̇), times 10^w on the rest (the deflections and
the wheels' velocities), and for the half car ρ1 = 10^p on θ̈. In these coordinates the thesis's sets lie at
(b, w[, p]) = (0, 0[, 0]) (ride quality), ≈ (0.8, 0.7) (road holding), ≈ (0.8, 2.7) (heavily road holding), and
ride-quality-pitch at p = 1.3. The candidates are a scrambled Sobol sample (seeded: ``SEARCH_SEED``) of the box
that holds the thesis's sets with a decade's margin each way, taken from the thesis's sets outward: in order of
their distance to the nearest set, each at least half a decade from the sets and from the designs before it.
The first n designs of a family are therefore the same in every search, the quick one included.

Families: ``quarter`` and ``half`` (the thesis's plant, gains designed at the cargo of the run), and for each
approach with a shipped levelled design (``controllers/*_levelled.toml`` with ``plant = "driving"``),
``<approach>_levelled``: that file's plant, integral action and gain schedule with the searched weights. The
shipped designs (source ``thesis``) and passive are evaluated beside them.

The semi-active family ``skyhook`` (:mod:`mjsusp.laws.skyhook`; ``controllers/skyhook.toml``'s damper range) searches
s = log10(c_sky/b), the skyhook damping in decades of the passive damper's b, both axles alike: ``min(designs,
SKYHOOK_DESIGNS)`` points (3 quick, 6 full) of a seeded Sobol sample of ``SKYHOOK_BOX`` taken outward from the
shipped design's s (:func:`outward`), which is evaluated beside them (source ``shipped``); s is in ``log10_sky``.

Every run is a complex-model run (``mode = "nonlinear"``) through the sweep (:func:`mjsusp.study.sweep.run_sweep`: one
stored run a configuration under ``DIR/sweep``, resumable, batched, dask with ``scheduler``). Runs that diverge
are named in ``DIR/sweep/diverged.json`` and not run again.

Outputs: ``DIR/pareto.csv`` (one row per design evaluated at each cargo and road), ``DIR/pareto.png`` and
``DIR/designs/<design>.toml`` for every design on a front: ``mjsusp simulate --controller FILE`` with the row's
cargo, road, speed, duration, seed and mode gives the row's ``comfort`` and ``energy_drawn``. The figure marks
passive (a star), the thesis's designs (red squares) and the skyhook designs (green triangles, the shipped one
large).
"""

from __future__ import annotations

import csv
import io
import json
import math
import time
import tomllib
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from mjsusp.core.errors import InputError, SimulationDiverged
from mjsusp.core.files import write_atomically
from mjsusp.core.resources import controllers_dir
from mjsusp.design.weights import WEIGHT_SETS
from mjsusp.laws.designs import DEFAULT_FORCE_LIMIT, DEFAULT_POWER_LIMITS, ControllerDesign, design_from_dict
from mjsusp.model.vehicle import FRONT_AXLE, REAR_AXLE, Vehicle
from mjsusp.sim.spec import RunSpec

SPEED = 20.0  # m/s
MODE = "nonlinear"
SEED = 0  # the roads' seed
SEARCH_SEED = 2631  # the Sobol sample's
POOL = 256  # Sobol points the designs are taken from
MARGIN = 1.0  # decades beyond the thesis's sets on every side of the box
SPACING = 0.5  # decades between the designs of a family at least (search_points)
#: State indices of the body's velocities in each model's state order (eq 5-14: Żs; eq 6-23: θ̇, Żcg)
BODY_VELOCITIES = {"quarter": (1,), "half": (1, 5)}
RIDE_QUALITY = {"quarter": WEIGHT_SETS[("quarter", "ride_quality")], "half": WEIGHT_SETS[("half", "ride_quality")]}
#: The skyhook family: designs at most, the box of s = log10(c_sky/b) (decades; 0.3 to 30 times the passive
#: damper's b) and the spacing of its grid (decades)
SKYHOOK_DESIGNS = 6
SKYHOOK_BOX = (-0.5, 1.5)
SKYHOOK_SPACING = 0.15
PASSIVE_DAMPING = (FRONT_AXLE.suspension_damping, REAR_AXLE.suspension_damping)  # N s/m, the unit of c_sky
COLUMNS = (
    "design", "approach", "source", "cargo", "road", "speed", "duration", "seed", "mode", "comfort",
    "comfort_vs_passive", "energy_drawn", "dtlc", "dtlc_f", "dtlc_r", "sws", "sws_f", "sws_r", "feasible",
    "on_front", "reason", "log10_body", "log10_wheel", "log10_pitch", "log10_sky",
)  # fmt: skip


@dataclass(frozen=True)
class Settings:
    """What a search runs: ``designs`` searched designs per family at each cargo, on each road, ``duration`` s."""

    duration: float = 30.0
    cargos: tuple[float, ...] = (0.0, 9000.0, 18000.0)
    roads: tuple[str, ...] = ("iso-C", "rough")
    designs: int = 16
    families: tuple[str, ...] | None = None  # None: every family there is
    thesis: bool = True  # evaluate the shipped designs too
    dt: float = 0.001


FULL = Settings()
QUICK = Settings(duration=8.0, cargos=(0.0, 18000.0), designs=3)


@dataclass(frozen=True)
class Family:
    """Designs searched alike: ``approach`` (quarter or half) and the design file's other keys (``template``)."""

    name: str
    approach: str
    template: dict[str, Any] = field(default_factory=dict)

    @property
    def scheduled(self) -> bool:
        return bool(self.template.get("schedule", False))


@dataclass(frozen=True)
class Candidate:
    """A design to evaluate at one cargo: its data (a design file's contents), family, source and grid point."""

    data: dict[str, Any]
    name: str
    approach: str
    source: str
    cargo: float
    point: tuple[float, ...] = ()
    text: str | None = None  # a shipped design's file as it is

    def design(self) -> ControllerDesign:
        return design_from_dict(self.data, self.name)


# ------------------------------------------------------------------------------------------- the grid


def families() -> list[Family]:
    """quarter, half, ``<approach>_levelled`` for each approach with a shipped levelled design, and ``skyhook`` with
    the shipped skyhook design's damper range (``template``: its ``[skyhook]`` b_min and b_max)."""
    found = [Family("quarter", "quarter"), Family("half", "half")]
    for approach in ("quarter", "half"):
        paths = sorted(controllers_dir().glob(f"*_{approach}_levelled.toml"))
        for path in sorted(paths, key=lambda p: not p.name.startswith("ride_quality_")):  # ride quality's first
            data = _read_toml(path)
            if data.get("plant") == "driving" and data.get("approach") == approach:
                keys = ("variant", "plant", "integral", "schedule", "schedule_cargos", "force_limit", "power_limit")
                template = {k: data[k] for k in keys if k in data}
                found.append(Family(f"{approach}_levelled", approach, template))
                break
    path = controllers_dir() / "skyhook.toml"
    if path.is_file():
        data = _read_toml(path)
        table = data.get("skyhook")
        if data.get("approach") == "skyhook" and isinstance(table, dict):
            found.append(Family("skyhook", "skyhook", {"b_min": table.get("b_min"), "b_max": table.get("b_max")}))
    return found


def skyhook_point(c_sky: Sequence[float]) -> float:
    """A design's c_sky (front, rear; N s/m) in the skyhook family's coordinate s = log10(c_sky/b), the front's."""
    return float(math.log10(c_sky[0] / PASSIVE_DAMPING[0]))


def skyhook_points(count: int) -> list[float]:
    """The first ``count`` points s of the skyhook family, from the shipped design's outward (:func:`outward`)."""
    shipped = _read_toml(controllers_dir() / "skyhook.toml")["skyhook"]["c_sky"]
    return [p[0] for p in outward([(skyhook_point(shipped),)], [SKYHOOK_BOX[0]], [SKYHOOK_BOX[1]], count,
                                  SKYHOOK_SPACING)]  # fmt: skip


def skyhook_damping(point: float) -> list[float]:
    """c_sky (front, rear; N s/m) at the skyhook family's point s: 10^s times the passive dampers'."""
    return [float(10.0**point * b) for b in PASSIVE_DAMPING]


def thesis_point(approach: str, name: str) -> tuple[float, ...]:
    """A thesis weight set in the search's coordinates: (b, w) or (b, w, p), decades about ride quality."""
    values, base = WEIGHT_SETS[(approach, name)], RIDE_QUALITY[approach]
    ratios = np.log10(np.array(values.states) / np.array(base.states))
    body = np.array([i in BODY_VELOCITIES[approach] for i in range(len(ratios))])
    point = (float(np.mean(ratios[body])), float(np.mean(ratios[~body])))
    return point + ((float(math.log10(values.accelerations[1])),) if approach == "half" else ())


def search_points(approach: str, count: int) -> list[tuple[float, ...]]:
    """The first ``count`` grid points of ``approach``, from the thesis's sets outward: the Sobol points in order of
    their distance to the nearest thesis set, each kept if it lies ``SPACING`` decades or more from the sets and
    from every point kept before it (then half that spacing, should the pool run out)."""
    thesis = np.array([thesis_point(a, n) for a, n in WEIGHT_SETS if a == approach])
    return outward(thesis, thesis.min(axis=0) - MARGIN, thesis.max(axis=0) + MARGIN, count, SPACING)


def outward(
    references: Sequence[Sequence[float]], low: Sequence[float], high: Sequence[float], count: int, spacing: float
) -> list[tuple[float, ...]]:
    """``count`` points of a scrambled Sobol sample (``SEARCH_SEED``, ``POOL`` points) of the box ``low`` … ``high``,
    in order of their distance to the nearest of ``references``, each kept if it lies ``spacing`` or more from the
    references and from every point kept before it (then half that spacing, should the pool run out)."""
    from scipy.stats import qmc

    references = np.array(references, dtype=float)
    pool = qmc.scale(qmc.Sobol(references.shape[1], scramble=True, seed=SEARCH_SEED).random(POOL), low, high)
    distance = np.min(np.linalg.norm(pool[:, None, :] - references[None, :, :], axis=2), axis=1)
    order = np.argsort(distance, kind="stable")
    chosen: list[int] = []
    while len(chosen) < min(count, POOL):
        for index in order:
            if len(chosen) == count:
                break
            kept = np.vstack([references, pool[chosen]])
            if index not in chosen and np.min(np.linalg.norm(kept - pool[index], axis=1)) >= spacing:
                chosen.append(int(index))
        spacing /= 2.0
    return [tuple(round(float(v), 6) for v in pool[i]) for i in chosen]


def weights_at(approach: str, point: Sequence[float]) -> dict[str, list[float]]:
    """The ``[weights]`` table of grid point ``point`` (b, w[, p])."""
    base = RIDE_QUALITY[approach]
    states = [
        float(value * 10.0 ** (point[0] if i in BODY_VELOCITIES[approach] else point[1]))
        for i, value in enumerate(base.states)
    ]
    accelerations = [1.0] + ([float(10.0 ** point[2])] if approach == "half" else [])
    return {"accelerations": accelerations, "states": states}


def searched(family: Family, settings: Settings, cargo: float) -> list[Candidate]:
    """The family's searched designs at ``cargo`` (designed there, unless the family's gains are scheduled or it is
    the skyhook family, whose designs have no design cargo)."""
    if family.approach == "skyhook":
        tables = [
            ({"c_sky": skyhook_damping(s)} | family.template, s)
            for s in skyhook_points(min(settings.designs, SKYHOOK_DESIGNS))
        ]
        return [Candidate({"approach": "skyhook", "skyhook": table}, f"skyhook_{i:03d}", family.name, "search",
                          float(cargo), (s,)) for i, (table, s) in enumerate(tables)]  # fmt: skip
    out = []
    for index, point in enumerate(search_points(family.approach, settings.designs)):
        data: dict[str, Any] = {"approach": family.approach, "weights": weights_at(family.approach, point)}
        data |= family.template
        name = f"{family.name}_{index:03d}"
        if not family.scheduled:
            data["design_cargo"] = float(cargo)
            data.setdefault("force_limit", {"enabled": True, "max": DEFAULT_FORCE_LIMIT})
            data.setdefault(
                "power_limit", {"enabled": True, "front": DEFAULT_POWER_LIMITS[0], "rear": DEFAULT_POWER_LIMITS[1]}
            )
            name += f"_{cargo:.0f}kg"
        out.append(Candidate(data, name, family.name, "search", float(cargo), point))
    return out


def shipped(cargo: float, names: Sequence[str]) -> list[Candidate]:
    """Passive and the shipped designs of ``names`` (the families), as candidates at ``cargo``."""
    out = []
    for path in sorted(controllers_dir().glob("*.toml")):
        data = _read_toml(path)
        approach = data.get("approach")
        levelled = data.get("plant") == "driving"
        family = "passive" if approach == "passive" else f"{approach}_levelled" if levelled else approach
        if family != "passive" and family not in names:
            continue
        source = {"passive": "passive", "skyhook": "shipped"}.get(family, "thesis")
        point = (skyhook_point(data["skyhook"]["c_sky"]),) if family == "skyhook" else ()
        text = path.read_text(encoding="utf-8")
        out.append(Candidate(data, path.stem, family, source, float(cargo), point, text=text))
    return out


def candidates(settings: Settings) -> list[Candidate]:
    """Every design the search evaluates, at every cargo (``thesis = False`` leaves out the shipped designs but
    passive)."""
    chosen = [f for f in families() if settings.families is None or f.name in settings.families]
    names = [f.name for f in chosen]
    out = []
    for cargo in settings.cargos:
        out += [c for c in shipped(cargo, names) if settings.thesis or c.source == "passive"]
        for family in chosen:
            out += searched(family, settings, cargo)
    return out


# ------------------------------------------------------------------------------------------- the runs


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
    for group in _groups(rows).values():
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


def _groups(rows: Sequence[dict[str, Any]]) -> dict[tuple, list[dict[str, Any]]]:
    groups: dict[tuple, list[dict[str, Any]]] = {}
    for row in rows:
        groups.setdefault((row["cargo"], row["road"]), []).append(row)
    return groups


# ---------------------------------------------------------------------------------------- the outputs


def design_toml(candidate: Candidate, comment: str = "") -> str:
    """A design file for ``candidate`` that :func:`mjsusp.laws.designs.load_design` reads back as the same design."""
    if candidate.text is not None:
        return candidate.text
    lines = [f"# {line}" for line in comment.splitlines()]
    tables = {k: v for k, v in candidate.data.items() if isinstance(v, dict)}
    for key, value in candidate.data.items():
        if key not in tables:
            lines.append(f"{key} = {_toml_value(value)}")
    for key, table in tables.items():
        lines += ["", f"[{key}]"] + [f"{k} = {_toml_value(v)}" for k, v in table.items()]
    return "\n".join(lines) + "\n"


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, float):
        return repr(value)  # the shortest text that reads back as the same double
    if isinstance(value, int):
        return str(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise TypeError(f"no TOML form for {value!r}")


def write_csv(rows: Sequence[dict[str, Any]], path: Path) -> None:
    text = io.StringIO()
    writer = csv.DictWriter(text, fieldnames=COLUMNS, lineterminator="\n", extrasaction="ignore")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: (repr(v) if isinstance(v, float) else v) for k, v in row.items()})
    write_atomically(path, text.getvalue())


def read_csv(path: Path) -> list[dict[str, Any]]:
    """``pareto.csv`` back as rows of numbers and booleans."""
    numbers = {"cargo", "speed", "duration", "comfort", "comfort_vs_passive", "energy_drawn", "dtlc", "dtlc_f"}
    numbers |= {"dtlc_r", "sws", "sws_f", "sws_r", "log10_body", "log10_wheel", "log10_pitch", "log10_sky"}
    rows = []
    with open(path, encoding="utf-8", newline="") as stream:
        for raw in csv.DictReader(stream):
            row: dict[str, Any] = dict(raw)
            for key in numbers:
                row[key] = float(row[key])
            row["seed"] = int(row["seed"])
            row["feasible"] = row["feasible"] == "True"
            row["on_front"] = row["on_front"] == "True"
            rows.append(row)
    return rows


def write_designs(rows: Sequence[dict[str, Any]], chosen: Sequence[Candidate], folder: Path) -> list[Path]:
    """``folder/<design>.toml`` for every design on a front."""
    by_name = {(c.name, c.cargo): c for c in chosen}
    written = []
    for row in rows:
        if not row["on_front"]:
            continue
        candidate = by_name[(row["design"], row["cargo"])]
        path = folder / f"{candidate.name}.toml"
        if path in written:
            continue
        sky = candidate.approach == "skyhook"
        coordinates = "s = log10(c_sky/b)" if sky else "(b, w[, p])"
        unit = "decades of the passive damping b" if sky else "decades about the thesis's ride-quality weights"
        where = f"grid point {coordinates} = {candidate.point} ({unit}; mjsusp/study/pareto.py)"
        comment = (
            f"Found by mjsusp experiment pareto: family {candidate.approach}, {where}.\n"
            f"On the comfort-energy front at {row['cargo']:g} kg on {row['road']} at {row['speed']:g} m/s."
        )
        folder.mkdir(parents=True, exist_ok=True)
        write_atomically(path, design_toml(candidate, comment))
        written.append(path)
    return written


SKYHOOK_COLOUR = "tab:green"  # the skyhook designs' triangles in pareto.png


def write_figure(rows: Sequence[dict[str, Any]], path: Path) -> Path:
    """The front per cargo (columns) and road (rows): every feasible design, the front, passive, the thesis's designs
    and the skyhook designs (green triangles: the shipped one large, an infeasible one hollow)."""
    from mjsusp.study.figures import pyplot

    plt = pyplot()
    roads = list(dict.fromkeys(r["road"] for r in rows))
    cargos = list(dict.fromkeys(r["cargo"] for r in rows))
    figure, axes = plt.subplots(len(roads), len(cargos), figsize=(4.2 * len(cargos), 3.4 * len(roads)), squeeze=False)
    colours = {}
    for (cargo, road), group in _groups(rows).items():
        ax = axes[roads.index(road)][cargos.index(cargo)]
        for row in group:
            if row["approach"] == "skyhook":
                if math.isfinite(row["comfort"]):
                    size = 10 if row["source"] == "shipped" else 6
                    face = SKYHOOK_COLOUR if row["feasible"] else "none"
                    ax.plot(row["energy_drawn"] / 1e3, row["comfort"], "^", ms=size, mec=SKYHOOK_COLOUR, mfc=face)
            elif row["feasible"] and row["source"] == "search":
                colour = colours.setdefault(row["approach"], f"C{len(colours)}")
                ax.plot(row["energy_drawn"] / 1e3, row["comfort"], "o", ms=4, color=colour, alpha=0.7)
            elif row["source"] == "search" and math.isfinite(row["comfort"]):
                ax.plot(row["energy_drawn"] / 1e3, row["comfort"], "x", ms=4, color="0.7")
        on = sorted((r for r in group if r["on_front"]), key=lambda r: r["energy_drawn"])
        ax.plot([r["energy_drawn"] / 1e3 for r in on], [r["comfort"] for r in on], "k-", lw=1, drawstyle="steps-post")
        for row in group:
            if row["source"] == "thesis" and math.isfinite(row["comfort"]):
                style = "s" if row["feasible"] else "D"
                face = "none" if not row["feasible"] else "tab:red"
                ax.plot(row["energy_drawn"] / 1e3, row["comfort"], style, ms=6, mec="tab:red", mfc=face)
            if row["source"] == "passive":
                ax.plot(0.0, row["comfort"], "*", ms=12, color="k")
        ax.set_title(f"{road}, {cargo:g} kg", fontsize=9)
        ax.set_xlabel("energy drawn (kJ)")
        ax.set_ylabel("comfort: Wk RMS z̈ at the cab (m/s²)")
        ax.grid(alpha=0.3)
    handles = [plt.Line2D([], [], marker="o", ls="", color=c, label=f"searched: {n}") for n, c in colours.items()]
    handles += [
        plt.Line2D([], [], color="k", lw=1, label="front"),
        plt.Line2D([], [], marker="*", ls="", ms=10, color="k", label="passive"),
        plt.Line2D([], [], marker="s", ls="", mec="tab:red", mfc="tab:red", label="thesis's designs"),
        plt.Line2D([], [], marker="D", ls="", mec="tab:red", mfc="none", label="thesis's, infeasible"),
        plt.Line2D([], [], marker="x", ls="", color="0.7", label="searched, infeasible"),
        plt.Line2D([], [], marker="^", ls="", ms=10, color=SKYHOOK_COLOUR, label="skyhook (shipped)"),
        plt.Line2D([], [], marker="^", ls="", ms=6, color=SKYHOOK_COLOUR, label="skyhook (searched)"),
        plt.Line2D([], [], marker="^", ls="", ms=6, mec=SKYHOOK_COLOUR, mfc="none", label="skyhook, infeasible"),
    ]
    figure.legend(handles=handles, loc="lower center", ncol=4, fontsize=8, frameon=False)
    figure.tight_layout(rect=(0, 0.07 + 0.03 / len(roads), 1, 1))
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=90)
    plt.close(figure)
    write_atomically(path, buffer.getvalue())
    return path


# ------------------------------------------------------------------------------------- the experiment


def run(
    out: Path,
    settings: Settings = FULL,
    scheduler: str | None = None,
    progress: bool | None = None,
    extra: Sequence[Candidate] = (),
) -> list[dict[str, Any]]:
    """Search into ``out``: ``pareto.csv``, ``pareto.png``, ``designs/``, the runs in ``sweep/``; return the rows."""
    out.mkdir(parents=True, exist_ok=True)
    rows = evaluate(settings, out, scheduler, progress, extra)
    write_csv(rows, out / "pareto.csv")
    write_designs(rows, list(candidates(settings)) + list(extra), out / "designs")
    write_figure(rows, out / "pareto.png")
    return rows


def pareto_experiment(
    out: Path, quick: bool = False, scheduler: str | None = None, progress: bool | None = None
) -> str:
    """``mjsusp experiment pareto``: the search at the full or quick settings; its report section (Markdown)."""
    settings = QUICK if quick else FULL
    started = time.perf_counter()
    rows = run(out, settings, scheduler, progress)
    return section(rows, settings, time.perf_counter() - started)


def section(rows: Sequence[dict[str, Any]], settings: Settings, seconds: float) -> str:
    """The report's section: the settings, the designs evaluated, each front, the thesis's designs against it."""
    from mjsusp.study.tables import markdown_table

    designs = {(r["design"], r["cargo"]) for r in rows}
    infeasible = [r for r in rows if not r["feasible"]]
    causes: dict[str, int] = {}
    for row in infeasible:
        cause = row["reason"].split(" (")[0].split(" ")[0] if row["reason"].startswith(("dtlc", "sws")) else None
        cause = cause or row["reason"].split(" (")[0]
        causes[cause] = causes.get(cause, 0) + 1
    lines = [
        "## Comfort against energy: the design search (LQR and skyhook)",
        "",
        f"{len(designs)} designs ({settings.designs} searched per LQR family and "
        f"{min(settings.designs, SKYHOOK_DESIGNS)} skyhook ones at each cargo, the shipped ones and passive) "
        f"on {', '.join(settings.roads)} at {SPEED:g} m/s, {settings.duration:g} s each, at "
        f"{', '.join(f'{c:g}' for c in settings.cargos)} kg, in the complex model; {len(rows)} rows in "
        f"`pareto.csv`, made in {seconds:.0f} s. Comfort: ISO 2631-1 Wk-weighted RMS vertical acceleration of the "
        "cab over the front axle (m/s², every physics step); energy: drawn from the actuators' supply (kJ). A "
        "design is feasible when it holds the truck up in pitch, keeps each axle's dynamic tire load coefficient "
        "no worse than passive's and its suspension within the bushings' travel. Infeasible rows: "
        + (", ".join(f"{n} {cause}" for cause, n in sorted(causes.items())) or "none")
        + ".",
        "",
        "![comfort against energy](pareto.png)",
        "",
    ]
    for (cargo, road), group in _groups(rows).items():
        on = sorted((r for r in group if r["on_front"]), key=lambda r: r["energy_drawn"])
        table = [
            {
                "design": r["design"],
                "source": r["source"],
                "comfort_m_s2": round(r["comfort"], 4),
                "vs_passive": round(r["comfort_vs_passive"], 3),
                "drawn_kJ": round(r["energy_drawn"] / 1e3, 2),
                "dtlc": round(r["dtlc"], 4),
                "sws_m": round(r["sws"], 4),
            }
            for r in on
        ]
        thesis = [r for r in group if r["source"] == "thesis"]
        on_thesis = [r["design"] for r in thesis if r["on_front"]]
        lines += [
            f"**{road}, {cargo:g} kg**: {len(on)} designs on the front; the thesis's designs on it: "
            + (", ".join(on_thesis) if on_thesis else "none")
            + f" (of {sum(r['feasible'] for r in thesis)} feasible, {len(thesis)} evaluated).",
            "",
            markdown_table(table) if table else "(no feasible design)",
            "",
        ]
    return "\n".join(lines).rstrip()


def _read_toml(path: Path) -> dict[str, Any]:
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, tomllib.TOMLDecodeError) as error:
        raise InputError(f"controller file {path} cannot be read: {error}") from None
