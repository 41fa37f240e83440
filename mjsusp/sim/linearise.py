"""The complex model (``mode="nonlinear"``) linearised about steady cruise: one physics step by central differences.

One physics step of the complex model is the compiled step the rollout takes (:mod:`mjsusp.sim.kernel`, on a
one-truck :class:`mjsusp.sim.fleet.Fleet`): MuJoCo's ``mj_step1``, the package's forces
(:func:`~mjsusp.sim.kernel.forces`: tires in the road frame, slip, rolling resistance, drag, cruise control,
bushings, the design's law through its family's compiled step), ``mj_step2``, and the implicit slip step
(:func:`~mjsusp.sim.kernel.finish`). :func:`linearise` differences that whole step, so the package's forces are
inside what is differenced (``mujoco.mjd_transitionFD`` would see ``mj_step`` alone).

The state of the step
---------------------
* the positions of the heave, pitch and both suspension joints;
* the velocities of every joint: drive (forward speed), heave, pitch, suspensions, wheel spins;
* the same velocities one step earlier. The step reads them: the law and the dampers take the velocity at the
  step's middle, 1.5·v_k − 0.5·v_{k−1} (:mod:`mjsusp.laws.controller`), the tire damper the hubs' (``driving``), and
  the cruise controller's derivative term (v_k − v_{k−1})/dt. Holding them frozen while v_k is differenced would
  turn that derivative into a gain of k_d/dt; so they are states of the discrete step instead.

Left out: the drive position x and the wheels' spin angles. On a flat road nothing depends on them (x only
says where the road is read). The gear, the shift logic's low-passed demand and its timer are frozen (each step
starts from the fleet's driveline state at the start, its timer set so that no shift falls in the step). The law's
own state is zero at every step: the step applies the law's proportional part, and
:meth:`Linearisation.closed_loop` appends a levelled law's integrators (with ξ = 0 on a flat road its integral and
climb terms add exactly 0).

The previous step's sensor readings are taken at this step's positions and the previous velocities. Only their
velocity readings are used, and at the operating point (pitch rate, heave and suspension rates zero) the
velocity sensors do not depend on the positions to first order, so this is the linearised step exactly.

The discrete transition s_{k+1} = A·s_k + B·u_k (u the active forces added to the law's, N) has eigenvalues λ;
its continuous ones are log(λ)/dt. The memory states give λ near 0 (|λ| ≤ 0.031 measured):
:func:`continuous_eigenvalues` leaves them out.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import mujoco
import numpy as np

from mjsusp.core import defaults
from mjsusp.core.errors import InputError
from mjsusp.laws.controller import VELOCITY_SENSORS, feedback_law, state_selection
from mjsusp.laws.designs import ControllerDesign, load_design
from mjsusp.model.driving import COLUMNS, INDEX, DriveCommand
from mjsusp.model.mjcf import TruckModel
from mjsusp.model.road import flat_road
from mjsusp.model.vehicle import LoadedTruck
from mjsusp.sim import kernel as k
from mjsusp.sim.fleet import Fleet

POSITION_STATES = ("z_cg", "theta", "susp_defl_f", "susp_defl_r")
VELOCITY_STATES = ("xdot", "zdot_cg", "thetadot", "susp_vel_f", "susp_vel_r", "spin_f", "spin_r")
STATES = POSITION_STATES + VELOCITY_STATES + tuple(f"previous_{name}" for name in VELOCITY_STATES)
#: Central-difference steps: states (m, rad, m/s, rad/s) and active forces (N).
STATE_STEP = 1e-6
FORCE_STEP = 1.0
#: Discrete eigenvalues of modulus below this belong to the velocities' one-step memory (measured: at most 0.031,
#: passive, 0 and 18 t, 1 ms; the fastest physical mode, the rear wheel's spin at 18 t, is at 0.77). At 1 ms this
#: leaves out continuous eigenvalues faster than −2300 1/s.
MEMORY_RADIUS = 0.1
FLAT_ROAD_LENGTH = 60.0  # m: nothing reads x on a flat road; the road's end heights hold beyond it


def _joints(tm: TruckModel) -> tuple[list[int], list[int]]:
    positions = [tm.heave.qpos, tm.pitch.qpos, tm.suspension_front.qpos, tm.suspension_rear.qpos]
    velocities = [
        tm.drive.qvel,
        tm.heave.qvel,
        tm.pitch.qvel,
        tm.suspension_front.qvel,
        tm.suspension_rear.qvel,
        tm.spin_front.qvel,
        tm.spin_rear.qvel,
    ]
    return positions, velocities


@dataclass(eq=False)
class DrivingStep:
    """One physics step of the complex model as a function of the state of :data:`STATES`.

    Build it with :func:`driving_step`; :meth:`__call__` steps a state (and optional extra active forces). The step
    is the compiled kernel's on ``fleet`` (one truck, started on ``data``); ``driveline`` is the fleet's state of the
    truck (``kernel.S_*``) at the start, from which every step starts.
    """

    truck_model: TruckModel
    design: ControllerDesign
    fleet: Fleet
    data: mujoco.MjData
    speed: float
    dt: float
    positions: list[int] = field(default_factory=list)
    velocities: list[int] = field(default_factory=list)
    x_start: float = 0.0
    start_state: np.ndarray = field(default_factory=lambda: np.zeros(len(STATES)))
    driveline: np.ndarray = field(default_factory=lambda: np.zeros(k.NS))
    rows: np.ndarray = field(default_factory=lambda: np.zeros((1, len(COLUMNS))))  # the step's record

    @property
    def n(self) -> int:
        return len(STATES)

    def _set(self, state: np.ndarray) -> None:
        model, data, tm = self.truck_model.model, self.data, self.truck_model
        npos, nvel = len(self.positions), len(self.velocities)
        q, v, v_previous = state[:npos], state[npos : npos + nvel], state[npos + nvel :]
        data.qpos[:] = 0.0
        data.qpos[tm.drive.qpos] = self.x_start
        data.qpos[self.positions] = q
        data.qvel[:] = 0.0
        # the previous step's readings: this step's positions, the previous velocities
        data.qvel[self.velocities] = v_previous
        mujoco.mj_forward(model, data)
        fleet, sensors, a = self.fleet, data.sensordata, self.fleet.addresses
        fleet.previous_sensors[0] = sensors
        st = fleet.state[0]
        st[:] = self.driveline  # the gear (and the shift logic) as at the start
        st[k.S_LAST_SHIFT] = 0.0  # no shift at step 0: the gear stays as it is
        st[k.S_HUB_VX_F], st[k.S_HUB_VZ_F] = sensors[a[k.I_VEL_F]], sensors[a[k.I_VEL_F] + 2]
        st[k.S_HUB_VX_R], st[k.S_HUB_VZ_R] = sensors[a[k.I_VEL_R]], sensors[a[k.I_VEL_R] + 2]
        theta = float(q[1])
        st[k.S_PREVIOUS_SPEED] = float(v_previous[0] * math.cos(theta) + v_previous[1] * math.sin(theta))
        fleet.law_batch.state[0] = 0.0  # the law's proportional part (the module's docstring)
        data.qvel[self.velocities] = v
        data.qacc_warmstart[:] = 0.0
        data.time = 0.0

    def __call__(self, state: np.ndarray, force: np.ndarray | None = None) -> np.ndarray:
        """The state one physics step after ``state``, the active forces ``force`` (N, front and rear) added."""
        return self.advance(state, force)[0]

    def advance(self, state: np.ndarray, force: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """The state one physics step after ``state`` and the step's record row
        (:data:`mjsusp.model.driving.COLUMNS`)."""
        state = np.asarray(state, dtype=float)
        self._set(state)
        model, data, fleet, tm, rows = self.truck_model.model, self.data, self.fleet, self.truck_model, self.rows
        mujoco.mj_step1(model, data)
        fleet.forces(0, data.qpos[None], data.qvel[None], data.sensordata[None], data.energy[None], data.M[None],
                     data.ctrl[None], data.qfrc_applied[None], data.xfrc_applied[None], rows, slice(0, 1))  # fmt: skip
        if force is not None:
            data.ctrl[tm.actuator_front] += force[0]
            data.ctrl[tm.actuator_rear] += force[1]
        mujoco.mj_step2(model, data)
        k.finish(self.dt, data.qpos[None], data.qvel[None], data.qacc[None], data.actuator_force[None], fleet.patches,
                 fleet.response, fleet.state, fleet.addresses, rows)  # fmt: skip
        npos = len(self.positions)
        memory = state[npos : npos + len(self.velocities)]
        return np.concatenate([data.qpos[self.positions], data.qvel[self.velocities], memory]), rows[0].copy()

    def sensors(self, state: np.ndarray) -> np.ndarray:
        """The sensor readings at ``state``'s positions and velocities (its memory aside)."""
        npos, nvel = len(self.positions), len(self.velocities)
        data = self.data
        data.qpos[:] = 0.0
        data.qpos[self.truck_model.drive.qpos] = self.x_start
        data.qpos[self.positions] = state[:npos]
        data.qvel[:] = 0.0
        data.qvel[self.velocities] = state[npos : npos + nvel]
        mujoco.mj_forward(self.truck_model.model, data)
        return data.sensordata.copy()


def driving_step(
    truck: LoadedTruck,
    design: str | ControllerDesign = "passive",
    speed: float = defaults.SPEED,
    dt: float = defaults.DT,
) -> DrivingStep:
    """The complex model of ``truck`` under ``design``'s law on a flat road, cruising at set speed ``speed``."""
    if not (math.isfinite(speed) and speed > 0):
        raise InputError(f"speed must be a positive number of m/s, got {speed!r}")
    if not (math.isfinite(dt) and 0 < dt <= 0.01):
        raise InputError(f"dt must lie in (0, 0.01] s, got {dt!r}")
    design = design if isinstance(design, ControllerDesign) else load_design(design)
    if design.skyhook is not None:  # its dampers switch: no linear part to difference
        raise InputError(f"{design.name} is semi-active (its dampers switch with the motion): no linearisation of it")
    tm = TruckModel.build(
        truck,
        flat_road(FLAT_ROAD_LENGTH),
        force_limit=design.force_limit,
        timestep=dt,
        damping="control",
        hub_drop=truck.vehicle.body.cg_above_hubs,
        tire_forces="applied",
    )
    no_road = (np.zeros(1), np.zeros(1))
    law = feedback_law(tm, design, no_road, no_road, apply_limits=True)
    fleet = Fleet([tm], [law], [DriveCommand(speed)], dt)
    data = mujoco.MjData(tm.model)
    fleet.start(0, data)
    positions, velocities = _joints(tm)
    start = np.concatenate([data.qpos[positions], data.qvel[velocities], data.qvel[velocities]])
    x_start = float(data.qpos[tm.drive.qpos])
    rows = np.zeros((1, fleet.row_width))
    return DrivingStep(
        tm, design, fleet, data, speed, dt, positions, velocities, x_start, start, fleet.state[0].copy(), rows
    )


def steady_cruise(
    step: DrivingStep, level: bool = False, iterations: int = 10, tolerance: float = 1e-10
) -> tuple[np.ndarray, np.ndarray]:
    """Steady cruise: the fixed point of the step (the memory equal to the velocities), by Newton's method.

    Returns the state and the constant extra active forces (N, front and rear) that hold it: zero, or with
    ``level`` the forces that hold both suspension deflections at 0 (what integral action on the deflections
    settles to). Starts from static equilibrium at the set speed with the wheels rolling.
    """
    npos, nvel = len(step.positions), len(step.velocities)
    free = [0, 1] if level else [0, 1, 2, 3]  # the positions Newton moves; with level the forces take 2 and 3
    y = np.concatenate([step.start_state[free], step.start_state[npos : npos + nvel], np.zeros(2 if level else 0)])
    scale = np.concatenate([np.full(len(free) + nvel, STATE_STEP), np.full(2 if level else 0, FORCE_STEP)])

    def unpack(y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        q = np.zeros(npos)
        q[free] = y[: len(free)]
        v = y[len(free) : len(free) + nvel]
        force = y[len(free) + nvel :] if level else np.zeros(2)
        return np.concatenate([q, v, v]), force

    def residual(y: np.ndarray) -> np.ndarray:
        state, force = unpack(y)
        return step(state, force)[: npos + nvel] - state[: npos + nvel]

    r = residual(y)
    for _ in range(iterations):
        if np.max(np.abs(r)) < tolerance:
            break
        jacobian = np.empty((r.size, y.size))
        for i in range(y.size):
            e = np.zeros(y.size)
            e[i] = scale[i]
            jacobian[:, i] = (residual(y + e) - residual(y - e)) / (2 * scale[i])
        y = y - np.linalg.lstsq(jacobian, r, rcond=None)[0]
        r = residual(y)
    if np.max(np.abs(r)) > 1e3 * tolerance:
        raise InputError(
            f"{step.design.name} has no steady cruise at {step.speed:g} m/s with "
            f"{step.truck_model.truck.cargo_mass:g} kg (the step's residual stays at {np.max(np.abs(r)):.3g})"
        )
    return unpack(y)


@dataclass(frozen=True, eq=False)
class Linearisation:
    """The complex model's physics step linearised about steady cruise: s_{k+1} − s0 = A·(s_k − s0) + B·u_k.

    Attributes
    ----------
    A : numpy.ndarray
        (n × n) discrete transition over :data:`STATES`.
    B : numpy.ndarray
        (n × 2) the response to extra active forces at the front and rear (N), added to the law's.
    C : numpy.ndarray
        (8 × n) the half-car state of eq 6-23 as the law reads it (velocities at the step's middle).
    operating_point : numpy.ndarray
        s0, the state of steady cruise.
    operating_force : numpy.ndarray
        u0, the constant extra active forces (N, front and rear) that hold it (zero unless levelled).
    dt : float
        The physics step, s.
    truck : LoadedTruck
    design : str
        The design whose law is in the loop.
    traction : tuple of float
        The steady longitudinal tire forces, front and rear (N, forward positive).
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    operating_point: np.ndarray
    operating_force: np.ndarray
    dt: float
    truck: LoadedTruck
    design: str
    traction: tuple[float, float]

    def closed_loop(self, gain: np.ndarray, integral_gain: np.ndarray | None = None) -> np.ndarray:
        """The discrete transition with u = −gain·x (x the half-car state as the law reads it) added to the law.

        With ``integral_gain`` (2 × 2) the loop also integrates both suspension deflections, ξ_{k+1} = ξ_k +
        dt·(x1, x5)_k, u = −gain·x − integral_gain·ξ; ξ are two more states at the end.
        """
        gain = np.asarray(gain, dtype=float)
        closed = self.A - self.B @ gain @ self.C
        if integral_gain is None:
            return closed
        deflections = self.C[[0, 4]]
        top = np.hstack([closed, -self.B @ np.asarray(integral_gain, dtype=float)])
        bottom = np.hstack([self.dt * deflections, np.eye(2)])
        return np.vstack([top, bottom])

    def eigenvalues(self, gain: np.ndarray | None = None, integral_gain: np.ndarray | None = None) -> np.ndarray:
        """Continuous eigenvalues log(λ)/dt of the loop (open with ``gain`` None), the memory's left out, 1/s."""
        matrix = self.A if gain is None else self.closed_loop(gain, integral_gain)
        return continuous_eigenvalues(np.linalg.eigvals(matrix), self.dt)


def continuous_eigenvalues(discrete: np.ndarray, dt: float) -> np.ndarray:
    """log(λ)/dt of the discrete eigenvalues λ, without those of the velocities' one-step memory (|λ| small)."""
    discrete = np.asarray(discrete)
    kept = discrete[np.abs(discrete) > MEMORY_RADIUS]
    return np.log(kept.astype(complex)) / dt


def linearise(
    truck: LoadedTruck,
    design: str | ControllerDesign = "passive",
    speed: float = defaults.SPEED,
    dt: float = defaults.DT,
    level: bool = False,
) -> Linearisation:
    """The complex model of ``truck`` with ``design``'s law, at steady cruise on a flat road, linearised.

    The law is the one the rollout runs (:func:`mjsusp.laws.controller.feedback_law`: a design's state feedback, the
    dampers); close other gains, and integral action, on the result with :meth:`Linearisation.closed_loop`.

    Central differences of one physics step (:class:`DrivingStep`) about steady cruise (:func:`steady_cruise`;
    with ``level`` about the truck whose deflections constant extra active forces hold at 0): 2·(18 + 2) steps.
    """
    step = driving_step(truck, design, speed, dt)
    s0, u0 = steady_cruise(step, level)
    n = s0.size
    A = np.empty((n, n))
    for i in range(n):
        e = np.zeros(n)
        e[i] = STATE_STEP
        A[:, i] = (step(s0 + e, u0) - step(s0 - e, u0)) / (2 * STATE_STEP)
    B = np.empty((n, 2))
    for i in range(2):
        u = np.zeros(2)
        u[i] = FORCE_STEP
        B[:, i] = (step(s0, u0 + u) - step(s0, u0 - u)) / (2 * FORCE_STEP)
    C = _half_car_state_map(step, s0)
    row = step.advance(s0, u0)[1]
    traction = (float(row[INDEX["traction_f"]]), float(row[INDEX["traction_r"]]))
    return Linearisation(A, B, C, s0, u0, dt, truck, step.design.name, traction)


def _half_car_state_map(step: DrivingStep, s0: np.ndarray) -> np.ndarray:
    """C (8 × n): the half-car state the law reads, S·(sensors with velocities at the step's middle)."""
    tm = step.truck_model
    selection = state_selection(tm)
    velocity = np.zeros(tm.model.nsensordata)
    for name, component in VELOCITY_SENSORS:
        velocity[tm.sensors[name].start + component] = 1.0
    npos, nvel = len(step.positions), len(step.velocities)
    n = s0.size
    jacobian = np.empty((tm.model.nsensordata, npos + nvel))
    for i in range(npos + nvel):
        e = np.zeros(n)
        e[i] = STATE_STEP
        jacobian[:, i] = (step.sensors(s0 + e) - step.sensors(s0 - e)) / (2 * STATE_STEP)
    positions, velocities = jacobian[:, :npos], jacobian[:, npos:]
    mask = velocity[:, None]
    current = np.hstack([positions, velocities + 0.5 * mask * velocities])
    previous = -0.5 * mask * velocities
    return selection @ np.hstack([current, previous])


# --------------------------------------------------------------------------------------- modes, side by side

#: The half car's oscillatory modes, named by the body or wheel whose kinetic energy dominates the mode.
MODE_NAMES = ("heave", "pitch", "front_hop", "rear_hop")


@dataclass(frozen=True)
class Mode:
    """One oscillatory mode: its continuous eigenvalue, frequency (Hz) and damping ratio."""

    name: str
    eigenvalue: complex

    @property
    def frequency(self) -> float:
        """Undamped natural frequency |s|/2π, Hz."""
        return abs(self.eigenvalue) / (2.0 * math.pi)

    @property
    def damping(self) -> float:
        """Damping ratio −Re s/|s|."""
        return -self.eigenvalue.real / abs(self.eigenvalue)


def half_car_modes(matrix: np.ndarray, truck: LoadedTruck) -> dict[str, Mode]:
    """The heave, pitch and wheel-hop modes of a continuous half-car matrix (8 states of eq 6-23, then any more).

    Each oscillatory eigenvalue (Im > 0) is named by the largest kinetic-energy share of its eigenvector: heave
    Ms·|ż_cg|², pitch J·|θ̇|², the wheels Mu·|ż_u|²; each name keeps the eigenvalue it names most strongly.
    A name whose mode is overdamped (no eigenvalue of that share) is left out.
    """
    values, vectors = np.linalg.eig(np.asarray(matrix, dtype=float))
    inertia = np.array([truck.sprung_mass, truck.pitch_inertia, truck.front.unsprung_mass, truck.rear.unsprung_mass])
    rows = [5, 1, 3, 7]
    best: dict[str, tuple[float, complex]] = {}
    for value, vector in zip(values, vectors.T):
        if value.imag <= 1e-9:
            continue
        energy = inertia * np.abs(vector[rows]) ** 2
        shares = energy / energy.sum()
        index = int(np.argmax(shares))
        name = MODE_NAMES[index]
        if name not in best or shares[index] > best[name][0]:
            best[name] = (float(shares[index]), complex(value))
    return {name: Mode(name, best[name][1]) for name in MODE_NAMES if name in best}


def matched_modes(plant: dict[str, Mode], eigenvalues: np.ndarray) -> dict[str, Mode]:
    """For each of the plant's modes, the nearest of ``eigenvalues`` (the complex model's, Im ≥ 0)."""
    candidates = np.asarray(eigenvalues)
    candidates = candidates[candidates.imag > 1e-9]
    out = {}
    for name, mode in plant.items():
        nearest = candidates[np.argmin(np.abs(candidates - mode.eigenvalue))]
        out[name] = Mode(name, complex(nearest))
    return out
