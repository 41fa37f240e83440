"""Every road a run can take, registered in one place: the names that ask for it, its line in ``--help`` and the
function that makes it. :func:`mjsusp.model.road.make_road` looks a road up here, the command line's help lists
:data:`ROADS`, and :mod:`mjsusp.model.road` describes each road at length. A new road is one entry of :data:`ROADS`.

Kept light: the makers import numpy and the generators when first called, so that ``mjsusp --help`` lists the
roads without loading them.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from mjsusp.core.errors import InputError
from mjsusp.model.iso8608 import ISO_8608_GD

if TYPE_CHECKING:
    from mjsusp.model.road_grid import Road

#: ``make(spec, length, seed, spacing)``: the road ``spec`` asks for, at least ``length`` m long, on a grid of
#: ``spacing`` m, generated from ``seed`` (None means 0; a road without randomness ignores it).
RoadMaker = Callable[[str, float, "int | None", float], "Road"]


@dataclass(frozen=True)
class RoadKind:
    """Roads of one kind: the names that ask for them, their one line in ``--help`` and their maker.

    A kind with no ``names`` takes road files: a :class:`~pathlib.Path`, or a text ending in ``.csv``.
    """

    names: tuple[str, ...]
    description: str
    make: RoadMaker
    spec_order: int  # its names' place in ROAD_SPECS (and the unknown-road message), which lists sines before flat

    def takes(self, spec: str | Path) -> bool:
        """Whether ``spec`` (a road's name, or a file's path) asks for a road of this kind."""
        is_file = isinstance(spec, Path) or str(spec).lower().endswith(".csv")
        return is_file if not self.names else not is_file and str(spec) in self.names


def _rough(spec: str, length: float, seed: int | None, spacing: float) -> Road:
    from mjsusp.model.road_profiles import rough_road

    return rough_road(length, seed, spacing)


def _custom(spec: str, length: float, seed: int | None, spacing: float) -> Road:
    from mjsusp.model.road_profiles import custom_road

    return custom_road(length, seed, spacing)


def _flat(spec: str, length: float, seed: int | None, spacing: float) -> Road:
    from mjsusp.model.road_profiles import flat_road

    return flat_road(length, spacing)


def _sines(spec: str, length: float, seed: int | None, spacing: float) -> Road:
    from mjsusp.model.road_profiles import sines_road

    return sines_road(length, seed, spacing)


def _iso(spec: str, length: float, seed: int | None, spacing: float) -> Road:
    from mjsusp.model.road_profiles import iso_road

    return iso_road(spec.removeprefix("iso-"), length, seed, spacing)


def _file(spec: str, length: float, seed: int | None, spacing: float) -> Road:
    from mjsusp.model.road_file import load_road_csv

    road = load_road_csv(spec, spacing)
    if road.length < length - 1e-9:
        raise InputError(
            f"road file {spec} is {road.length:g} m long, the run needs {length:g} m (speed × duration + wheelbase)"
        )
    return road


#: The roads, by their name in ``--help`` and in its order (``iso-A … iso-H`` stands for the eight ISO classes).
ROADS: dict[str, RoadKind] = {
    "rough": RoadKind(
        ("rough",),
        "the thesis's rough terrain: band-limited Gaussian noise, 3.8 mm RMS, wavelengths >= 1 m",
        _rough,
        spec_order=0,
    ),
    "custom": RoadKind(
        ("custom",),
        "the thesis's combined profile: single, double and triple 0.1 m bumps, a 7 % ramp, a rough stretch",
        _custom,
        spec_order=1,
    ),
    "flat": RoadKind(("flat",), "a level road (the reference of the speed-drop study)", _flat, spec_order=3),
    "sines": RoadKind(("sines",), "a sum of sinusoids, 0.5-10 Hz at 20 m/s", _sines, spec_order=2),
    "iso-A … iso-H": RoadKind(
        tuple(f"iso-{c}" for c in ISO_8608_GD),
        "ISO 8608 road classes A (very good) to H (very poor), by spectral synthesis",
        _iso,
        spec_order=4,
    ),
    "FILE.csv": RoadKind((), "a road file: header x,z (m), x strictly increasing", _file, spec_order=5),
}

#: Every road's name (a file is asked for by its path instead).
ROAD_SPECS: tuple[str, ...] = tuple(
    name for kind in sorted(ROADS.values(), key=lambda k: k.spec_order) for name in kind.names
)


def road_kind(spec: str | Path) -> RoadKind:
    """The kind of road ``spec`` asks for (:data:`ROADS`).

    Parameters
    ----------
    spec : str or Path
        A road's name (``rough``, ``iso-C``, …) or a road file's path (not read here).

    Raises
    ------
    InputError
        An unknown road; the message lists the names there are.
    """
    for kind in ROADS.values():
        if kind.takes(spec):
            return kind
    raise InputError(f"unknown road {str(spec)!r}: expected one of {', '.join(ROAD_SPECS)} or a path to a .csv file")


def roads_help() -> str:
    """Every road with its line, as ``--help`` shows them: ``name: what it is; …``."""
    return "; ".join(f"{label}: {kind.description}" for label, kind in ROADS.items())
