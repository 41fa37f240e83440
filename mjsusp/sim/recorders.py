"""What a run records: chunks of per-step snapshots, the trace's columns made from them, and the recorders.

Every stepping loop (:mod:`mjsusp.sim.engine`) hands each chunk of snapshots, every physics step included, to
its recorders (:class:`ChunkRecorder`), which do the rest vectorised: the trace at the log rate
(:class:`TraceRecorder`), the statistics over every step (:class:`StatisticsRecorder`), a driving run's speed,
gears and engine (:class:`DrivingSummaryRecorder`); the energy ledgers are in :mod:`mjsusp.sim.ledger`.
docs/design.md (section 6) lists every trace column with its unit and sign.

A semi-active run (:mod:`mjsusp.laws.skyhook`) has its dampers' coefficient at every snapshot (``Chunk.damping``):
its
``damper_power_*`` is c_k·susp_vel² with that c_k, and its trace carries c_k after the other columns
(``damping_f``, ``damping_r``: :func:`trace_column_names`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from mjsusp.model import driving
from mjsusp.model.mjcf import hub_rest_height
from mjsusp.model.vehicle import LoadedTruck
from mjsusp.sim.chunk import Chunk, ChunkRecorder  # noqa: F401 (importable from here)
from mjsusp.sim.ledger import DRIVING_LOSSES, DRIVING_WORK, SUPPLY
from mjsusp.sim.prepare import PreparedRun

TRACE_COLUMNS = (
    "t",
    "x",
    "z_cg",
    "theta",
    "zdot_cg",
    "thetadot",
    "zddot_cg",
    "thetaddot",
    "zddot_sf",
    "zddot_sr",
    "z_uf",
    "z_ur",
    "zdot_uf",
    "zdot_ur",
    "z_rf",
    "z_rr",
    "susp_defl_f",
    "susp_defl_r",
    "susp_vel_f",
    "susp_vel_r",
    "tire_defl_f",
    "tire_defl_r",
    "tire_force_f",
    "tire_force_r",
    "act_force_f",
    "act_force_r",
    "act_power_f",
    "act_power_r",
    "damper_power_f",
    "damper_power_r",
)
STATISTICS = (
    "zddot_cg",
    "thetaddot",
    "zddot_sf",
    "zddot_sr",
    "susp_defl_f",
    "susp_defl_r",
    "tire_defl_f",
    "tire_defl_r",
    "act_force_f",
    "act_force_r",
    "act_power_f",
    "act_power_r",
)


def trace_columns(
    truck: LoadedTruck, body: dict[str, np.ndarray], axles: dict[str, dict[str, np.ndarray]]
) -> dict[str, np.ndarray]:
    """The trace's fixed columns (docs/design.md, section 6) from a rollout's raw quantities at every snapshot
    (both kinds of rollout).

    Parameters
    ----------
    body : dict
        ``t, x, z_cg, theta, zdot_cg, thetadot, zddot_cg, thetaddot`` (s, m, rad, m/s, rad/s, m/s², rad/s²).
    axles : dict
        For ``"f"`` and ``"r"``: ``z_u`` (hub height about rest, m), ``zdot_u``, ``z_r`` (road under the wheel),
        ``defl``, ``defl_vel`` (suspension), ``tire_force`` and ``act_force`` (N).
    """
    theta, thetadot, thetaddot, zddot_cg = body["theta"], body["thetadot"], body["thetaddot"], body["zddot_cg"]
    # a point of the chassis at x from the CG: z = z_cg + x·sin θ
    rotational = np.cos(theta) * thetaddot - np.sin(theta) * thetadot**2
    columns = dict(body)
    columns["zddot_sf"] = zddot_cg + truck.cg_to_front * rotational
    columns["zddot_sr"] = zddot_cg - truck.cg_to_rear * rotational
    for suffix, parameters in (("f", truck.front), ("r", truck.rear)):
        axle = axles[suffix]
        velocity, force = axle["defl_vel"], axle["act_force"]
        columns.update(
            {
                f"z_u{suffix}": axle["z_u"],
                f"zdot_u{suffix}": axle["zdot_u"],
                f"z_r{suffix}": axle["z_r"],
                f"susp_defl_{suffix}": axle["defl"],
                f"susp_vel_{suffix}": velocity,
                f"tire_defl_{suffix}": axle["z_u"] - axle["z_r"],
                f"tire_force_{suffix}": axle["tire_force"],
                f"act_force_{suffix}": force,
                f"act_power_{suffix}": force * velocity,
                f"damper_power_{suffix}": parameters.suspension_damping * velocity**2,
            }
        )
    return columns


def trace_column_names(run: PreparedRun) -> tuple[str, ...]:
    """The columns of ``run``'s trace: :data:`TRACE_COLUMNS` (constant speed) or :data:`DRIVING_TRACE_COLUMNS`
    (``nonlinear``), and the columns its law family adds after them (a semi-active run's ``damping_f``,
    ``damping_r``)."""
    names = DRIVING_TRACE_COLUMNS if run.driving else TRACE_COLUMNS
    return names + run.family.columns


def _variable_damping_columns(chunk: Chunk, columns: dict[str, np.ndarray]) -> None:
    """A run whose dampers' coefficients vary (its law family's ``variable_damping``): the coefficients
    (``damping_*``) and the power its dampers dissipate at each row, c·v²."""
    if chunk.damping is None:
        return
    for side, suffix in enumerate("fr"):
        damping = chunk.damping[:, side].copy()  # the buffer is reused by the next chunk
        columns[f"damping_{suffix}"] = damping
        columns[f"damper_power_{suffix}"] = damping * columns[f"susp_vel_{suffix}"] ** 2


def snapshot_columns(run: PreparedRun, chunk: Chunk) -> dict[str, np.ndarray]:
    """The trace's quantities (the fixed columns, docs/design.md) at every snapshot of ``chunk``."""
    tm, spec = run.truck_model, run.spec
    s = chunk.sensordata
    index = np.arange(chunk.start, chunk.start + s.shape[0])
    by_column = np.ascontiguousarray(s.T)  # one pass (a column at a time is a pass each); the buffer is reused

    def column(at: int) -> np.ndarray:
        return by_column[at]

    def sensor(name: str, component: int = 0) -> np.ndarray:
        return column(tm.sensors[name].start + component)

    rest = hub_rest_height(tm.truck)
    body = {
        "t": index * spec.dt,
        "x": sensor("drive_pos"),
        "z_cg": sensor("heave_pos"),
        "theta": sensor("pitch_pos"),
        "zdot_cg": sensor("heave_vel"),
        "thetadot": sensor("pitch_vel"),
        # the step's qacc after its sensors: the heave and pitch joints' are the CG's accelerations in the world
        "zddot_cg": column(tm.model.nsensordata + tm.heave.qvel),
        "thetaddot": column(tm.model.nsensordata + tm.pitch.qvel),
    }
    z_r = run.road_start[index]
    axles = {
        axle.suffix: {
            "z_u": column(axle.hub_z) - rest,
            "zdot_u": column(axle.hub_vz),
            "z_r": z_r[:, i],
            "defl": column(axle.suspension_pos),
            "defl_vel": column(axle.suspension_vel),
            "tire_force": column(axle.tire_force),
            "act_force": column(axle.actuator_force),
        }
        for i, axle in enumerate(run.axles)
    }
    columns = trace_columns(tm.truck, body, axles)
    for axle in run.axles:
        columns[f"damper_force_{axle.suffix}"] = column(axle.damper_force)  # not a trace column: the ledger's
    _variable_damping_columns(chunk, columns)
    return columns


class TraceRecorder:
    """The trace at the log rate: the fixed columns (and ``columns`` beyond them), one row every ``log_every``
    physics steps."""

    def __init__(self, columns: Sequence[str] = TRACE_COLUMNS) -> None:
        self.columns = tuple(columns)
        self._rows: list[np.ndarray] = []

    def record(self, run: PreparedRun, chunk: Chunk) -> None:
        first = 0 if chunk.start == 0 else 1  # the first snapshot of a later chunk was the last of the previous
        index = np.arange(chunk.start + first, chunk.start + chunk.sensordata.shape[0])
        keep = index % run.spec.log_every == 0
        if not keep.any():
            return
        columns = chunk.columns
        offset = np.nonzero(keep)[0] + first
        self._rows.append(np.column_stack([columns[name][offset] for name in self.columns]))

    def trace(self) -> np.ndarray:
        """(rows, len(columns))."""
        return np.vstack(self._rows) if self._rows else np.empty((0, len(self.columns)))


#: The trace column whose ISO 2631-1 Wk-weighted RMS is the summary's ``comfort`` (:meth:`StatisticsRecorder.comfort`)
COMFORT_COLUMN = "zddot_sf"


#: The half-car state x (eq 6-23) and the actuators' forces u as the trace has them: the design's cost is on these.
COST_COLUMNS = (
    "susp_defl_f", "thetadot", "tire_defl_f", "zdot_uf", "susp_defl_r", "zdot_cg", "tire_defl_r", "zdot_ur",
    "act_force_f", "act_force_r",
)  # fmt: skip


class StatisticsRecorder:
    """RMS and peak |value| of the main signals over every physics step; tire-force minimum and lift-off time;
    the Wk-weighted RMS of ``COMFORT_COLUMN`` (:meth:`comfort`)."""

    def __init__(self) -> None:
        self._squares = dict.fromkeys(STATISTICS, 0.0)
        self._peaks = dict.fromkeys(STATISTICS, 0.0)
        self._count = 0
        self._tire_min = [math.inf, math.inf]
        self._liftoff_steps = [0, 0]
        self._wk: tuple[np.ndarray, np.ndarray] | None = None  # the Wk filter at the physics rate and its state
        self._wk_squares = 0.0
        self._cost: np.ndarray | None = None  # M of the design's cost on (x, u), once a run is seen
        self._cost_sum = 0.0
        self._bushing_steps = [0, 0]

    def record(self, run: PreparedRun, chunk: Chunk) -> None:
        columns = chunk.columns
        rows = slice(0, -1)  # each step once: its start snapshot
        for name in STATISTICS:
            values = columns[name][rows]
            self._squares[name] += float(np.dot(values, values))
            self._peaks[name] = max(self._peaks[name], float(np.max(np.abs(values), initial=0.0)))
        self._weigh(columns[COMFORT_COLUMN][rows], run.spec.dt)
        self._add_cost(run, columns, rows)
        bushings = run.truck_model.truck.vehicle.bushings
        for axle, (suffix, travel) in enumerate(zip("fr", (bushings.travel_front, bushings.travel_rear))):
            self._bushing_steps[axle] += int(np.count_nonzero(np.abs(columns[f"susp_defl_{suffix}"][rows]) > travel))
            force = columns[f"tire_force_{suffix}"][rows]
            self._tire_min[axle] = min(self._tire_min[axle], float(np.min(force, initial=math.inf)))
            self._liftoff_steps[axle] += int(np.count_nonzero(force <= 0.0))
        self._count += chunk.sensordata.shape[0] - 1

    def _weigh(self, values: np.ndarray, dt: float) -> None:
        """Run ``values`` (every physics step, in order) through the Wk filter, its state carried from chunk to
        chunk, so that the weighted signal is the one :func:`mjsusp.analysis.metrics.wk_filter` gives the whole run."""
        from mjsusp.model.iso2631 import sosfilt, wk_sos

        if self._wk is None:
            sos = wk_sos(1.0 / dt)
            self._wk = sos, np.zeros((sos.shape[0], 2))
        sos, state = self._wk
        weighted, state = sosfilt(sos, values, zi=state)
        self._wk = sos, state
        self._wk_squares += float(np.dot(weighted, weighted))

    def _add_cost(self, run: PreparedRun, columns: dict[str, np.ndarray], rows: slice) -> None:
        """Add each step's (x; u)ᵀ·M·(x; u), the design's own cost (:meth:`cost`)."""
        weights = run.design.weights
        if weights is None:
            return
        if self._cost is None:
            from mjsusp.design.road_response import cost_matrix

            self._cost = cost_matrix(weights, run.truck_model.truck)
        xu = np.column_stack([columns[name][rows] for name in COST_COLUMNS])
        self._cost_sum += float(np.sum((xu @ self._cost) * xu))

    def cost(self) -> float | None:
        """The design's own quadratic cost per second over every physics step: the mean of xᵀQx + 2xᵀNu + uᵀRu with
        x the half-car state (eq 6-23, from the trace's columns ``COST_COLUMNS``), u the actuators' applied forces
        and the design's weights on the truck as loaded (:func:`mjsusp.design.road_response.cost_matrix`); None for
        a design without weights (passive, skyhook)."""
        return None if self._cost is None else self._cost_sum / max(self._count, 1)

    def comfort(self) -> float:
        """ISO 2631-1 Wk-weighted RMS of ``COMFORT_COLUMN`` over every physics step, m/s² (the summary's ``comfort``;
        docs/design.md, section 7)."""
        return math.sqrt(self._wk_squares / max(self._count, 1))

    def summary(self, dt: float) -> dict[str, Any]:
        n = max(self._count, 1)
        result: dict[str, Any] = {
            "rms": {name: math.sqrt(self._squares[name] / n) for name in STATISTICS},
            "peak": dict(self._peaks),
        }
        result["tire_force_min"] = {"front": self._tire_min[0], "rear": self._tire_min[1]}
        result["liftoff_time"] = {"front": self._liftoff_steps[0] * dt, "rear": self._liftoff_steps[1] * dt}
        result["bushing_time"] = {"front": self._bushing_steps[0] * dt, "rear": self._bushing_steps[1] * dt}
        return result


#: A driving run's trace: the fixed columns, the driving quantities, then every ledger term's work since the
#: start (``work_<term>``, J, integrated at every physics step: a window's energy is a difference of two rows),
#: the actuators' supply last (``work_actuator_drawn``, ``work_actuator_regenerated``).
DRIVING_TRACE_COLUMNS = (
    TRACE_COLUMNS + driving.TRACE_EXTRA + tuple(f"work_{name}" for name in DRIVING_WORK + DRIVING_LOSSES + SUPPLY)
)


def driving_columns(run: PreparedRun, chunk: Chunk) -> dict[str, np.ndarray]:
    """The trace's quantities (the fixed columns and ``driving.TRACE_EXTRA``) and the ledger's, at every row."""
    rows = chunk.sensordata

    def column(name: str) -> np.ndarray:
        return rows[:, driving.INDEX[name]].copy()

    rest = hub_rest_height(run.truck_model.truck)
    body = {"t": np.arange(chunk.start, chunk.start + rows.shape[0]) * run.spec.dt}
    body.update({name: column(name) for name in ("x", "z_cg", "theta", "zdot_cg", "thetadot", "zddot_cg", "thetaddot")})
    axles = {
        suffix: {
            "z_u": column(f"hub_z_{suffix}") - rest,
            "zdot_u": column(f"hub_vz_{suffix}"),
            "z_r": column(f"z_road_{suffix}"),
            "defl": column(f"defl_{suffix}"),
            "defl_vel": column(f"defl_vel_{suffix}"),
            "tire_force": column(f"normal_{suffix}"),
            "act_force": column(f"act_force_{suffix}"),
        }
        for suffix in "fr"
    }
    columns = trace_columns(run.truck_model.truck, body, axles)
    for name in (
        "speed",
        "engine_torque",
        "engine_speed",
        "gear",
        "drive_torque",
        "drag_force",
        "xdot",
        "energy_potential",
        "energy_kinetic",
    ):
        columns[name] = column(name)
    for suffix in "fr":
        for name in ("traction", "slip", "bushing_force"):
            columns[f"{name}_{suffix}"] = column(f"{name}_{suffix}")
    _variable_damping_columns(chunk, columns)
    return columns


class DrivingSummaryRecorder:
    """Speed, distance, engine and gears over a driving run."""

    def __init__(self) -> None:
        self.speeds: list[np.ndarray] = []
        self.gears: list[np.ndarray] = []
        self.torques: list[np.ndarray] = []
        self.x_end = 0.0

    def record(self, run: PreparedRun, chunk: Chunk) -> None:
        first = 0 if chunk.start == 0 else 1
        columns = chunk.columns
        self.speeds.append(columns["speed"][first:])
        self.gears.append(columns["gear"][first:])
        self.torques.append(columns["engine_torque"][first:])
        self.x_end = float(columns["x"][-1])

    def summary(self, run: PreparedRun) -> dict[str, Any]:
        speed, gear, torque = (np.concatenate(parts) for parts in (self.speeds, self.gears, self.torques))
        ceiling = run.truck_model.truck.vehicle.engine.peak_torque
        return {
            "set_speed": run.spec.speed,
            "engine_torque": run.spec.engine_torque,
            "engine_off_at": run.spec.engine_off_at,
            "speed_start": float(speed[0]),
            "speed_end": float(speed[-1]),
            "speed_mean": float(np.mean(speed)),
            "speed_min": float(np.min(speed)),
            "speed_max": float(np.max(speed)),
            "distance": self.x_end,
            "gear_end": int(gear[-1]),
            "gears_used": sorted({int(g) for g in np.unique(gear)}),
            "engine_torque_mean": float(np.mean(torque)),
            "full_torque_time": float(np.count_nonzero(torque >= ceiling - 1e-6) * run.spec.dt),
        }
