"""LQR weight sets of the thesis (Tables 5.1, 5.6 and 6.1), by name.

A weight set weighs the accelerations of the cost (the quarter car's Z̈s with weight 1; the half car's Z̈cg
with weight 1 and θ̈ with ρ1) and each state of the model (ρ1…ρ4 of eq 5-14; ρ2…ρ9 of eq 6-28).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from mjsusp.core.errors import InputError

APPROACHES: tuple[str, ...] = ("quarter", "half")


@dataclass(frozen=True)
class WeightSet:
    """Weights of one LQR cost.

    Attributes
    ----------
    name : str
        The set's name.
    approach : str
        ``"quarter"`` or ``"half"``.
    accelerations : tuple of float
        Weights of the cost's accelerations: (Z̈s,) for the quarter car, (Z̈cg, θ̈) for the half car.
    states : tuple of float
        Weight of each state, in the model's state order (4 quarter, 8 half).
    """

    name: str
    approach: str
    accelerations: tuple[float, ...]
    states: tuple[float, ...]

    def __post_init__(self) -> None:
        if self.approach not in APPROACHES:
            raise InputError(f"unknown approach {self.approach!r} (expected quarter or half)")
        sizes = {"quarter": (1, 4), "half": (2, 8)}[self.approach]
        if (len(self.accelerations), len(self.states)) != sizes:
            raise InputError(
                f"weights {self.name!r}: the {self.approach} car has {sizes[0]} acceleration and "
                f"{sizes[1]} state weights, got {len(self.accelerations)} and {len(self.states)}"
            )
        for value in (*self.accelerations, *self.states):
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise InputError(f"weights {self.name!r}: every weight must be finite and ≥ 0, got {value!r}")


_RIDE = (0.4, 0.16, 0.4, 0.16)
WEIGHT_SETS: dict[tuple[str, str], WeightSet] = {
    (w.approach, w.name): w
    for w in (
        # Table 5.1 and Table 5.6 (quarter car: ρ1…ρ4 on the four states)
        WeightSet("ride_quality", "quarter", (1.0,), _RIDE),
        WeightSet("road_holding", "quarter", (1.0,), (1.6, 1.0, 1.8, 1.2)),
        WeightSet("heavily_road_holding", "quarter", (1.0,), (160.0, 1.0, 180.0, 120.0)),
        # Table 6.1 (half car: ρ1 on θ̈, ρ2…ρ9 on the eight states)
        WeightSet("ride_quality", "half", (1.0, 1.0), _RIDE * 2),
        WeightSet("ride_quality_pitch", "half", (1.0, 20.0), _RIDE * 2),
        WeightSet("road_holding", "half", (1.0, 1.0), (1.6, 1.0, 1.8, 1.2) * 2),
        WeightSet("heavily_road_holding", "half", (1.0, 1.0), (160.0, 1.0, 180.0, 120.0) * 2),
    )
}


def weight_set(approach: str, name: str) -> WeightSet:
    """The thesis's weight set ``name`` for ``approach``; ValueError naming what is unknown."""
    if approach not in APPROACHES:
        raise InputError(f"unknown approach {approach!r} (expected quarter or half)")
    try:
        return WEIGHT_SETS[(approach, name)]
    except KeyError:
        names = sorted(n for a, n in WEIGHT_SETS if a == approach)
        hint = " (it weighs pitch acceleration: half car only)" if name == "ride_quality_pitch" else ""
        raise InputError(
            f"unknown weight set {name!r} for the {approach} car{hint}; expected one of {', '.join(names)}"
        ) from None


def weight_names(approach: str | None = None) -> list[str]:
    """Names of the weight sets (of one approach, or all)."""
    return sorted({n for a, n in WEIGHT_SETS if approach in (None, a)})
