"""The test oracle: the complex model stated on one truck in plain Python (:class:`DrivingTruck`), independent of the
package's one statement of it, the compiled kernel (mjsusp.sim.kernel, stepped by mjsusp.sim.fleet.Fleet), which
follows it operation for operation (tests/test_engine.py compares the two, record for record)."""

from __future__ import annotations

import math

import mujoco
import numpy as np

from mjsusp.laws.controller import FeedbackLaw, power_limited_force
from mjsusp.model.driving import (
    INDEX,
    DriveCommand,
    axle_addresses,
    drag_force,
    full_load_torque,
    rolling_resistance,
    shifted_gear,
    starting_gear,
)
from mjsusp.model.force_laws import RPM, bushing_excess, road_contact, road_point, slip_force
from mjsusp.model.mjcf import TruckModel, hub_rest_height


class DrivingTruck:
    """The complex model's forces on one compiled truck: call :meth:`start`, then every step :meth:`apply` after
    ``mj_step1`` and :meth:`fill_after_step` after ``mj_step2`` (which finishes the step: the implicit slip).
    It applies a law's proportional part only (K, K_previous, the road gains, the power limits): a law with integral
    action or switching dampers is the compiled loop's alone (:mod:`mjsusp.sim.kernel`)."""

    def __init__(self, truck_model: TruckModel, law: FeedbackLaw, command: DriveCommand, dt: float) -> None:
        self.tm, self.law, self.command, self.dt = truck_model, law, command, dt
        model = truck_model.model
        if (
            model.nq != model.nv
            or not np.isin(model.jnt_type, (mujoco.mjtJoint.mjJNT_SLIDE, mujoco.mjtJoint.mjJNT_HINGE)).all()
            or model.dof_damping.any()
            or model.actuator_biasprm[:, 2].any()
            or model.actuator_gainprm[:, 2].any()
        ):
            raise ValueError(
                "the implicit slip step needs a truck of slide and hinge joints (q += dt·v) without velocity-"
                "dependent joint or actuator forces (M·Δv = dt·f)"
            )
        truck = truck_model.truck
        self.vehicle = vehicle = truck.vehicle
        self.rest = hub_rest_height(truck)
        self.road_x0 = float(truck_model.road_x[0])
        self.road_inverse_dx = (truck_model.road_x.size - 1) / float(truck_model.road_x[-1] - truck_model.road_x[0])
        self.road_z = np.ascontiguousarray(truck_model.road_z, dtype=float)
        self.last_segment = len(self.road_z) - 2
        self.axles = axle_addresses(truck_model)
        self.drive, self.heave, self.pitch = truck_model.drive, truck_model.heave, truck_model.pitch
        self.limited = []
        if law.power_limits is not None:
            self.limited = list(zip(law.actuators.tolist(), law.velocity_columns.tolist(), law.power_limits.tolist()))
        self.road_gain = law.gain[:, [2, 6]]  # −G·x's road terms: +G[:, 2]·(z_rf + rest) + G[:, 6]·(z_rr + rest)
        self.suspension_actuators = law.actuators
        self.gear = 0
        self.shift_demand: float | None = None  # the torque asked, N m, low-passed for the shift logic
        self.demand_filter = min(1.0, dt / vehicle.driveline.demand_time_constant)
        self.shift_steps = int(round(vehicle.driveline.shift_interval / dt))
        self.last_shift = -self.shift_steps  # free to shift from the first step
        self.previous_speed = command.set_speed
        self.previous_hub_velocity = [(0.0, 0.0), (0.0, 0.0)]
        self.previous_sensors = np.zeros(model.nsensordata)
        self.acceleration_columns = (INDEX["xddot"], INDEX["zddot_cg"], INDEX["thetaddot"])
        self.act_force_columns = (INDEX["act_force_f"], INDEX["act_force_r"])
        self.traction_columns = (INDEX["traction_f"], INDEX["traction_r"])
        self._term = np.zeros(model.nu)
        # the implicit slip step: the patch Jacobians along t (one row a wheel), M⁻¹ of them, each wheel's
        # (force at the step's start, ∂F/∂v_slip, μ·N) and its patch velocity g·qvel (−v_slip) at the step's start
        nv = model.nv
        self._jacobians = [np.zeros((6, nv)), np.zeros((6, nv))]  # the wheels' (translation; rotation) at the CoM
        self._jacobian_views = [(jac[:3], jac[3:]) for jac in self._jacobians]
        self._patch_weights = [np.zeros(6), np.zeros(6)]  # (t_x, 0, t_z, 0, −r, 0): the patch's velocity along t
        for weights, axle in zip(self._patch_weights, self.axles):
            weights[4] = -axle.radius
        self._patch, self._patch_response = np.zeros((2, nv)), np.zeros((2, nv))
        self._patch_rows = [self._patch[0], self._patch[1]]
        self._coupling = np.zeros((2, 2))
        self._slip_start = [(0.0, 0.0, 0.0), (0.0, 0.0, 0.0)]
        self._slip_velocity = [0.0, 0.0]
        self._extra = np.zeros(2)
        self._change, self._scaled_change = np.zeros(nv), np.zeros(nv)

    def road(self, x: float) -> tuple[float, float]:
        """Height (m) and slope of the heightfield's segment at world x (the end heights hold beyond it)."""
        return road_point(self.road_z, self.road_x0, self.road_inverse_dx, self.last_segment, x)

    def start(self, data: mujoco.MjData, speed: float) -> None:
        """Put the truck at static equilibrium over the road's start at ``speed``, wheels rolling, in gear."""
        tm = self.tm
        x_front, x_rear = tm.wheel_x(0.0)
        tm.set_initial_state(data, self.road(x_front)[0], self.road(x_rear)[0], speed)
        for axle in self.axles:
            data.qvel[axle.spin] = speed / axle.radius
        self.gear = starting_gear(self.vehicle, speed / self.axles[1].radius)
        self.shift_demand = None
        self.previous_speed = speed
        mujoco.mj_forward(tm.model, data)
        self.previous_hub_velocity = [
            (float(data.sensordata[a.hub_vx]), float(data.sensordata[a.hub_vz])) for a in self.axles
        ]
        self.previous_sensors[:] = data.sensordata

    def apply(self, model: mujoco.MjModel, data: mujoco.MjData, step: int) -> list[float]:
        """Compute and apply every force of step ``step`` (after ``mj_step1``); return the step's record row.

        The row's accelerations and applied actuator forces are filled in by :meth:`fill_after_step`.
        """
        vehicle, dt = self.vehicle, self.dt
        tire = vehicle.tire
        mu, saturation, speed_min = tire.friction_coefficient, tire.slip_saturation, tire.slip_speed_min
        qpos, qvel = data.qpos, data.qvel
        sens = data.sensordata
        x, z_cg, theta = float(qpos[self.drive.qpos]), float(qpos[self.heave.qpos]), float(qpos[self.pitch.qpos])
        xdot, zdot, thetadot = float(qvel[self.drive.qvel]), float(qvel[self.heave.qvel]), float(qvel[self.pitch.qvel])
        cos_theta, sin_theta = math.cos(theta), math.sin(theta)
        speed = xdot * cos_theta + zdot * sin_theta
        qfrc = data.qfrc_applied
        qfrc[:] = 0.0

        # drag at the CG (the pitch hinge's anchor: no moment), against the body's x axis
        drag = drag_force(vehicle, speed)
        qfrc[self.drive.qvel] = -drag * cos_theta
        qfrc[self.heave.qvel] = -drag * sin_theta

        # the active suspension and the suspension dampers: the law on the sensors, the road under the hubs
        axle_rows = []
        road_heights = []
        for axle in self.axles:
            road_heights.append(self.road(float(sens[axle.hub_x])))
        ctrl = data.ctrl
        np.dot(self.law.K, sens, out=ctrl)
        np.dot(self.law.K_previous, self.previous_sensors, out=self._term)
        ctrl += self._term
        rest = self.rest
        gain = self.road_gain
        zf, zr = road_heights[0][0] + rest, road_heights[1][0] + rest
        actuators = self.suspension_actuators
        ctrl[actuators[0]] += gain[0, 0] * zf + gain[0, 1] * zr
        ctrl[actuators[1]] += gain[1, 0] * zf + gain[1, 1] * zr
        for actuator, column, limit in self.limited:
            ctrl[actuator] = power_limited_force(ctrl.item(actuator), sens.item(column), limit)
        self.previous_sensors[:] = sens

        # tires, rolling resistance, bushings
        xfrc = data.xfrc_applied
        for i, axle in enumerate(self.axles):
            hub_x, hub_z = float(sens[axle.hub_x]), float(sens[axle.hub_z])
            hub_vx, hub_vz = float(sens[axle.hub_vx]), float(sens[axle.hub_vz])
            last_vx, last_vz = self.previous_hub_velocity[i]
            self.previous_hub_velocity[i] = (hub_vx, hub_vz)
            z_road, _ = road_heights[i]
            # the nearest point of the road's polyline (within the free tire's radius) and the normal from it
            distance, c, s = road_contact(
                self.road_z, self.road_x0, self.road_inverse_dx, self.last_segment, hub_x, hub_z,
                rest + axle.preload / axle.kt,
            )  # fmt: skip
            # the tire damper takes the hub's velocity at the step's middle (as mjsusp.laws.controller explains)
            centred_vx, centred_vz = 1.5 * hub_vx - 0.5 * last_vx, 1.5 * hub_vz - 0.5 * last_vz
            distance_rate = c * centred_vz - s * centred_vx
            spring = axle.preload + axle.kt * (rest - distance)
            if spring <= 0.0:  # the hub beyond the free tire's reach: no spring, no damper, no force at all
                spring = normal = 0.0
            else:
                normal = spring - axle.bt * distance_rate
                if normal < 0.0:  # moving away faster than the tire recovers: it pushes no longer, never pulls
                    normal = 0.0
            radius = axle.radius
            spin = float(qvel[axle.spin])
            wheel_rate = spin - thetadot  # the wheel's angular velocity about world y
            ground_speed = hub_vx * c + hub_vz * s
            traction, kappa, slope_of_force = slip_force(
                normal, radius * wheel_rate - ground_speed, ground_speed, mu, saturation, speed_min
            )
            rolling = rolling_resistance(normal, vehicle)
            rolling_torque = -rolling * radius * max(-1.0, min(1.0, radius * wheel_rate / speed_min))
            # on the wheel at its hub (world frame): N along n and F along t, and the moment of F at the contact
            wrench = xfrc[axle.body]
            wrench[0] = -normal * s + traction * c
            wrench[1] = 0.0
            wrench[2] = normal * c + traction * s
            wrench[3] = 0.0
            wrench[4] = -radius * traction + rolling_torque
            wrench[5] = 0.0
            # the slip force at the contact patch per unit force, in generalised coordinates (g·qvel is the patch's
            # velocity along t, −v_slip): for the implicit step (:meth:`fill_after_step`)
            jacp, jacr = self._jacobian_views[i]
            mujoco.mj_jacBodyCom(model, data, jacp, jacr, axle.body)
            weights = self._patch_weights[i]
            weights[0], weights[2] = c, s
            np.dot(weights, self._jacobians[i], out=self._patch_rows[i])
            self._slip_start[i] = (traction, slope_of_force, mu * normal)
            deflection = float(qpos[axle.suspension.qpos])
            excess = bushing_excess(deflection, axle.travel)
            bushing = -axle.bushing * excess
            qfrc[axle.suspension.qvel] += bushing
            axle_rows.append(
                (
                    hub_x,
                    hub_z,
                    hub_vx,
                    hub_vz,
                    z_road,
                    c,
                    s,
                    distance,
                    normal,
                    spring,
                    traction,
                    kappa,
                    rolling_torque,
                    spin,
                    slope_of_force,
                    deflection,
                    float(qvel[axle.suspension.qvel]),
                    float(ctrl[axle.damper]),
                    0.0,
                    bushing,
                    excess,
                )
            )

        # the driveline: cruise control (or a held throttle) through the gearbox to the rear wheels
        command = self.command
        if command.engine_off_at is not None and step * dt >= command.engine_off_at:
            demand = 0.0
        elif command.engine_torque is not None:
            demand = command.engine_torque
        else:
            error = command.set_speed - speed
            error_rate = -(speed - self.previous_speed) / dt
            demand = max(vehicle.cruise.proportional_gain * error + vehicle.cruise.derivative_gain * error_rate, 0.0)
        if self.shift_demand is None:  # the low-pass starts at the first demand, not at 0 (a light load)
            self.shift_demand = demand
        rear_spin = float(qvel[self.axles[1].spin])
        if step - self.last_shift >= self.shift_steps:
            gear = shifted_gear(vehicle, self.gear, rear_spin, self.shift_demand)
            if gear != self.gear:
                self.gear, self.last_shift = gear, step
        ratio = vehicle.driveline.gear_ratios[self.gear] * vehicle.driveline.final_drive
        engine_rpm = rear_spin * ratio * RPM
        ceiling = full_load_torque(vehicle.engine, engine_rpm)
        engine_torque = min(demand, ceiling)
        self.shift_demand += (demand - self.shift_demand) * self.demand_filter
        self.previous_speed = speed
        wheel_torque = engine_torque * ratio
        ctrl[self.tm.drive_torque] = wheel_torque

        energy = data.energy
        row = [
            x,
            z_cg,
            theta,
            xdot,
            zdot,
            thetadot,
            0.0,
            0.0,
            0.0,
            speed,
            engine_torque,
            engine_rpm,
            float(self.gear + 1),
            wheel_torque,
            drag,
            float(energy[0]),
            float(energy[1]),
        ]
        for values in axle_rows:
            row.extend(values)
        # for the implicit slip step: M⁻¹·g of both patches (M as mj_step1 factorised it), g·M⁻¹·gᵀ, and the
        # slip velocities at the step's start
        patch = self._patch
        mujoco.mj_solveM(model, data, self._patch_response, patch)
        np.dot(patch, self._patch_response.T, out=self._coupling)
        self._slip_velocity = np.dot(patch, qvel).tolist()
        return row

    def implicit_slip(self, row: list[float], data: mujoco.MjData) -> None:
        """Make the step's slip forces implicit (after ``mj_step2``; "Slip, implicitly" in mjsusp.model.driving).

        MuJoCo has stepped with each wheel's slip force F0 of the step's start. The force at the step's end,
        linearised, is F = F0 + k·(v_slip,end − v_slip,start), k = ∂F/∂v_slip; an extra force δF at the patch
        changes the step's end by dt·M⁻¹·g·δF (g: the patch's Jacobian along t), so the slip velocities at the
        end are those MuJoCo reached less W·δF, W = dt·g·M⁻¹·gᵀ (2 × 2, the wheels couple through the chassis).
        Solving (I + K·W)·δF = K·(v_slip,reached − v_slip,start) gives δF; F is held within ±μ·N, and the step's
        acceleration, velocity and position (semi-implicit Euler: q += dt·v) take the extra force's share.
        ``row``'s traction columns become F, the force the hub and the wheel both had over the step.
        """
        (force_f, slope_f, cap_f), (force_r, slope_r, cap_r) = self._slip_start
        if slope_f == 0.0 and slope_r == 0.0:  # both saturated (or off the road): the start's force holds
            return
        dt, qvel = self.dt, data.qvel
        # g·qvel is −v_slip: the slip velocities' change over the step as MuJoCo took it
        end_f, end_r = np.dot(self._patch, qvel).tolist()
        start_f, start_r = self._slip_velocity
        reached_f, reached_r = start_f - end_f, start_r - end_r
        (w_ff, w_fr), (_, w_rr) = self._coupling.tolist()
        a_ff, a_fr = 1.0 + slope_f * w_ff * dt, slope_f * w_fr * dt
        a_rf, a_rr = slope_r * w_fr * dt, 1.0 + slope_r * w_rr * dt
        b_f, b_r = slope_f * reached_f, slope_r * reached_r
        det = a_ff * a_rr - a_fr * a_rf
        extra_f = min(max(force_f + (b_f * a_rr - a_fr * b_r) / det, -cap_f), cap_f) - force_f
        extra_r = min(max(force_r + (a_ff * b_r - a_rf * b_f) / det, -cap_r), cap_r) - force_r
        extra, change, scaled = self._extra, self._change, self._scaled_change
        extra[0], extra[1] = extra_f, extra_r
        np.dot(extra, self._patch_response, out=change)  # M⁻¹·gᵀ·δF: the acceleration the extra force adds
        qacc = data.qacc
        np.add(qacc, change, out=qacc)
        np.multiply(change, dt, out=scaled)
        np.add(qvel, scaled, out=qvel)
        scaled *= dt
        qpos = data.qpos
        np.add(qpos, scaled, out=qpos)
        row[self.traction_columns[0]] = force_f + extra_f
        row[self.traction_columns[1]] = force_r + extra_r

    def fill_after_step(self, row: list[float], data: mujoco.MjData) -> None:
        """Finish step ``row`` after ``mj_step2``: its slip taken implicitly (:meth:`implicit_slip`), then its
        accelerations and the actuator forces MuJoCo applied (after its force limits) in ``row``."""
        self.implicit_slip(row, data)
        qacc = data.qacc
        row[self.acceleration_columns[0]] = float(qacc[self.drive.qvel])
        row[self.acceleration_columns[1]] = float(qacc[self.heave.qvel])
        row[self.acceleration_columns[2]] = float(qacc[self.pitch.qvel])
        for column, axle in zip(self.act_force_columns, self.axles):
            row[column] = float(data.actuator_force[axle.actuator])
