"""The complex model's forces, compiled (numba) over a batch of trucks: one call a physics step for all of them.

This is the package's one statement of the complex model (tires in the road's frame, slip with its implicit step,
rolling resistance, bushings, drag, driveline and cruise control; the law through its family's compiled step), for
N ≥ 1 trucks at once, each truck a row of every array, so that a batch pays the interpreter's cost once a step
rather than once a truck-step, and a single truck pays it once too. The rollout steps it (:mod:`mjsusp.sim.fleet`,
:mod:`mjsusp.sim.lockstep`), and so does the linearisation (:mod:`mjsusp.sim.linearise`, on a one-truck fleet).
The tests keep an independent scalar statement of the model in plain Python as an oracle (tests/scalar_truck.py),
which this follows operation for operation; the two agree to rounding (tests/test_engine.py; docs/design.md,
"Engine").

Layout: ``params`` (N, ``NP``) holds each truck's constants at the ``P_*`` columns (axle constants at
``P_AXLE + AXLE_STRIDE·axle + A_*``); ``state`` (N, ``NS``) the driveline's and the filters' state at the ``S_*``
columns; ``addresses`` (``NA``,) the model's indices at the ``I_*`` entries (one layout for every truck of a
batch: the models are compiled from one template). ``rows`` (N, len(driving.COLUMNS)) receives each truck's
record of the step, in :data:`mjsusp.model.driving.COLUMNS` order.

The implicit slip needs the truck's response to a force at each contact patch, M⁻¹·gᵀ: the patch rows g are
written analytically from the chassis → axle (slide) → wheel (hinge) chain (tested against ``mj_jacBodyCom``),
and M comes from MuJoCo's sparse mass matrix (``MjData.M``, after ``mj_step1``), factorised here (Cholesky of
the 7 × 7 matrix).

The control law
---------------
Each truck's law is its family's compiled step (:mod:`mjsusp.laws.family`), called once a physics step with the
truck's sensors at the step's start and the last step's, and the road under its hubs (heights and slopes): it gives
the suspension actuators' forces and the dampers' ctrl and coefficients, which a wide row (a fleet with a family
whose dampers vary) records at ``R_DAMPING_F``, ``R_DAMPING_R``. The kernel knows no family: the laws of a fleet
come as the addresses of their entry points and each truck's index into them, with each truck's params and state
(``laws``: :class:`mjsusp.laws.batch.LawBatch`, :func:`mjsusp.laws.batch.truck_law`). This module is the truck's
physics only.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from mjsusp.laws.batch import one_truck, truck_law
from mjsusp.model import driving, force_laws, numba_cache  # noqa: F401 (numba_cache: the stamp, before any decorator)

# ------------------------------------------------------------------------------------------------ layouts

#: per-truck constants
(
    P_MU,
    P_SATURATION,
    P_SPEED_MIN,
    P_C1,
    P_C2,
    P_C3,
    P_C4,
    P_PRESSURE,
    P_DRAG,  # ½·C_D·A·ρ, N s²/m²
    P_KP,
    P_KD,
    P_FINAL_DRIVE,
    P_UPSHIFT,
    P_DOWNSHIFT,
    P_LIGHT_SHARE,
    P_DEMAND_FILTER,
    P_SHIFT_STEPS,
    P_SET_SPEED,
    P_ENGINE_TORQUE,  # NaN: cruise control
    P_ENGINE_OFF_AT,  # NaN: never
    P_REST,
    P_ROAD_X0,
    P_ROAD_INVERSE_DX,
    P_ROAD_LAST,  # the last segment's index
    P_CHASSIS_X0,  # the chassis frame's world position at qpos = 0, m
    P_CHASSIS_Z0,
    P_NMAP,  # points of the engine map
    P_NGEAR,
    P_AXLE,
) = range(29)
#: per axle: the tire, the wheel, the bushing
(A_KT, A_BT, A_PRELOAD, A_RADIUS, A_TRAVEL, A_BUSHING, AXLE_STRIDE) = range(7)
NP = P_AXLE + 2 * AXLE_STRIDE

#: per-truck state, carried from step to step
(S_GEAR, S_LAST_SHIFT, S_SHIFT_DEMAND, S_PREVIOUS_SPEED, S_HUB_VX_F, S_HUB_VZ_F, S_HUB_VX_R, S_HUB_VZ_R) = range(8)
#: the implicit slip's values from the step's start to its end (force, ∂F/∂v_slip, μ·N and g·qvel a wheel; W)
(S_FORCE_F, S_SLOPE_F, S_CAP_F, S_PATCH_V_F, S_FORCE_R, S_SLOPE_R, S_CAP_R, S_PATCH_V_R) = range(8, 16)
(S_W_FF, S_W_FR, S_W_RR) = range(16, 19)
NS = 19

#: model addresses (shared by the trucks of a batch)
(
    I_POS_F,
    I_POS_R,
    I_VEL_F,
    I_VEL_R,
    I_SPIN_F,
    I_SPIN_R,
    I_SUSP_F,
    I_SUSP_R,
    I_BODY_F,
    I_BODY_R,
    I_DAMPER_F,
    I_DAMPER_R,
    I_ACTUATOR_F,
    I_ACTUATOR_R,
    I_DRIVE_TORQUE,
    I_DRIVE,
    I_HEAVE,
    I_PITCH,
) = range(18)
NA = 18

_C = driving.INDEX
R_X, R_Z, R_THETA, R_XDOT, R_ZDOT, R_THETADOT = (_C[n] for n in ("x", "z_cg", "theta", "xdot", "zdot_cg", "thetadot"))
R_XDDOT, R_ZDDOT, R_THETADDOT = _C["xddot"], _C["zddot_cg"], _C["thetaddot"]
R_SPEED, R_ENGINE_TORQUE, R_ENGINE_SPEED, R_GEAR = (_C[n] for n in ("speed", "engine_torque", "engine_speed", "gear"))
R_DRIVE_TORQUE, R_DRAG, R_POTENTIAL, R_KINETIC = (
    _C[n] for n in ("drive_torque", "drag_force", "energy_potential", "energy_kinetic")
)
R_AXLE = _C["hub_x_f"]
R_AXLE_STRIDE = _C["hub_x_r"] - _C["hub_x_f"]
_A = {name: _C[f"{name}_f"] - R_AXLE for name in driving.AXLE_ROW}
(RA_HUB_X, RA_HUB_Z, RA_HUB_VX, RA_HUB_VZ, RA_Z_ROAD, RA_COS, RA_SIN, RA_DISTANCE, RA_NORMAL, RA_SPRING) = (
    _A[n] for n in ("hub_x", "hub_z", "hub_vx", "hub_vz", "z_road", "cos", "sin", "distance", "normal", "spring")
)
(RA_TRACTION, RA_SLIP, RA_ROLLING, RA_SPIN, RA_SLIP_STIFFNESS, RA_DEFL, RA_DEFL_VEL) = (
    _A[n] for n in ("traction", "slip", "rolling_torque", "spin", "slip_stiffness", "defl", "defl_vel")
)
(RA_DAMPER, RA_ACT, RA_BUSHING, RA_EXCESS) = (
    _A[n] for n in ("damper_force", "act_force", "bushing_force", "bushing_excess")
)
RPM = force_laws.RPM
#: a wide row's dampers' coefficients over the step (N s/m), after driving.COLUMNS (``OUT_DAMPING_*``)
R_DAMPING_F = len(driving.COLUMNS)
R_DAMPING_R = R_DAMPING_F + 1
ROW_WIDTH_SEMI_ACTIVE = R_DAMPING_R + 1
_slip = force_laws.slip_force
_excess = force_laws.bushing_excess


# ------------------------------------------------------------------------------------------------ force laws


_map_torque, _shift = force_laws.map_torque, force_laws.shifted_gear_on
_road_point, _rolling_force, _road_contact = force_laws.road_point, force_laws.rolling_force, force_laws.road_contact


@njit(cache=True)
def _road(p: np.ndarray, road: np.ndarray, x: float) -> tuple[float, float]:
    """:func:`mjsusp.model.force_laws.road_point` on a truck's road (its parameters ``p``)."""
    return _road_point(road, p[P_ROAD_X0], p[P_ROAD_INVERSE_DX], int(p[P_ROAD_LAST]), x)


# ------------------------------------------------------------------------------------------------ one step


@njit(cache=True)
def forces(
    step: int,
    dt: float,
    qpos: np.ndarray,
    qvel: np.ndarray,
    sens: np.ndarray,
    energy: np.ndarray,
    mass: np.ndarray,
    mass_rows: np.ndarray,
    mass_cols: np.ndarray,
    previous_sensors: np.ndarray,
    laws: tuple,
    params: np.ndarray,
    maps: np.ndarray,
    roads: np.ndarray,
    addresses: np.ndarray,
    state: np.ndarray,
    patches: np.ndarray,
    response: np.ndarray,
    ctrl: np.ndarray,
    qfrc: np.ndarray,
    xfrc: np.ndarray,
    rows: np.ndarray,
) -> None:
    """Every force of step ``step`` for each truck (after ``mj_step1``), and the step's record row.

    ``previous_sensors`` (N, ns): each truck's sensors at the last step; ``laws``: the trucks' laws
    (:meth:`mjsusp.laws.batch.LawBatch.arguments`; the module's docstring); ``mass``
    (N, nM): MuJoCo's sparse M, whose entry k is (``mass_rows[k]``, ``mass_cols[k]``); ``maps`` (N, 3, m): the
    engine map's speeds and torques and the gear ratios; ``roads`` (N, nroad): each truck's road heights;
    ``patches`` (N, 2, nv) receives the patch rows g (the patch's velocity along t is g·qvel) and ``response``
    (N, 2, nv) M⁻¹·gᵀ, for :func:`finish`. ``ctrl``, ``qfrc`` (N, nv) and ``xfrc``
    (N, nbody, 6) receive the forces; ``rows`` (N, ncolumns) the record (accelerations and applied actuator
    forces follow in :func:`finish`).
    """
    a = addresses
    nv = qvel.shape[1]
    ns = sens.shape[1]
    full = np.zeros((nv, nv))
    for n in range(qpos.shape[0]):
        p, s, st, road, patch = params[n], sens[n], state[n], roads[n], patches[n]
        row = rows[n]
        x, z_cg, theta = qpos[n, a[I_DRIVE]], qpos[n, a[I_HEAVE]], qpos[n, a[I_PITCH]]
        xdot, zdot, thetadot = qvel[n, a[I_DRIVE]], qvel[n, a[I_HEAVE]], qvel[n, a[I_PITCH]]
        cos_theta, sin_theta = math.cos(theta), math.sin(theta)
        speed = xdot * cos_theta + zdot * sin_theta
        for k in range(nv):
            qfrc[n, k] = 0.0

        drag = p[P_DRAG] * speed * abs(speed)
        qfrc[n, a[I_DRIVE]] = -drag * cos_theta
        qfrc[n, a[I_HEAVE]] = -drag * sin_theta

        # the law, on the sensors of this step and the last and the road under the hubs
        z_f, slope_f = _road(p, road, s[a[I_POS_F]])
        z_r, slope_r = _road(p, road, s[a[I_POS_R]])
        out = truck_law(laws, n, step, dt, s, previous_sensors[n], z_f, z_r, slope_f, slope_r, s[a[I_POS_F]])
        ctrl[n, a[I_ACTUATOR_F]], ctrl[n, a[I_ACTUATOR_R]] = out[0], out[1]
        ctrl[n, a[I_DAMPER_F]], ctrl[n, a[I_DAMPER_R]] = out[2], out[3]
        if row.shape[0] > R_DAMPING_R:
            row[R_DAMPING_F], row[R_DAMPING_R] = out[4], out[5]
        for k in range(ns):
            previous_sensors[n, k] = s[k]

        # the mass matrix, dense, for the implicit slip (zeros outside M's pattern: the factor fills them in)
        for i in range(nv):
            for j in range(nv):
                full[i, j] = 0.0
        for k in range(mass.shape[1]):
            i, j = mass_rows[k], mass_cols[k]
            full[i, j] = mass[n, k]
            full[j, i] = mass[n, k]

        # tires, rolling resistance, bushings
        chassis_x, chassis_z = p[P_CHASSIS_X0] + x, p[P_CHASSIS_Z0] + z_cg
        for side in range(2):
            base = P_AXLE + AXLE_STRIDE * side
            column = R_AXLE + R_AXLE_STRIDE * side
            hub_x, hub_z = s[a[I_POS_F + side]], s[a[I_POS_F + side] + 2]
            hub_vx, hub_vz = s[a[I_VEL_F + side]], s[a[I_VEL_F + side] + 2]
            last_vx, last_vz = st[S_HUB_VX_F + 2 * side], st[S_HUB_VZ_F + 2 * side]
            st[S_HUB_VX_F + 2 * side], st[S_HUB_VZ_F + 2 * side] = hub_vx, hub_vz
            z_road = z_f if side == 0 else z_r
            free = p[P_REST] + p[base + A_PRELOAD] / p[base + A_KT]  # the free tire's radius
            distance, c, sn = _road_contact(
                road, p[P_ROAD_X0], p[P_ROAD_INVERSE_DX], int(p[P_ROAD_LAST]), hub_x, hub_z, free
            )
            centred_vx, centred_vz = 1.5 * hub_vx - 0.5 * last_vx, 1.5 * hub_vz - 0.5 * last_vz
            distance_rate = c * centred_vz - sn * centred_vx
            spring = p[base + A_PRELOAD] + p[base + A_KT] * (p[P_REST] - distance)
            if spring <= 0.0:
                spring = 0.0
                normal = 0.0
            else:
                normal = spring - p[base + A_BT] * distance_rate
                if normal < 0.0:
                    normal = 0.0
            radius = p[base + A_RADIUS]
            spin_dof = a[I_SPIN_F + side]
            spin = qvel[n, spin_dof]
            wheel_rate = spin - thetadot
            ground_speed = hub_vx * c + hub_vz * sn
            traction, kappa, slope_of_force = _slip(
                normal, radius * wheel_rate - ground_speed, ground_speed, p[P_MU], p[P_SATURATION], p[P_SPEED_MIN]
            )
            rolling = _rolling_force(p[P_C1], p[P_C2], p[P_C3], p[P_C4], p[P_PRESSURE], normal)
            rolling_torque = -rolling * radius * max(-1.0, min(1.0, radius * wheel_rate / p[P_SPEED_MIN]))
            body = a[I_BODY_F + side]
            xfrc[n, body, 0] = -normal * sn + traction * c
            xfrc[n, body, 1] = 0.0
            xfrc[n, body, 2] = normal * c + traction * sn
            xfrc[n, body, 3] = 0.0
            xfrc[n, body, 4] = -radius * traction + rolling_torque
            xfrc[n, body, 5] = 0.0
            # the patch's velocity along t per unit qvel: (t_x, t_z)·J_hub − r·J_ωy (pitch turns about −y)
            susp = a[I_SUSP_F + side]
            for k in range(nv):
                patch[side, k] = 0.0
            patch[side, a[I_DRIVE]] = c
            patch[side, a[I_HEAVE]] = sn
            patch[side, a[I_PITCH]] = -c * (hub_z - chassis_z) + sn * (hub_x - chassis_x) + radius
            patch[side, susp] = c * sin_theta - sn * cos_theta
            patch[side, spin_dof] = -radius
            st[S_FORCE_F + 4 * side] = traction
            st[S_SLOPE_F + 4 * side] = slope_of_force
            st[S_CAP_F + 4 * side] = p[P_MU] * normal
            deflection = qpos[n, susp]
            excess = _excess(deflection, p[base + A_TRAVEL])
            bushing = -p[base + A_BUSHING] * excess
            qfrc[n, susp] += bushing
            row[column + RA_HUB_X] = hub_x
            row[column + RA_HUB_Z] = hub_z
            row[column + RA_HUB_VX] = hub_vx
            row[column + RA_HUB_VZ] = hub_vz
            row[column + RA_Z_ROAD] = z_road
            row[column + RA_COS] = c
            row[column + RA_SIN] = sn
            row[column + RA_DISTANCE] = distance
            row[column + RA_NORMAL] = normal
            row[column + RA_SPRING] = spring
            row[column + RA_TRACTION] = traction
            row[column + RA_SLIP] = kappa
            row[column + RA_ROLLING] = rolling_torque
            row[column + RA_SPIN] = spin
            row[column + RA_SLIP_STIFFNESS] = slope_of_force
            row[column + RA_DEFL] = deflection
            row[column + RA_DEFL_VEL] = qvel[n, susp]
            row[column + RA_DAMPER] = ctrl[n, a[I_DAMPER_F + side]]
            row[column + RA_ACT] = 0.0
            row[column + RA_BUSHING] = bushing
            row[column + RA_EXCESS] = excess

        # the driveline: cruise control (or a held throttle) through the gearbox to the rear wheels
        if not math.isnan(p[P_ENGINE_OFF_AT]) and step * dt >= p[P_ENGINE_OFF_AT]:
            demand = 0.0
        elif not math.isnan(p[P_ENGINE_TORQUE]):
            demand = p[P_ENGINE_TORQUE]
        else:
            error = p[P_SET_SPEED] - speed
            error_rate = -(speed - st[S_PREVIOUS_SPEED]) / dt
            demand = max(p[P_KP] * error + p[P_KD] * error_rate, 0.0)
        if math.isnan(st[S_SHIFT_DEMAND]):
            st[S_SHIFT_DEMAND] = demand
        speeds, torques, ratios = maps[n, 0], maps[n, 1], maps[n, 2]
        rear_spin = qvel[n, a[I_SPIN_R]]
        gear = int(st[S_GEAR])
        if step - st[S_LAST_SHIFT] >= p[P_SHIFT_STEPS]:
            shifted = _shift(
                ratios, int(p[P_NGEAR]), p[P_FINAL_DRIVE], p[P_UPSHIFT], p[P_DOWNSHIFT], p[P_LIGHT_SHARE], speeds,
                torques, int(p[P_NMAP]), gear, rear_spin, st[S_SHIFT_DEMAND],
            )  # fmt: skip
            if shifted != gear:
                gear = shifted
                st[S_GEAR] = gear
                st[S_LAST_SHIFT] = step
        ratio = ratios[gear] * p[P_FINAL_DRIVE]
        engine_rpm = rear_spin * ratio * RPM
        engine_torque = min(demand, _map_torque(speeds, torques, int(p[P_NMAP]), engine_rpm))
        st[S_SHIFT_DEMAND] += (demand - st[S_SHIFT_DEMAND]) * p[P_DEMAND_FILTER]
        st[S_PREVIOUS_SPEED] = speed
        wheel_torque = engine_torque * ratio
        ctrl[n, a[I_DRIVE_TORQUE]] = wheel_torque

        row[R_X], row[R_Z], row[R_THETA] = x, z_cg, theta
        row[R_XDOT], row[R_ZDOT], row[R_THETADOT] = xdot, zdot, thetadot
        row[R_XDDOT], row[R_ZDDOT], row[R_THETADDOT] = 0.0, 0.0, 0.0
        row[R_SPEED], row[R_ENGINE_TORQUE], row[R_ENGINE_SPEED] = speed, engine_torque, engine_rpm
        row[R_GEAR], row[R_DRIVE_TORQUE], row[R_DRAG] = gear + 1.0, wheel_torque, drag
        row[R_POTENTIAL], row[R_KINETIC] = energy[n, 0], energy[n, 1]

        # the implicit slip: M⁻¹·gᵀ (Cholesky of M), W = g·M⁻¹·gᵀ and g·qvel at the step's start
        _cholesky(full)
        for side in range(2):
            _solve(full, patch[side], response[n, side])
        w_ff = w_fr = w_rr = 0.0
        for k in range(nv):
            w_ff += patch[0, k] * response[n, 0, k]
            w_fr += patch[0, k] * response[n, 1, k]
            w_rr += patch[1, k] * response[n, 1, k]
        st[S_W_FF], st[S_W_FR], st[S_W_RR] = w_ff, w_fr, w_rr
        for side in range(2):
            velocity = 0.0
            for k in range(nv):
                velocity += patch[side, k] * qvel[n, k]
            st[S_PATCH_V_F + 4 * side] = velocity


@njit(cache=True)
def finish(
    dt: float,
    qpos: np.ndarray,
    qvel: np.ndarray,
    qacc: np.ndarray,
    actuator_force: np.ndarray,
    patches: np.ndarray,
    response: np.ndarray,
    state: np.ndarray,
    addresses: np.ndarray,
    rows: np.ndarray,
) -> None:
    """Finish the step (after ``mj_step2``): the slip taken implicitly, then the row's accelerations and the
    actuator forces MuJoCo applied (after its force limits; "Slip, implicitly" in :mod:`mjsusp.model.driving`).

    MuJoCo stepped with each wheel's slip force F0 of the step's start; the force at the step's end, linearised,
    is F0 + k·Δv_slip. The extra force δF solves (I + K·W·dt)·δF = K·(v_slip,reached − v_slip,start), held
    within ±μ·N; the step's acceleration, velocity and position take its share M⁻¹·gᵀ·δF (q += dt·v).
    """
    a = addresses
    nv = qvel.shape[1]
    change = np.zeros(nv)
    for n in range(qvel.shape[0]):
        st, row = state[n], rows[n]
        for k in range(nv):
            change[k] = 0.0
        slope_f, slope_r = st[S_SLOPE_F], st[S_SLOPE_R]
        if not (slope_f == 0.0 and slope_r == 0.0):
            end_f = 0.0
            end_r = 0.0
            for k in range(nv):
                end_f += patches[n, 0, k] * qvel[n, k]
                end_r += patches[n, 1, k] * qvel[n, k]
            reached_f, reached_r = st[S_PATCH_V_F] - end_f, st[S_PATCH_V_R] - end_r
            w_ff, w_fr, w_rr = st[S_W_FF], st[S_W_FR], st[S_W_RR]
            a_ff, a_fr = 1.0 + slope_f * w_ff * dt, slope_f * w_fr * dt
            a_rf, a_rr = slope_r * w_fr * dt, 1.0 + slope_r * w_rr * dt
            b_f, b_r = slope_f * reached_f, slope_r * reached_r
            det = a_ff * a_rr - a_fr * a_rf
            force_f, cap_f = st[S_FORCE_F], st[S_CAP_F]
            force_r, cap_r = st[S_FORCE_R], st[S_CAP_R]
            extra_f = min(max(force_f + (b_f * a_rr - a_fr * b_r) / det, -cap_f), cap_f) - force_f
            extra_r = min(max(force_r + (a_ff * b_r - a_rf * b_f) / det, -cap_r), cap_r) - force_r
            for k in range(nv):
                change[k] = extra_f * response[n, 0, k] + extra_r * response[n, 1, k]
                scaled = change[k] * dt
                qvel[n, k] += scaled
                qpos[n, k] += scaled * dt
            row[R_AXLE + RA_TRACTION] = force_f + extra_f
            row[R_AXLE + R_AXLE_STRIDE + RA_TRACTION] = force_r + extra_r
        row[R_XDDOT] = qacc[n, a[I_DRIVE]] + change[a[I_DRIVE]]
        row[R_ZDDOT] = qacc[n, a[I_HEAVE]] + change[a[I_HEAVE]]
        row[R_THETADDOT] = qacc[n, a[I_PITCH]] + change[a[I_PITCH]]
        row[R_AXLE + RA_ACT] = actuator_force[n, a[I_ACTUATOR_F]]
        row[R_AXLE + R_AXLE_STRIDE + RA_ACT] = actuator_force[n, a[I_ACTUATOR_R]]


@njit(cache=True)
def _cholesky(m: np.ndarray) -> None:
    """In place: the lower triangle becomes L of M = L·Lᵀ (M symmetric positive definite)."""
    size = m.shape[0]
    for j in range(size):
        total = m[j, j]
        for k in range(j):
            total -= m[j, k] * m[j, k]
        m[j, j] = math.sqrt(total)
        for i in range(j + 1, size):
            total = m[i, j]
            for k in range(j):
                total -= m[i, k] * m[j, k]
            m[i, j] = total / m[j, j]


@njit(cache=True)
def _solve(factor: np.ndarray, b: np.ndarray, out: np.ndarray) -> None:
    """out = M⁻¹·b with M's Cholesky factor from :func:`_cholesky`."""
    size = factor.shape[0]
    for i in range(size):
        total = b[i]
        for k in range(i):
            total -= factor[i, k] * out[k]
        out[i] = total / factor[i, i]
    for i in range(size - 1, -1, -1):
        total = out[i]
        for k in range(i + 1, size):
            total -= factor[k, i] * out[k]
        out[i] = total / factor[i, i]


@njit(cache=True)
def truck_constants(constants: tuple, n: int) -> tuple:
    """:func:`forces`' constants (``mass_rows`` … ``response``) of truck ``n`` alone: its rows of the per-truck
    arrays, the shared ones (``mass_rows``, ``mass_cols``, ``addresses``) as they are."""
    c = constants
    return (
        c[0], c[1], c[2][n : n + 1], one_truck(c[3], n), c[4][n : n + 1], c[5][n : n + 1], c[6][n : n + 1], c[7],
        c[8][n : n + 1], c[9][n : n + 1], c[10][n : n + 1],
    )  # fmt: skip
