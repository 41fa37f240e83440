"""The constant-speed modes' command (``linear``, ``limited``) compiled over a batch of trucks: one call a physics step.

Every physics step k, for each truck n,

    ctrl = K·s_k + K_previous·s_(k−1) + offset[k]                          (:class:`mjsusp.laws.controller.FeedbackLaw`)

then the power limit |F·v| ≤ P on the force actuators (:func:`mjsusp.laws.controller.power_limited_force`, compiled), a
semi-active law's dampers −c·v̂ with c from :func:`mjsusp.laws.semiactive.damping` (compiled) on the law's centred
velocities, and, where tire lift-off is modelled, the slack tire: a hub above the height where its tire is free
(the road + the static load/kt above the hub's rest height) gets the spring's ctrl kt·z_road + the static load,
whose force the force range then makes exactly 0, damper and all (:func:`mjsusp.sim.engine._slack_tires`).

The law's matrices are sparse (a design reads ten of the 65 sensor values): :class:`Laws` keeps the columns that any
truck of the batch reads and K, K_previous on those columns only. One truck and many (:mod:`mjsusp.sim.lockstep`)
call the same :func:`command`, so a run's numbers do not depend on the batch it shares;
:func:`record` files each step's sensor readings into the snapshot rows the same way for both.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numba import njit

from mjsusp.laws.controller import OFFSET_SUSPENSION, OFFSET_TIRE
from mjsusp.sim.kernel import _centred, _damping, _power_limited_force


class Laws:
    """The arrays :func:`command` takes for a batch of constant-speed runs (one row a truck), made once a run.

    ``slack`` is each run's :func:`mjsusp.sim.engine._slack_tires` (empty where lift-off is not modelled: then for
    every run). The road under the wheels (heights and rates, :class:`mjsusp.laws.controller.FeedbackLaw`) is kept once
    for the runs whose roads are equal (``roads``, ``rates``; ``road_of`` each run's), and each law's road terms
    are made from it at every step (:func:`mjsusp.laws.controller.road_offsets` states them), not stored a step each.
    """

    def __init__(self, laws: Sequence, slack: Sequence[list]) -> None:
        first = laws[0]
        used = np.zeros(first.K.shape[1], dtype=bool)
        for law in laws:
            used |= (law.K != 0.0).any(axis=0) | (law.K_previous != 0.0).any(axis=0)
        self.columns = np.flatnonzero(used).astype(np.int64)
        self.K = np.ascontiguousarray(np.stack([law.K[:, self.columns] for law in laws]))
        self.K_previous = np.ascontiguousarray(np.stack([law.K_previous[:, self.columns] for law in laws]))
        unique: list[int] = []  # the first run of each distinct road under the wheels
        self.road_of = np.zeros(len(laws), dtype=np.int64)
        for n, law in enumerate(laws):
            same = (u for u, m in enumerate(unique) if _same_road(laws[m], law))
            self.road_of[n] = next(same, len(unique))
            if self.road_of[n] == len(unique):
                unique.append(n)
        self.roads = np.stack([laws[m].offset_road for m in unique])
        self.rates = np.stack([laws[m].offset_rate for m in unique])
        self.kind, self.wheel = first.offset_kind, first.offset_side
        self.coefficients = np.stack([law.offset_coefficients for law in laws])
        self.actuators = np.asarray(first.actuators, dtype=np.int64)
        self.velocity_columns = np.asarray(first.velocity_columns, dtype=np.int64)
        self.power = np.array([[np.inf, np.inf] if law.power_limits is None else law.power_limits for law in laws])
        self.limited = bool(np.isfinite(self.power).any())
        self.slack = bool(slack[0])
        if self.slack:
            self.tires = np.array([tire for tire, *_ in slack[0]], dtype=np.int64)
            self.hub_columns = np.array([column for _, column, *_ in slack[0]], dtype=np.int64)
            self.kt, self.preload, self.lift = (
                np.array([[axle[i] for axle in run] for run in slack]) for i in (2, 3, 4)
            )
        else:
            self.tires = self.hub_columns = np.zeros(0, dtype=np.int64)
            self.kt = self.preload = self.lift = np.zeros((len(laws), 0))
        semi = [law.semi_active for law in laws]
        self.semi = np.array([s is not None for s in semi])
        template = next((s for s in semi if s is not None), None)
        if template is None:
            self.dampers = self.suspension = np.zeros(2, dtype=np.int64)
            self.heave = self.pitch = 0
        else:
            self.dampers = np.asarray(template.dampers, dtype=np.int64)
            self.suspension = np.asarray(template.suspension, dtype=np.int64)
            self.heave, self.pitch = int(template.heave), int(template.pitch)
        self.semi_parameters = np.zeros((len(laws), 4, 2))  # c_sky, b_min, b_max, lever: front and rear
        for n, s in enumerate(semi):
            if s is not None:
                self.semi_parameters[n] = np.stack([s.sky, s.low, s.high, s.lever])

    def arguments(self) -> tuple:
        """:func:`command`'s arguments after ``step``, ``sens`` and ``before`` and before ``ctrl`` and ``damping``."""
        return (
            self.columns, self.K, self.K_previous, self.roads, self.rates, self.road_of, self.kind,
            self.coefficients, self.wheel, self.actuators, self.velocity_columns, self.power, self.limited, self.slack,
            self.tires, self.hub_columns, self.lift, self.kt, self.preload, self.semi, self.dampers,
            self.suspension, self.heave, self.pitch, self.semi_parameters,
        )  # fmt: skip


def _same_road(a, b) -> bool:
    """Whether two laws see the same road under their wheels (heights and rates)."""
    return a.offset_road is b.offset_road or (
        np.array_equal(a.offset_road, b.offset_road) and np.array_equal(a.offset_rate, b.offset_rate)
    )


@njit(cache=True)
def command(
    step: int,
    sens: np.ndarray,
    before: np.ndarray,
    columns: np.ndarray,
    K: np.ndarray,
    K_previous: np.ndarray,
    roads: np.ndarray,
    rates: np.ndarray,
    road_of: np.ndarray,
    kind: np.ndarray,
    coefficients: np.ndarray,
    wheel: np.ndarray,
    actuators: np.ndarray,
    velocity_columns: np.ndarray,
    power: np.ndarray,
    limited: bool,
    slack: bool,
    tires: np.ndarray,
    hub_columns: np.ndarray,
    lift: np.ndarray,
    kt: np.ndarray,
    preload: np.ndarray,
    semi: np.ndarray,
    dampers: np.ndarray,
    suspension: np.ndarray,
    heave: int,
    pitch: int,
    semi_parameters: np.ndarray,
    ctrl: np.ndarray,
    damping: np.ndarray,
) -> None:
    """Step ``step``'s ctrl (N, nu) of every truck from its sensor data at this step's start (``sens``, N × ns) and
    the last (``before``); a semi-active truck's damper coefficients (N·s/m, front and rear) into ``damping`` (N, 2).
    The other arguments are :meth:`Laws.arguments`."""
    trucks, nu = ctrl.shape
    ncolumns = columns.size
    for n in range(trucks):
        r = road_of[n]
        for i in range(nu):
            now = 0.0
            for c in range(ncolumns):
                now += K[n, i, c] * sens[n, columns[c]]
            earlier = 0.0
            for c in range(ncolumns):
                earlier += K_previous[n, i, c] * before[n, columns[c]]
            a, b, rest = coefficients[n, i, 0], coefficients[n, i, 1], coefficients[n, i, 2]
            offset = 0.0  # the road's part (mjsusp.laws.controller.road_offsets, operation for operation)
            if kind[i] == OFFSET_SUSPENSION:
                offset += (roads[r, step, 0] + rest) * a
                offset += (roads[r, step, 1] + rest) * b
            elif kind[i] == OFFSET_TIRE:
                offset = a * roads[r, step, wheel[i]] + b * rates[r, step, wheel[i]] + rest
            ctrl[n, i] = now + earlier + offset
        if limited:
            for side in range(actuators.size):
                actuator = actuators[side]
                ctrl[n, actuator] = _power_limited_force(
                    ctrl[n, actuator], sens[n, velocity_columns[side]], power[n, side]
                )
        if semi[n]:
            body_heave = _centred(sens[n, heave], before[n, heave])
            body_pitch = _centred(sens[n, pitch], before[n, pitch])
            for side in range(2):
                relative = _centred(sens[n, suspension[side]], before[n, suspension[side]])
                body = body_heave + semi_parameters[n, 3, side] * body_pitch
                c = _damping(semi_parameters[n, 0, side], semi_parameters[n, 1, side], semi_parameters[n, 2, side],
                             body, relative)  # fmt: skip
                ctrl[n, dampers[side]] = -(c * relative)
                damping[n, side] = c
        if slack:
            for axle in range(tires.size):
                height = roads[r, step, axle]
                if sens[n, hub_columns[axle]] >= height + lift[n, axle]:
                    ctrl[n, tires[axle]] = kt[n, axle] * height + preload[n, axle]


@njit(cache=True)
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


@njit(cache=True)
def record_and_command(step: int, sens: np.ndarray, qacc: np.ndarray, before: np.ndarray, now: np.ndarray,
                       acceleration: np.ndarray, *law) -> None:  # fmt: skip
    """:func:`record`, then :func:`command` on the completed last row (``law``: :func:`command`'s arguments after
    ``before``): a loop's one call a physics step."""
    record(sens, qacc, before, now, acceleration)
    command(step, sens, before, *law)
