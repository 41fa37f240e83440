"""The laws of a batch of trucks as the engine's loops carry them (:class:`LawBatch`): each truck's family, its
params and state, and the scratch its step writes; :func:`truck_law` is one truck's step from compiled code.

A law with road preview (:attr:`mjsusp.laws.controller.FeedbackLaw.preview`) reads the road at points ahead of the
front axle: the batch keeps each such truck's points (m from the front wheel) and the road as its sensor reports it
(the truck's road grid, with the sensor's error), and :func:`truck_law` fills the road's rows 1 … M with the heights
and slopes there (``ROAD_HEIGHT_F``, ``ROAD_SLOPE_F``; the rear columns 0), wherever the truck is: at the wheels'
positions the loop gives, so that in the complex model the points move with the truck at its own speed.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numba import njit

from mjsusp.laws.family import OUT_WIDTH, ROAD_HEIGHT_F, ROAD_SLOPE_F, ROAD_WIDTH, LawArrays, apply_law, stacked
from mjsusp.laws.registry import entries, family_for, index_of
from mjsusp.model import numba_cache  # noqa: F401 (the package's cache stamp, before any decorator)
from mjsusp.model.force_laws import road_point

#: The grid of a truck's sensed road: its first point's x (m), 1 / its spacing (1/m) and its last segment's index.
GRID_X0, GRID_INVERSE_DX, GRID_LAST = range(3)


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
        self.entries = entries(self.families)
        self.family = np.array([index_of(family) for family in self.families], dtype=np.int64)
        n = len(self.families)
        self.out = np.zeros((n, OUT_WIDTH))
        self.sizes = np.zeros((n, 4), dtype=np.int64)
        self._preview(laws, truck_models)

    def _preview(self, laws: Sequence, truck_models: Sequence) -> None:
        """Each truck's previewed points, its sensed road and the road's rows they fill (one row where none)."""
        n = len(laws)
        previews = [getattr(law, "preview", None) for law in laws]
        most = max((p.offsets.size for p in previews if p is not None), default=0)
        grid = max((tm.road_x.size for p, tm in zip(previews, truck_models) if p is not None), default=1)
        self.road = np.zeros((n, 1 + most, ROAD_WIDTH))
        self.points = np.zeros((n, max(most, 1)))
        self.npoints = np.zeros(n, dtype=np.int64)
        self.sensed = np.zeros((n, grid))
        self.grid = np.zeros((n, 3))
        self.wheels = np.zeros((n, 2))
        for i, (preview, tm) in enumerate(zip(previews, truck_models)):
            self.wheels[i] = tm.wheel_x(0.0)
            if preview is None:
                continue
            self.npoints[i] = preview.offsets.size
            self.points[i, : preview.offsets.size] = preview.offsets
            heights = preview.sensed_road(tm.road_z)
            self.sensed[i, : heights.size], self.sensed[i, heights.size :] = heights, heights[-1]
            x0, x1 = float(tm.road_x[0]), float(tm.road_x[-1])
            self.grid[i] = x0, (tm.road_x.size - 1) / (x1 - x0), tm.road_x.size - 2

    @property
    def variable_damping(self) -> bool:
        """Whether some truck's family varies its dampers' coefficients (its records then carry them)."""
        return any(family.variable_damping for family in self.families)

    def arguments(self, select: slice = slice(None)) -> tuple:
        """The trucks ``select``'s arrays, as :func:`truck_law` takes them (views: the steps' updates of the state
        are the batch's)."""
        return (
            self.entries, self.family[select], self.params[select], self.state[select], self.road[select],
            self.out[select], self.sizes[select], self.points[select], self.npoints[select], self.sensed[select],
            self.grid[select], self.wheels[select],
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
              height_r: float, slope_f: float, slope_r: float, x_front: float) -> np.ndarray:  # fmt: skip
    """Truck ``n``'s law at step ``step`` (``laws``: :meth:`LawBatch.arguments`), its sensors now and at the last
    step, the road under its wheels (m; slopes dz/dx) and its front wheel's x (m, for the previewed points): its
    ``out`` row (:mod:`mjsusp.laws.family`)."""
    entries, family, params, state, road, out, sizes, points, npoints, sensed, grid, _ = laws
    row = road[n]
    row[0, 0], row[0, 1], row[0, 2], row[0, 3] = height_f, height_r, slope_f, slope_r
    g = grid[n]
    for j in range(npoints[n]):
        height, slope = road_point(sensed[n], g[GRID_X0], g[GRID_INVERSE_DX], int(g[GRID_LAST]), x_front + points[n, j])
        row[1 + j, ROAD_HEIGHT_F], row[1 + j, ROAD_SLOPE_F] = height, slope
    apply_law(entries[family[n]], step, dt, sensors, before, row, params[n], state[n], out[n], sizes[n])
    return out[n]


@njit(cache=True, nogil=True)
def front_wheel_start(laws: tuple, n: int) -> float:
    """Truck ``n``'s front wheel's x when it has travelled 0 m (m; a constant-speed run's wheels move on from it)."""
    return laws[11][n, 0]


@njit(cache=True, nogil=True)
def one_truck(laws: tuple, n: int) -> tuple:
    """Truck ``n``'s rows of :meth:`LawBatch.arguments` alone (the entry points as they are)."""
    entries, family, params, state, road, out, sizes, points, npoints, sensed, grid, wheels = laws
    return (
        entries, family[n : n + 1], params[n : n + 1], state[n : n + 1], road[n : n + 1], out[n : n + 1],
        sizes[n : n + 1], points[n : n + 1], npoints[n : n + 1], sensed[n : n + 1], grid[n : n + 1],
        wheels[n : n + 1],
    )  # fmt: skip
