"""The constant-speed modes' command (``linear``, ``limited``) compiled over a batch of trucks: one call a physics step.

Every physics step k, for each truck n,

    ctrl = K·s_k + K_previous·s_(k−1) + offset[k]                          (:class:`mjsusp.controller.FeedbackLaw`)

then the power limit |F·v| ≤ P on the force actuators (:func:`mjsusp.controller.power_limited_force`, compiled), a
semi-active law's dampers −c·v̂ with c from :func:`mjsusp.semiactive.damping` (compiled) on the law's centred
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

from mjsusp.sim.kernel import _centred, _damping, _power_limited_force


class Laws:
    """The arrays :func:`command` takes for a batch of constant-speed runs (one row a truck), made once a run.

    ``slack`` is each run's :func:`mjsusp.sim.engine._slack_tires` (empty where lift-off is not modelled: then for
    every run); ``road_start`` the runs' (nstep + 2, 2) road heights under the wheels, shared where equal.
    """

    def __init__(self, laws: Sequence, slack: Sequence[list], road_starts: Sequence[np.ndarray]) -> None:
        first = laws[0]
        used = np.zeros(first.K.shape[1], dtype=bool)
        for law in laws:
            used |= (law.K != 0.0).any(axis=0) | (law.K_previous != 0.0).any(axis=0)
        self.columns = np.flatnonzero(used).astype(np.int64)
        self.K = np.ascontiguousarray(np.stack([law.K[:, self.columns] for law in laws]))
        self.K_previous = np.ascontiguousarray(np.stack([law.K_previous[:, self.columns] for law in laws]))
        self.offsets = np.stack([law.offset for law in laws]) if len(laws) > 1 else first.offset[None]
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
            shared = all(np.array_equal(road, road_starts[0]) for road in road_starts)
            self.road = road_starts[0][None] if shared else np.stack(road_starts)
        else:
            self.tires = self.hub_columns = np.zeros(0, dtype=np.int64)
            self.kt = self.preload = self.lift = np.zeros((len(laws), 0))
            self.road = np.zeros((1, 1, 2))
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
            self.columns, self.K, self.K_previous, self.offsets, self.actuators, self.velocity_columns, self.power,
            self.limited, self.slack, self.tires, self.hub_columns, self.road, self.lift, self.kt, self.preload,
            self.semi, self.dampers, self.suspension, self.heave, self.pitch, self.semi_parameters,
        )  # fmt: skip


@njit(cache=True)
def command(
    step: int,
    sens: np.ndarray,
    before: np.ndarray,
    columns: np.ndarray,
    K: np.ndarray,
    K_previous: np.ndarray,
    offsets: np.ndarray,
    actuators: np.ndarray,
    velocity_columns: np.ndarray,
    power: np.ndarray,
    limited: bool,
    slack: bool,
    tires: np.ndarray,
    hub_columns: np.ndarray,
    road: np.ndarray,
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
    one_road = road.shape[0] == 1
    one_offset = offsets.shape[0] == 1
    for n in range(trucks):
        o = 0 if one_offset else n
        for i in range(nu):
            now = 0.0
            for c in range(ncolumns):
                now += K[n, i, c] * sens[n, columns[c]]
            earlier = 0.0
            for c in range(ncolumns):
                earlier += K_previous[n, i, c] * before[n, columns[c]]
            ctrl[n, i] = now + earlier + offsets[o, step, i]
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
            r = 0 if one_road else n
            for side in range(tires.size):
                height = road[r, step, side]
                if sens[n, hub_columns[side]] >= height + lift[n, side]:
                    ctrl[n, tires[side]] = kt[n, side] * height + preload[n, side]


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


@njit(cache=True)
def _truck_rows(values: np.ndarray, n: int) -> np.ndarray:
    """Truck ``n``'s row of a per-truck array (as a one-row array); an array of one row shared by every truck."""
    return values if values.shape[0] == 1 else values[n : n + 1]


@njit(cache=True)
def truck_law(law: tuple, n: int) -> tuple:
    """:meth:`Laws.arguments` of truck ``n`` alone: its rows of the per-truck arrays, the shared ones as they are
    (the order of :func:`command`'s parameters)."""
    return (
        law[0], law[1][n : n + 1], law[2][n : n + 1], _truck_rows(law[3], n), law[4], law[5], law[6][n : n + 1],
        law[7], law[8], law[9], law[10], _truck_rows(law[11], n), law[12][n : n + 1], law[13][n : n + 1],
        law[14][n : n + 1], law[15][n : n + 1], law[16], law[17], law[18], law[19], law[20][n : n + 1],
    )  # fmt: skip
