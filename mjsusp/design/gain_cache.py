"""Gains kept on disk, so that ``mjsusp gains`` answers a question it has answered before, and a run of a design
whose gains were designed before starts, without loading python-control (whose import alone takes ~1.1 s:
scipy.signal, scipy.stats, matplotlib).

The gains themselves always come from :func:`mjsusp.design.lqr.design_gains` (python-control's ``lqr``); this module
only remembers them. The key covers everything a gain depends on: the package version, the source of the modules
that compute gains, the approach, the weights' values, the design cargo, the variant, the plant and its speed, the
integral weights, and every number of the vehicle. A gain read back is the one designed, digit for digit (JSON
keeps every float exactly). The cache lives in ``$MJSUSP_CACHE`` (default ``$XDG_CACHE_HOME/mjsusp``, else
``~/.cache/mjsusp``); a cache that cannot be read or written is skipped, and an entry that is not a whole record
of the gains asked for is never trusted: the gains are then computed.
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

from mjsusp import __version__
from mjsusp.core import defaults
from mjsusp.core.cache import cache_dir, entry_key, keep_entry, read_entry  # noqa: F401 (cache_dir: importable here)
from mjsusp.core.errors import InputError
from mjsusp.design.weights import WeightSet, weight_set
from mjsusp.model.vehicle import Vehicle

if TYPE_CHECKING:
    from mjsusp.design.lqr import Gains, GainSchedule

#: The modules the gains depend on, relative to the package: a change to any of them is a new key. The driving
#: plant's matrices take the complex model's drag and rolling resistance (model/driving.py, model/force_laws.py).
SOURCES = (
    "design/lqr.py",
    "design/linear.py",
    "design/weights.py",
    "design/errata.py",
    "model/vehicle.py",
    "model/driving.py",
    "model/force_laws.py",
    "design/gain_cache.py",
)
#: The length of each row of G: the quarter car's state (eq 5-9), the half car's (eq 6-23).
ROW_LENGTH = {"quarter": 4, "half": 8}


@dataclasses.dataclass(frozen=True)
class _Question:
    """What a gain depends on beside the vehicle, as :func:`mjsusp.design.lqr.design_gains` takes it: the weights as
    values (a set's name or a file's table alike) and the integral weights as numbers (``True``: the defaults)."""

    approach: str
    weights: WeightSet
    cargo: float
    variant: str
    plant: str
    integral: tuple[float, float] | None
    speed: float


def _question(
    approach: str,
    weights: str | WeightSet,
    cargo: float,
    variant: str,
    plant: str,
    integral: bool | tuple[float, float] | None,
    speed: float,
) -> _Question:
    values = weights if isinstance(weights, WeightSet) else weight_set(approach, weights)
    if integral is True:
        from mjsusp.design.lqr import default_integral_weights

        integral = default_integral_weights(values)
    elif integral is False:
        integral = None
    return _Question(approach, values, float(cargo), variant, plant, integral, float(speed))


def gains_key(
    approach: str,
    weights: str | WeightSet,
    cargo: float,
    variant: str,
    vehicle: Vehicle | None,
    plant: str = defaults.PLANT,
    integral: bool | tuple[float, float] | None = False,
    speed: float = defaults.SPEED,
) -> str:
    """A hash of everything the gains depend on (the arguments as :func:`cached_gains` takes them)."""
    return _key(_question(approach, weights, cargo, variant, plant, integral, speed), vehicle)


def _key(question: _Question, vehicle: Vehicle | None) -> str:
    integral = None if question.integral is None else list(question.integral)
    asked = [
        question.approach,
        dataclasses.asdict(question.weights),
        question.cargo,
        question.variant,
        dataclasses.asdict(vehicle or Vehicle()),
        question.plant,
        integral,
        question.speed,
    ]
    package = Path(__file__).resolve().parent.parent  # mjsusp/
    return entry_key(package, SOURCES, __version__, json.dumps(asked, sort_keys=True, default=list))


def cached_gains(
    approach: str,
    weights: str | WeightSet,
    cargo: float,
    variant: str,
    vehicle: Vehicle | None,
    plant: str = defaults.PLANT,
    integral: bool | tuple[float, float] | None = False,
    speed: float = defaults.SPEED,
) -> dict[str, Any]:
    """The ``mjsusp gains --json`` record, from the cache or else computed (and then kept).

    Parameters
    ----------
    approach, weights, cargo, variant, vehicle, plant, integral, speed
        As :func:`mjsusp.design.lqr.design_gains` takes them (cargo in kg; ``vehicle`` None for the thesis's truck).
    """
    return _looked_up(_question(approach, weights, cargo, variant, plant, integral, speed), vehicle)[0]


def cached_design_gains(
    approach: str,
    weights: str | WeightSet,
    cargo: float,
    variant: str,
    vehicle: Vehicle | None,
    plant: str = defaults.PLANT,
    integral: bool | tuple[float, float] | None = None,
    speed: float = defaults.SPEED,
) -> Gains:
    """:func:`mjsusp.design.lqr.design_gains`'s :class:`~mjsusp.design.lqr.Gains`, from the cache or else designed
    (and then kept). Gains read back from the cache carry no LQR solutions (``designs`` is empty): only the gains
    themselves are kept; everything else is as designed."""
    question = _question(approach, weights, cargo, variant, plant, integral, speed)
    record, designed = _looked_up(question, vehicle)
    return designed if designed is not None else _gains(question, record)


def cached_schedule(
    approach: str,
    weights: str | WeightSet,
    variant: str,
    vehicle: Vehicle | None,
    plant: str = defaults.PLANT,
    integral: bool | tuple[float, float] | None = None,
    cargos: tuple[float, ...] | None = None,
    speed: float = defaults.SPEED,
) -> GainSchedule:
    """:func:`mjsusp.design.lqr.gain_schedule`, each cargo's gains through :func:`cached_design_gains`."""
    from mjsusp.design.lqr import SCHEDULE_CARGOS, GainSchedule

    grid = tuple(float(c) for c in (SCHEDULE_CARGOS if cargos is None else cargos))
    if len(grid) < 1 or any(b <= a for a, b in zip(grid, grid[1:])):
        raise InputError(f"a gain schedule's cargo masses must increase, got {list(grid)!r}")
    vehicle = vehicle or Vehicle()
    gains = tuple(cached_design_gains(approach, weights, c, variant, vehicle, plant, integral, speed) for c in grid)
    return GainSchedule(grid, gains)


def _looked_up(question: _Question, vehicle: Vehicle | None) -> tuple[dict[str, Any], Gains | None]:
    """The record asked for and, where it had to be designed now, the designed gains (None where it was kept)."""
    key = _key(question, vehicle)
    record = read_entry("gains", key)
    if _whole(record, question):
        return record, None
    from mjsusp.design.lqr import design_gains

    designed = design_gains(
        question.approach,
        question.weights,
        question.cargo,
        question.variant,
        vehicle,
        plant=question.plant,
        integral=question.integral,
        speed=question.speed,
    )
    record = designed.as_dict()
    keep_entry("gains", key, record)
    return record, designed


def _whole(record: Any, question: _Question) -> bool:
    """Whether ``record`` is a whole record of the gains ``question`` asks for: rows of the approach's length and,
    with integral action, G_i (2 × 2), every entry a finite number."""

    def row(values: Any, length: int) -> bool:
        return (
            isinstance(values, list)
            and len(values) == length
            and all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in values)
        )

    if not isinstance(record, dict):
        return False
    length = ROW_LENGTH.get(question.approach, 0)
    if not (row(record.get("front"), length) and row(record.get("rear"), length)):
        return False
    if question.integral is None:
        return "integral" not in record
    integral = record.get("integral")
    return isinstance(integral, list) and len(integral) == 2 and all(row(r, 2) for r in integral)


def _gains(question: _Question, record: dict[str, Any]) -> Gains:
    """The :class:`~mjsusp.design.lqr.Gains` of a whole record, as :func:`~mjsusp.design.lqr.design_gains` makes
    them (without the LQR solutions)."""
    import numpy as np

    from mjsusp.design.lqr import Gains

    integral = None if question.integral is None else np.array(record["integral"], dtype=float)
    return Gains(
        question.approach,
        question.weights.name,
        question.cargo,
        question.variant,
        np.array(record["front"], dtype=float),
        np.array(record["rear"], dtype=float),
        (),
        question.plant,
        integral,
        question.speed if question.plant != defaults.PLANT else 0.0,
    )
