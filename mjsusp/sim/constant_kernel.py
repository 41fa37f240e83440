"""The constant-speed modes' command (``linear``, ``limited``) compiled over a batch of trucks: one call a physics step.

Every physics step k, for each truck n: its law family's compiled step (:mod:`mjsusp.laws.family`; the truck's
sensors at this step's start and the last, the road under its wheels) gives the suspension actuators' forces and
the dampers' ctrl; the tires' ctrl is the truck's own, kt·z_road + bt·(ż_road − v̂_u) + the static load
(:class:`mjsusp.laws.controller.FeedbackLaw`'s tire rows), and, where tire lift-off is modelled, the slack tire: a
hub above the height where its tire is free (the road + the static load/kt above the hub's rest height) gets the
spring's ctrl kt·z_road + the static load, whose force the force range then makes exactly 0, damper and all
(:func:`mjsusp.sim.engine._slack_tires`).

:class:`Laws` keeps the tires' matrices on the sensor columns they read, and each truck's law arrays. One truck and
many (:mod:`mjsusp.sim.lockstep`) call the same :func:`command`, so a run's numbers do not depend on the batch it
shares; :func:`record` files each step's sensor readings into the snapshot rows the same way for both.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numba import njit

from mjsusp.laws.batch import LawBatch, front_wheel_start, truck_law
from mjsusp.laws.controller import OFFSET_TIRE
from mjsusp.model import numba_cache  # noqa: F401 (the package's cache stamp, before any decorator)


class Laws:
    """The arrays :func:`command` takes for a batch of constant-speed runs (one row a truck), made once a run.

    ``laws`` are the runs' laws, ``slack`` each run's :func:`mjsusp.sim.engine._slack_tires` (empty where lift-off
    is not modelled: then for every run). The road under the wheels (heights and rates,
    :class:`mjsusp.laws.controller.FeedbackLaw`) is kept once for the runs whose roads are equal (``roads``,
    ``rates``; ``road_of`` each run's); the tires' road terms are made from it at every step
    (:func:`mjsusp.laws.controller.road_offsets` states them), not stored a step each.
    """

    def __init__(self, laws: Sequence, slack: Sequence[list], truck_models: Sequence, speed: float, dt: float) -> None:
        first = laws[0]
        self.tires = np.flatnonzero(first.offset_kind == OFFSET_TIRE).astype(np.int64)
        used = np.zeros(first.K.shape[1], dtype=bool)
        for law in laws:
            used |= (law.K[self.tires] != 0.0).any(axis=0) | (law.K_previous[self.tires] != 0.0).any(axis=0)
        self.columns = np.flatnonzero(used).astype(np.int64)
        rows = np.ix_(self.tires, self.columns)
        self.K = np.ascontiguousarray(np.stack([law.K[rows] for law in laws]))
        self.K_previous = np.ascontiguousarray(np.stack([law.K_previous[rows] for law in laws]))
        unique: list[int] = []  # the first run of each distinct road under the wheels
        self.road_of = np.zeros(len(laws), dtype=np.int64)
        for n, law in enumerate(laws):
            same = (u for u, m in enumerate(unique) if _same_road(laws[m], law))
            self.road_of[n] = next(same, len(unique))
            if self.road_of[n] == len(unique):
                unique.append(n)
        self.roads = np.stack([laws[m].offset_road for m in unique])
        self.rates = np.stack([laws[m].offset_rate for m in unique])
        self.wheel = np.ascontiguousarray(first.offset_side[self.tires])
        self.coefficients = np.ascontiguousarray(np.stack([law.offset_coefficients[self.tires] for law in laws]))
        self.speed, self.dt = float(speed), float(dt)
        tm = truck_models[0]
        self.outputs = np.array([tm.actuator_front, tm.actuator_rear, tm.damper_front, tm.damper_rear], np.int64)
        self.law_batch = LawBatch(laws, truck_models, self.dt)
        self.slack = bool(slack[0])
        if self.slack:
            self.slack_tires = np.array([tire for tire, *_ in slack[0]], dtype=np.int64)
            self.hub_columns = np.array([column for _, column, *_ in slack[0]], dtype=np.int64)
            self.kt, self.preload, self.lift = (
                np.array([[axle[i] for axle in run] for run in slack]) for i in (2, 3, 4)
            )
        else:
            self.slack_tires = self.hub_columns = np.zeros(0, dtype=np.int64)
            self.kt = self.preload = self.lift = np.zeros((len(laws), 0))

    def arguments(self) -> tuple:
        """:func:`command`'s arguments after ``step``, ``sens`` and ``before`` and before ``ctrl`` and ``damping``."""
        return (
            self.columns, self.K, self.K_previous, self.tires, self.roads, self.rates, self.road_of, self.coefficients,
            self.wheel, self.speed, self.dt, self.law_batch.arguments(), self.outputs, self.slack, self.slack_tires,
            self.hub_columns, self.lift, self.kt, self.preload,
        )  # fmt: skip


def _same_road(a, b) -> bool:
    """Whether two laws see the same road under their wheels (heights and rates)."""
    return a.offset_road is b.offset_road or (
        np.array_equal(a.offset_road, b.offset_road) and np.array_equal(a.offset_rate, b.offset_rate)
    )


@njit(cache=True, nogil=True)
def command(
    step: int,
    sens: np.ndarray,
    before: np.ndarray,
    columns: np.ndarray,
    K: np.ndarray,
    K_previous: np.ndarray,
    tires: np.ndarray,
    roads: np.ndarray,
    rates: np.ndarray,
    road_of: np.ndarray,
    coefficients: np.ndarray,
    wheel: np.ndarray,
    speed: float,
    dt: float,
    laws: tuple,
    outputs: np.ndarray,
    slack: bool,
    slack_tires: np.ndarray,
    hub_columns: np.ndarray,
    lift: np.ndarray,
    kt: np.ndarray,
    preload: np.ndarray,
    ctrl: np.ndarray,
    damping: np.ndarray,
) -> None:
    """Step ``step``'s ctrl (N, nu) of every truck from its sensor data at this step's start (``sens``, N × ns) and
    the last (``before``); the dampers' coefficients (N·s/m, front and rear) into ``damping`` (N, 2). The other
    arguments are :meth:`Laws.arguments`."""
    trucks = ctrl.shape[0]
    ncolumns = columns.size
    for n in range(trucks):
        r = road_of[n]
        for j in range(tires.size):
            now = 0.0
            for c in range(ncolumns):
                now += K[n, j, c] * sens[n, columns[c]]
            earlier = 0.0
            for c in range(ncolumns):
                earlier += K_previous[n, j, c] * before[n, columns[c]]
            a, b, rest = coefficients[n, j, 0], coefficients[n, j, 1], coefficients[n, j, 2]
            offset = a * roads[r, step, wheel[j]] + b * rates[r, step, wheel[j]] + rest
            ctrl[n, tires[j]] = now + earlier + offset
        front = front_wheel_start(laws, n) + speed * dt * step
        out = truck_law(laws, n, step, dt, sens[n], before[n], roads[r, step, 0], roads[r, step, 1],
                        rates[r, step, 0] / speed, rates[r, step, 1] / speed, front)  # fmt: skip
        for i in range(4):
            ctrl[n, outputs[i]] = out[i]
        damping[n, 0] = out[4]
        damping[n, 1] = out[5]
        if slack:
            for axle in range(slack_tires.size):
                height = roads[r, step, axle]
                if sens[n, hub_columns[axle]] >= height + lift[n, axle]:
                    ctrl[n, slack_tires[axle]] = kt[n, axle] * height + preload[n, axle]


@njit(cache=True, nogil=True)
def record(sens: np.ndarray, qacc: np.ndarray, before: np.ndarray, now: np.ndarray, acceleration: np.ndarray) -> None:
    """After the position and velocity stages of a step (``mj_step1``), while ``qacc`` (N, nv) and the sensors of
    the acceleration stage (the actuator forces; ``acceleration``, a bool mask of the ns columns) still hold the
    last step's: every truck's sensors (N, ns) into the first ns columns of its row ``now``, and those
    acceleration-stage columns and ``qacc`` (the last nv columns) into its last row ``before``, completing it (rows
    N × (ns + nv))."""
    trucks, ns = sens.shape
    nv = qacc.shape[1]
    for n in range(trucks):
        for c in range(ns):
            now[n, c] = sens[n, c]
            if acceleration[c]:
                before[n, c] = sens[n, c]
        for c in range(nv):
            before[n, ns + c] = qacc[n, c]


@njit(cache=True, nogil=True)
def record_and_command(step: int, sens: np.ndarray, qacc: np.ndarray, before: np.ndarray, now: np.ndarray,
                       acceleration: np.ndarray, *law) -> None:  # fmt: skip
    """:func:`record`, then :func:`command` on the completed last row (``law``: :func:`command`'s arguments after
    ``before``): a loop's one call a physics step."""
    record(sens, qacc, before, now, acceleration)
    command(step, sens, before, *law)
