"""The design search's space: its families of designs, their grids of LQR weights (or skyhook damping) taken from
the thesis's sets outward, and the candidates a search evaluates at each cargo (:mod:`mjsusp.study.pareto` says how).
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from mjsusp.core.errors import InputError
from mjsusp.core.resources import controllers_dir
from mjsusp.design.weights import WEIGHT_SETS
from mjsusp.laws.designs import DEFAULT_FORCE_LIMIT, DEFAULT_POWER_LIMITS, ControllerDesign, design_from_dict
from mjsusp.model.vehicle import FRONT_AXLE, REAR_AXLE
from mjsusp.study.pareto_settings import Settings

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


@dataclass(frozen=True)
class Family:
    """Designs searched alike: ``approach`` (quarter or half) and the design file's other keys (``template``); a
    family with ``grid`` False has its shipped designs evaluated and none searched (MPC: a plan a design is a QP a
    plan, too slow to search a grid of)."""

    name: str
    approach: str
    template: dict[str, Any] = field(default_factory=dict)
    grid: bool = True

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


def families() -> list[Family]:
    """quarter, half, ``<approach>_levelled`` for each approach with a shipped levelled design, ``skyhook`` with
    the shipped skyhook design's damper range (``template``: its ``[skyhook]`` b_min and b_max), and
    ``<family>_preview`` for each family with a shipped preview design (``template``: its ``[preview]`` too; the
    ride-quality design's where there are several)."""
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
    found += _preview_families(found)
    shipped_mpc = {_family_name(_read_toml(path)) for path in controllers_dir().glob("*_mpc.toml")}
    return found + [Family(name, "mpc", grid=False) for name in sorted(shipped_mpc)]


def _preview_families(found: Sequence[Family]) -> list[Family]:
    """A preview twin of each family of ``found`` that a shipped design with a sensor (``distance`` > 0) belongs to."""
    out = []
    for family in found:
        if family.approach == "skyhook":
            continue
        paths = sorted(controllers_dir().glob("*_preview.toml"), key=lambda p: not p.name.startswith("ride_quality_"))
        for path in paths:
            data = _read_toml(path)
            if data.get("approach") == family.approach and _family_name(data) == f"{family.name}_preview":
                out.append(
                    Family(f"{family.name}_preview", family.approach, family.template | {"preview": data["preview"]})
                )
                break
    return out


def _family_name(data: dict[str, Any]) -> str:
    """The family a shipped design file belongs to: passive, the approach, ``<approach>_levelled``, and
    ``_preview`` after either for a design with a road sensor (wheelbase preview alone: the family without)."""
    approach = data.get("approach")
    if approach == "passive":
        return "passive"
    name = f"{approach}_levelled" if data.get("plant") == "driving" else str(approach)
    preview = data.get("preview")
    return name + "_preview" if isinstance(preview, dict) and preview.get("distance", 0.0) > 0 else name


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
        family = _family_name(data)
        if family != "passive" and family not in names:
            continue
        source = {"passive": "passive", "skyhook": "shipped"}.get(
            family, "shipped" if "preview" in data or data.get("approach") == "mpc" else "thesis"
        )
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
            if family.grid:
                out += searched(family, settings, cargo)
    return out


def _read_toml(path: Path) -> dict[str, Any]:
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, tomllib.TOMLDecodeError) as error:
        raise InputError(f"controller file {path} cannot be read: {error}") from None
