"""Trucks of the complex model stepped together: the arrays :mod:`mjsusp.sim.kernel` works on, and their shares.

A :class:`Fleet` holds, one row a truck, every constant and every piece of state that the compiled forces need,
built from the trucks' prepared runs. :func:`step_fleet` steps its trucks, each on its own ``MjData``, in lockstep
(:func:`mjsusp.sim.lockstep.driving_steps`: ``mj_step1``, the forces, ``mj_step2``, the implicit slip), one
:class:`DrivingShare` of them a thread, so that a truck's record is the same in a batch of any size as alone. A
fleet with a semi-active truck records rows ``row_width`` wide: the dampers' coefficients of each step after
:data:`mjsusp.model.driving.COLUMNS` (:mod:`mjsusp.sim.kernel`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import mujoco
import numpy as np

from mjsusp.laws.batch import LawBatch
from mjsusp.model import driving
from mjsusp.model.mjcf import TruckModel, hub_rest_height
from mjsusp.sim import kernel as k
from mjsusp.sim.lockstep import Share, driving_steps, run_in_lockstep, shares_of
from mjsusp.sim.native import DataFields, step_functions


def _addresses(tm: TruckModel) -> np.ndarray:
    a = np.zeros(k.NA, dtype=np.int64)
    sensors = tm.sensors
    a[k.I_POS_F], a[k.I_POS_R] = sensors["wheel_front_pos"].start, sensors["wheel_rear_pos"].start
    a[k.I_VEL_F], a[k.I_VEL_R] = sensors["wheel_front_linvel"].start, sensors["wheel_rear_linvel"].start
    a[k.I_SPIN_F], a[k.I_SPIN_R] = tm.spin_front.qvel, tm.spin_rear.qvel
    a[k.I_SUSP_F], a[k.I_SUSP_R] = tm.suspension_front.qvel, tm.suspension_rear.qvel
    a[k.I_BODY_F], a[k.I_BODY_R] = tm.wheel_bodies
    a[k.I_DAMPER_F], a[k.I_DAMPER_R] = tm.damper_front, tm.damper_rear
    a[k.I_ACTUATOR_F], a[k.I_ACTUATOR_R] = tm.actuator_front, tm.actuator_rear
    a[k.I_DRIVE_TORQUE] = tm.drive_torque
    a[k.I_DRIVE], a[k.I_HEAVE], a[k.I_PITCH] = tm.drive.qvel, tm.heave.qvel, tm.pitch.qvel
    return a


def _parameters(tm: TruckModel, command: driving.DriveCommand, dt: float, chassis: np.ndarray) -> np.ndarray:
    truck = tm.truck
    vehicle = truck.vehicle
    tire, aero, line, cruise = vehicle.tire, vehicle.aero, vehicle.driveline, vehicle.cruise
    p = np.zeros(k.NP)
    p[k.P_MU], p[k.P_SATURATION], p[k.P_SPEED_MIN] = (
        tire.friction_coefficient,
        tire.slip_saturation,
        tire.slip_speed_min,
    )
    p[k.P_C1], p[k.P_C2], p[k.P_C3], p[k.P_C4] = tire.rolling_c1, tire.rolling_c2, tire.rolling_c3, tire.rolling_c4
    p[k.P_PRESSURE] = tire.pressure
    p[k.P_DRAG] = 0.5 * aero.drag_coefficient * aero.frontal_area * aero.air_density
    p[k.P_KP], p[k.P_KD] = cruise.proportional_gain, cruise.derivative_gain
    p[k.P_FINAL_DRIVE], p[k.P_UPSHIFT], p[k.P_DOWNSHIFT] = line.final_drive, line.upshift_speed, line.downshift_speed
    p[k.P_LIGHT_SHARE] = line.light_load_share
    p[k.P_DEMAND_FILTER] = min(1.0, dt / line.demand_time_constant)
    p[k.P_SHIFT_STEPS] = int(round(line.shift_interval / dt))
    p[k.P_SET_SPEED] = command.set_speed
    p[k.P_ENGINE_TORQUE] = math.nan if command.engine_torque is None else command.engine_torque
    p[k.P_ENGINE_OFF_AT] = math.nan if command.engine_off_at is None else command.engine_off_at
    p[k.P_REST] = hub_rest_height(truck)
    x0, x1 = float(tm.road_x[0]), float(tm.road_x[-1])
    p[k.P_ROAD_X0], p[k.P_ROAD_INVERSE_DX] = x0, (tm.road_x.size - 1) / (x1 - x0)
    p[k.P_ROAD_LAST] = tm.road_x.size - 2
    p[k.P_CHASSIS_X0], p[k.P_CHASSIS_Z0] = chassis[0], chassis[2]
    p[k.P_NMAP], p[k.P_NGEAR] = len(vehicle.engine.speeds), len(line.gear_ratios)
    bushings = vehicle.bushings
    for side, (axle, travel, stiffness) in enumerate(
        ((truck.front, bushings.travel_front, bushings.stiffness_front), (truck.rear, bushings.travel_rear,
                                                                           bushings.stiffness_rear))
    ):  # fmt: skip
        base = k.P_AXLE + k.AXLE_STRIDE * side
        p[base + k.A_KT], p[base + k.A_BT] = axle.tire_stiffness, axle.tire_damping
        p[base + k.A_PRELOAD], p[base + k.A_RADIUS] = tm.tire_preload[side], axle.wheel_radius
        p[base + k.A_TRAVEL], p[base + k.A_BUSHING] = travel, stiffness
    return p


class Fleet:
    """N trucks of the complex model, one row of every array a truck (see :mod:`mjsusp.sim.kernel`).

    Parameters
    ----------
    truck_models, laws, commands
        Each truck's compiled model (tire forces applied by the package), feedback law and drive command. The
        models must share one layout (compiled from one template; roads of any length). Each law is applied by its
        family (:func:`mjsusp.laws.registry.family_for` of its approach).
    dt : float
        Physics timestep, s (the models' own).
    """

    def __init__(
        self, truck_models: Sequence[TruckModel], laws: Sequence, commands: Sequence[driving.DriveCommand], dt: float
    ):
        self.truck_models, self.laws, self.commands, self.dt = list(truck_models), list(laws), list(commands), dt
        model = truck_models[0].model
        self.n = n = len(self.truck_models)
        self.addresses = _addresses(truck_models[0])
        self.law_batch = LawBatch(self.laws, self.truck_models, dt)
        #: the records' width: driving.COLUMNS, and the dampers' coefficients where a family's vary
        self.row_width = k.ROW_WIDTH_SEMI_ACTIVE if self.law_batch.variable_damping else len(driving.COLUMNS)
        self.params = np.stack(
            [_parameters(tm, c, dt, tm.model.body("chassis").pos) for tm, c in zip(self.truck_models, self.commands)]
        )
        width = max(max(len(tm.truck.vehicle.engine.speeds), len(tm.truck.vehicle.driveline.gear_ratios))
                    for tm in self.truck_models)  # fmt: skip
        self.maps = np.zeros((n, 3, width))
        for i, tm in enumerate(self.truck_models):
            vehicle = tm.truck.vehicle
            self.maps[i, 0, : len(vehicle.engine.speeds)] = vehicle.engine.speeds
            self.maps[i, 1, : len(vehicle.engine.torques)] = vehicle.engine.torques
            self.maps[i, 2, : len(vehicle.driveline.gear_ratios)] = vehicle.driveline.gear_ratios
        longest = max(tm.road_z.size for tm in self.truck_models)
        self.roads = np.zeros((n, longest))
        for i, tm in enumerate(self.truck_models):
            self.roads[i, : tm.road_z.size] = tm.road_z
            self.roads[i, tm.road_z.size :] = tm.road_z[-1]
        # the sparse mass matrix's entries as (row, column) pairs
        rows, cols = [], []
        for i in range(model.nv):
            for j in range(model.M_rownnz[i]):
                rows.append(i)
                cols.append(model.M_colind[model.M_rowadr[i] + j])
        self.mass_rows, self.mass_cols = np.array(rows, dtype=np.int64), np.array(cols, dtype=np.int64)
        self.state = np.zeros((n, k.NS))
        self.previous_sensors = np.zeros((n, model.nsensordata))
        self.patches = np.zeros((n, 2, model.nv))
        self.response = np.zeros((n, 2, model.nv))

    def start(self, i: int, data: mujoco.MjData) -> None:
        """Truck ``i`` at static equilibrium over its road's start at its set speed, wheels rolling, in gear
        (:meth:`mjsusp.model.mjcf.TruckModel.set_initial_state`); ``data`` is left forwarded at that state."""
        tm, speed = self.truck_models[i], self.commands[i].set_speed
        p, st = self.params[i], self.state[i]
        x_front, x_rear = tm.wheel_x(0.0)
        road = self.roads[i]
        tm.set_initial_state(data, float(k._road(p, road, x_front)[0]), float(k._road(p, road, x_rear)[0]), speed)
        truck = tm.truck
        data.qvel[tm.spin_front.qvel] = speed / truck.front.wheel_radius
        data.qvel[tm.spin_rear.qvel] = speed / truck.rear.wheel_radius
        st[:] = 0.0
        st[k.S_GEAR] = driving.starting_gear(truck.vehicle, speed / truck.rear.wheel_radius)
        st[k.S_LAST_SHIFT] = -p[k.P_SHIFT_STEPS]
        st[k.S_SHIFT_DEMAND] = math.nan
        st[k.S_PREVIOUS_SPEED] = speed
        (z_front, slope_front), (z_rear, slope_rear) = k._road(p, road, x_front), k._road(p, road, x_rear)
        self.law_batch.start(i, speed, np.array([z_front, z_rear, slope_front, slope_rear]))  # on the road under it
        mujoco.mj_forward(tm.model, data)
        a = self.addresses
        st[k.S_HUB_VX_F], st[k.S_HUB_VZ_F] = data.sensordata[a[k.I_VEL_F]], data.sensordata[a[k.I_VEL_F] + 2]
        st[k.S_HUB_VX_R], st[k.S_HUB_VZ_R] = data.sensordata[a[k.I_VEL_R]], data.sensordata[a[k.I_VEL_R] + 2]
        self.previous_sensors[i] = data.sensordata

    def started(self) -> list[mujoco.MjData]:
        """An ``MjData`` for each truck, started (:meth:`start`)."""
        datas = [mujoco.MjData(tm.model) for tm in self.truck_models]
        for i, data in enumerate(datas):
            self.start(i, data)
        return datas

    def integrators(self, i: int) -> dict[str, list[float]] | None:
        """What truck ``i``'s law says of its state now (its family's ``end_summary``): a law with integral action
        its integrators, ξ (m s, front and rear) and the time each has held at a limit (s, anti-windup); None for
        the others."""
        return self.law_batch.end_summary(i)

    def constants(self, select: slice) -> tuple:
        """The kernel's per-truck arrays of the trucks ``select`` (views: the kernel's updates of the state are the
        fleet's)."""
        return (
            self.mass_rows, self.mass_cols, self.previous_sensors[select], self.law_batch.arguments(select),
            self.params[select], self.maps[select], self.roads[select], self.addresses, self.state[select],
            self.patches[select], self.response[select],
        )  # fmt: skip

    def forces(self, step: int, qpos, qvel, sens, energy, mass, ctrl, qfrc, xfrc, rows, select: slice) -> None:
        """The kernel's forces for the trucks ``select`` (the other arrays: those trucks' rows)."""
        k.forces(step, self.dt, qpos, qvel, sens, energy, mass, *self.constants(select), ctrl, qfrc, xfrc, rows)


class DrivingShare(Share):
    """The trucks ``select`` of a fleet that one thread steps (:func:`mjsusp.sim.lockstep.run_in_lockstep`), each on
    its ``MjData`` (started and forwarded), their records in (trucks, chunk_steps + 1, row_width) buffers."""

    def __init__(self, fleet: Fleet, select: slice, datas: Sequence[mujoco.MjData], chunk_steps: int) -> None:
        fields = DataFields([tm.model for tm in fleet.truck_models[select]], datas)
        buffers = [(np.zeros((len(datas), chunk_steps + 1, fleet.row_width)),) for _ in range(2)]
        super().__init__(select.start, fields, buffers)
        self.fleet = fleet
        self.constants = fleet.constants(select)

    def step(self, start: int, count: int, buffers: tuple[np.ndarray, ...]) -> None:
        """Rows ``start`` … ``start + count`` (row k: step k's start and its forces) into the buffer's rows 0 …
        ``count``; after the first chunk, row 0 is the last chunk's last, carried."""
        first_step, first_slot, steps = (0, 0, count + 1) if start == 0 else (start + 1, 1, count)
        f = self.fields
        driving_steps(first_step, first_slot, steps, self.fleet.dt, step_functions(), f.models, f.datas, f.fields,
                      f.sizes, self.constants, buffers[0])  # fmt: skip

    def deliver(self, start: int, count: int, slot: int, take_chunk) -> None:
        """Each truck's rows of the chunk to ``take_chunk(truck, start, rows, warnings)``."""
        (rows,) = self.buffers[slot]
        for n, warnings in enumerate(self.warnings[slot]):
            take_chunk(self.first + n, start, rows[n, : count + 1], warnings)


def step_fleet(fleet: Fleet, datas: Sequence[mujoco.MjData], nstep: int, chunk_steps: int, nthread: int,
               take_chunk) -> None:  # fmt: skip
    """Step every truck of ``fleet`` on its ``datas`` (started, :meth:`Fleet.start`) for ``nstep`` steps, and one
    beyond for the last row's accelerations, on ``nthread`` threads (0: all CPUs); ``take_chunk(truck, start, rows,
    warnings)`` gets every chunk of each truck's records."""
    shares = [DrivingShare(fleet, part, datas[part], chunk_steps) for part in shares_of(fleet.n, nthread)]
    run_in_lockstep(shares, nstep, chunk_steps, take_chunk)
