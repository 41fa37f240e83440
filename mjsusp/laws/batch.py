"""The laws of a batch of trucks as the engine's loops carry them (:class:`LawBatch`): each truck's family, its
params and state, and the scratch its step writes; :func:`truck_law` is one truck's step from compiled code."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numba import njit

from mjsusp.laws.family import OUT_WIDTH, ROAD_WIDTH, LawArrays, apply_law, stacked
from mjsusp.laws.registry import entries, family_for, index_of


class LawBatch:
    """The laws of N trucks, one row of every array a truck (:meth:`arguments` is what the loops take).

    Parameters
    ----------
    laws, truck_models
        Each truck's law (:class:`mjsusp.laws.controller.FeedbackLaw`, whose ``approach`` names its family) and
        compiled model.
    dt : float
        Physics timestep, s.
    """

    def __init__(self, laws: Sequence, truck_models: Sequence, dt: float) -> None:
        self.families = [family_for(law.approach) for law in laws]
        self.dt = dt
        arrays = [family.arrays(law, tm, dt) for family, law, tm in zip(self.families, laws, truck_models)]
        self.params, self.state = stacked(arrays)
        self.entries = entries()
        self.family = np.array([index_of(family) for family in self.families], dtype=np.int64)
        n = len(self.families)
        self.road = np.zeros((n, 1, ROAD_WIDTH))
        self.out = np.zeros((n, OUT_WIDTH))
        self.sizes = np.zeros((n, 4), dtype=np.int64)

    @property
    def variable_damping(self) -> bool:
        """Whether some truck's family varies its dampers' coefficients (its records then carry them)."""
        return any(family.variable_damping for family in self.families)

    def arguments(self, select: slice = slice(None)) -> tuple:
        """The trucks ``select``'s arrays, as :func:`truck_law` takes them (views: the steps' updates of the state
        are the batch's)."""
        return (
            self.entries, self.family[select], self.params[select], self.state[select], self.road[select],
            self.out[select], self.sizes[select],
        )  # fmt: skip

    def arrays(self, i: int) -> LawArrays:
        """Truck ``i``'s params and state (views)."""
        return LawArrays(self.params[i], self.state[i])

    def start(self, i: int, speed: float, road: np.ndarray) -> None:
        """Truck ``i``'s law state at a driving run's start (its family's ``start``), ``road`` under its wheels
        (``ROAD_*``), at ``speed`` m/s."""
        family = self.families[i]
        if family.start is not None:
            family.start(self.arrays(i), speed, road)

    def end_summary(self, i: int) -> dict | None:
        """What truck ``i``'s law says of its state now (its family's ``end_summary``; None where it has none)."""
        family = self.families[i]
        return None if family.end_summary is None else family.end_summary(self.arrays(i), self.state[i], self.dt)


@njit(cache=True, nogil=True)
def truck_law(laws: tuple, n: int, step: int, dt: float, sensors: np.ndarray, before: np.ndarray, height_f: float,
              height_r: float, slope_f: float, slope_r: float) -> np.ndarray:  # fmt: skip
    """Truck ``n``'s law at step ``step`` (``laws``: :meth:`LawBatch.arguments`), its sensors now and at the last
    step and the road under its wheels (m; slopes dz/dx): its ``out`` row (:mod:`mjsusp.laws.family`)."""
    entries, family, params, state, road, out, sizes = laws
    row = road[n]
    row[0, 0], row[0, 1], row[0, 2], row[0, 3] = height_f, height_r, slope_f, slope_r
    apply_law(entries[family[n]], step, dt, sensors, before, row, params[n], state[n], out[n], sizes[n])
    return out[n]


@njit(cache=True, nogil=True)
def one_truck(laws: tuple, n: int) -> tuple:
    """Truck ``n``'s rows of :meth:`LawBatch.arguments` alone (the entry points as they are)."""
    entries, family, params, state, road, out, sizes = laws
    return (
        entries, family[n : n + 1], params[n : n + 1], state[n : n + 1], road[n : n + 1], out[n : n + 1],
        sizes[n : n + 1],
    )  # fmt: skip
