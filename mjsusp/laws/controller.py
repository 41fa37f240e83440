"""The controller layer: state feedback u = −G·x on the MuJoCo truck, with the design's limits.

The half-car state x of eq 6-23 is read from the MuJoCo model's sensors at every physics step (after
``mj_step1``, so it is the state at the step's start): suspension deflections about static equilibrium from the
suspension joints, tire deflections as hub height minus the road height under the wheel, velocities from the
joint and frame-velocity sensors. x is an affine function of the sensors and of the road under the wheels, so
every actuator's ctrl is two matrix products and one precomputed offset per step:

    ctrl_k = K·sensordata_k + K_previous·sensordata_{k−1} + offset[k]

Velocities at the middle of the step
------------------------------------
MuJoCo's semi-implicit Euler step updates velocities first and positions with the new velocities, so the
positions of a step's start are those of its instant t_k while its velocities lag by half a step:
v(t_k) ≈ v_k + (v_k − v_{k−1})/2. Every velocity-dependent force the rollout applies itself takes that
centred velocity: the state feedback, the suspension dampers (the ``damper_*`` motors; the joints' own damping
is zero in a rollout's model, ``mjcf.build_spec(damping="control")``) and the tire dampers (in the tire
actuators' ctrl). The tire springs take the road height at t_k, like the positions. Against the linear model
(ride_quality_half, 9 t, ISO C road, 20 s, 1 ms) this brings the heave-acceleration NRMSE from 10.7 % (MuJoCo's
own implicit damping, step-start velocities, road at mid-step) to 0.24 %; see ``mjsusp validate`` and
docs/design.md, section 8.

Rows of the law: suspension motors −G·S (S selects x from the sensors) with offsets +G·[road heights in x3 and
x7]; dampers −b·v; tires −bt·ż_u with offsets kt·z_road + bt·ż_road + the static load.

Limits (``limited`` and ``nonlinear`` mode, when the design turns them on): the force limit is MuJoCo's
``forcerange`` on the suspension motors; the power limit |F·v| ≤ P (v the suspension velocity at the step's start)
is enforced by clipping |F| to P/|v|, in both directions of power flow: an actuator can neither deliver nor absorb
more than its share of the engine's power (Table 7.1).

Semi-active dampers
-------------------
A skyhook design (:mod:`mjsusp.laws.skyhook`) has no gains: its law's suspension-motor rows are 0, and its damper
rows
hold the damper at its floor, −b_min·v. Every loop then sets the dampers' ctrl itself, step by step, to −c_k·v̂_k
with c_k from the rule on the same centred velocities (``FeedbackLaw.semi_active``); :func:`check_timestep` checks
the step at both ends of the damper's range.

Integral action and scheduling
------------------------------
A design with integral action (LQI, :func:`mjsusp.design.lqr.lqi_gain`) adds −G_i·ξ to the suspension motors' ctrl, ξ
the
integrated front and rear deflections; the law carries G_i (``integral_gain``) and the complex model's loop
integrates ξ (:mod:`mjsusp.sim.kernel`, which says how). A scheduled design's G and G_i are its schedule's at
``known_cargo``, the cargo the truck senses at rest (:func:`mjsusp.sim.prepare.sensed_cargo`).
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, replace
from typing import Any

import mujoco
import numpy as np

from mjsusp.core.errors import InputError, shown
from mjsusp.design.linear import half_car
from mjsusp.design.preview import PreviewRegister, preview_summary
from mjsusp.laws.design_file import ControllerDesign
from mjsusp.laws.family import VELOCITY_EPSILON, power_limited_force  # noqa: F401 (importable from here)
from mjsusp.laws.skyhook import SemiActiveLaw
from mjsusp.model.mjcf import TruckModel, hub_rest_height

#: Sensors that give the half-car state, in the order of eq 6-23, with the component each reads.
STATE_SENSORS: tuple[tuple[str, int], ...] = (
    ("suspension_front_pos", 0),
    ("pitch_vel", 0),
    ("wheel_front_pos", 2),
    ("wheel_front_linvel", 2),
    ("suspension_rear_pos", 0),
    ("heave_vel", 0),
    ("wheel_rear_pos", 2),
    ("wheel_rear_linvel", 2),
)
TIRE_DEFLECTION_STATES = (2, 6)  # x3, x7: hub height (about rest) minus road height
#: s: a law with integral action takes its vertical velocities from the road's mean climb, its rate under the hubs
#: low-passed with this time constant (:mod:`mjsusp.sim.kernel`, "The road's climb"). Its corner, 0.32 Hz, lies
#: below the body's modes (1–2.5 Hz) and its span is three bumps' length at 20 m/s, so that w carries a grade and
#: not a bump. Measured with the levelled designs on the custom road at 0, 9 and 18 t (docs/design.md, 10.13):
#: against 1 s, the worst mean deflection over the ramp 13.3 mm instead of 16.3, and a lower RMS heave acceleration
#: in all 21 runs.
CLIMB_TIME_CONSTANT = 0.5


def state_selection(truck_model: TruckModel) -> np.ndarray:
    """S (8 × nsensordata): x = S·sensordata + road terms."""
    selection = np.zeros((8, truck_model.model.nsensordata))
    for row, (name, component) in enumerate(STATE_SENSORS):
        selection[row, truck_model.sensors[name].start + component] = 1.0
    return selection


def half_car_state(
    truck_model: TruckModel, sensordata: np.ndarray, z_road_front: np.ndarray, z_road_rear: np.ndarray
) -> np.ndarray:
    """The half-car state (…, 8) from sensor readings (…, nsensordata) and road heights under the wheels, m."""
    x = np.asarray(sensordata) @ state_selection(truck_model).T
    rest = hub_rest_height(truck_model.truck)
    x[..., 2] -= np.asarray(z_road_front) + rest
    x[..., 6] -= np.asarray(z_road_rear) + rest
    return x


#: Velocity sensors (the components the law reads), whose readings lag half a step.
VELOCITY_SENSORS: tuple[tuple[str, int], ...] = (
    ("pitch_vel", 0),
    ("heave_vel", 0),
    ("suspension_front_vel", 0),
    ("suspension_rear_vel", 0),
    ("wheel_front_linvel", 2),
    ("wheel_rear_linvel", 2),
)


@dataclass(frozen=True, eq=False)
class PreviewLaw:
    """A law's road preview as the loops apply it: u gains F·h, h the road's heights the sensor reports at
    ``offsets`` m ahead of the front axle (:class:`mjsusp.design.preview.PreviewRegister`), each with the sensor's
    error: a fixed Gaussian error of ``noise`` m RMS at every point of the road's grid (linear between them) from
    ``seed``, so that a point seen twice is seen the same (the register's memory of it)."""

    register: PreviewRegister
    noise: float
    seed: int

    @property
    def offsets(self) -> np.ndarray:
        return self.register.offsets

    @property
    def feedforward(self) -> np.ndarray:
        return self.register.feedforward

    def sensed_road(self, heights: np.ndarray) -> np.ndarray:
        """The road grid's ``heights`` as the sensor reports them, m."""
        if self.noise == 0.0:
            return np.asarray(heights, dtype=float).copy()
        rng = np.random.default_rng([self.seed, PREVIEW_NOISE_STREAM])
        return np.asarray(heights, dtype=float) + self.noise * rng.standard_normal(np.size(heights))


#: The noise's random stream beside the road's own (the run's seed picks both).
PREVIEW_NOISE_STREAM = 0x5E4507


@dataclass(frozen=True, eq=False)
class FeedbackLaw:
    """ctrl_k = K·sensordata_k + K_previous·sensordata_{k−1} + offset[k] for every actuator, and the power limit.

    The road's part, ``offset[k]``, is kept as the road under the wheels and the coefficients on it
    (:attr:`offset`, :meth:`offset_at`): a suspension actuator's is −G on the tire deflections' road terms,
    (z_rf + rest)·g_f + (z_rr + rest)·g_r; a tire actuator's kt·z_r + bt·ż_r + its static load; the others' 0.

    Attributes
    ----------
    K, K_previous : numpy.ndarray
        (nu, nsensordata).
    offset_road : numpy.ndarray
        (nstep + 1, 2): the road heights under the front and rear wheel at each step's start, m.
    offset_rate : numpy.ndarray
        (nstep + 1, 2): the road's mean velocity under them over each step, m/s.
    offset_kind : numpy.ndarray
        (nu,) int: each actuator's road term, ``OFFSET_NONE``, ``OFFSET_SUSPENSION`` or ``OFFSET_TIRE``.
    offset_coefficients : numpy.ndarray
        (nu, 3): a suspension actuator's g_f, g_r (N/m) and the hubs' rest height (m); a tire actuator's kt (N/m),
        bt (N s/m) and static load (N), on the road under its wheel (``offset_side``).
    offset_side : numpy.ndarray
        (nu,) int: the wheel (0 front, 1 rear) of a tire actuator.
    gain : numpy.ndarray
        G (2 × 8) on the half-car state of the truck it is applied to.
    power_limits : numpy.ndarray or None
        (2,) front and rear |F·v| limits, W; None when off.
    velocity_columns : numpy.ndarray
        Columns of sensordata holding the front and rear suspension velocities.
    actuators : numpy.ndarray
        Actuator ids of the front and rear suspension motors.
    integral_gain : numpy.ndarray or None
        G_i (2 × 2) of −G_i·ξ on the suspension motors; None without integral action.
    known_cargo : float or None
        The cargo (kg) a scheduled design's gains were taken at, the one the truck sensed; None unless scheduled.
    semi_active : SemiActiveLaw or None
        A skyhook design's rule, which sets the dampers' ctrl every step (the damper rows of K hold b_min); None for
        the others.
    approach : str
        The design's approach, which names the law family that applies the law (:mod:`mjsusp.laws.registry`).
    parameters : object or None
        The design's own parameters (:attr:`mjsusp.laws.design_file.ControllerDesign.parameters`), for a family
        whose law has any.
    preview : PreviewLaw or None
        The road preview's points and feedforward, and the sensor's noise; None without preview.
    """

    K: np.ndarray
    K_previous: np.ndarray
    offset_road: np.ndarray
    offset_rate: np.ndarray
    offset_kind: np.ndarray
    offset_coefficients: np.ndarray
    offset_side: np.ndarray
    gain: np.ndarray
    power_limits: np.ndarray | None
    velocity_columns: np.ndarray
    actuators: np.ndarray
    integral_gain: np.ndarray | None = None
    known_cargo: float | None = None
    semi_active: SemiActiveLaw | None = None
    approach: str = "half"
    parameters: Any = None
    preview: PreviewLaw | None = None

    def offset_at(self, step: int) -> np.ndarray:
        """The road's part of every actuator's ctrl at step ``step``, (nu,), N."""
        return road_offsets(self, slice(step, step + 1))[0]

    @property
    def offset(self) -> np.ndarray:
        """The road's part of every actuator's ctrl at each step, (nstep + 1, nu), N."""
        return road_offsets(self, slice(None))


#: :attr:`FeedbackLaw.offset_kind`: no road term, a suspension actuator's, a tire actuator's
OFFSET_NONE, OFFSET_SUSPENSION, OFFSET_TIRE = 0, 1, 2


def road_offsets(law: FeedbackLaw, steps: slice) -> np.ndarray:
    """``law``'s road terms at ``steps``, (steps, nu), N: the operations of the compiled command
    (:func:`mjsusp.sim.constant_kernel.command`), in its order."""
    heights, rates = law.offset_road[steps], law.offset_rate[steps]
    offset = np.zeros((heights.shape[0], law.offset_kind.size))
    for i, kind in enumerate(law.offset_kind):
        a, b, c = law.offset_coefficients[i]
        if kind == OFFSET_SUSPENSION:
            offset[:, i] += (heights[:, 0] + c) * a
            offset[:, i] += (heights[:, 1] + c) * b
        elif kind == OFFSET_TIRE:
            side = law.offset_side[i]
            offset[:, i] = a * heights[:, side] + b * rates[:, side] + c
    return offset


def _column(truck_model: TruckModel, sensor: str, component: int = 0) -> int:
    return truck_model.sensors[sensor].start + component


def feedback_law(
    truck_model: TruckModel,
    design: ControllerDesign,
    road: tuple[np.ndarray, np.ndarray],
    road_rate: tuple[np.ndarray, np.ndarray],
    apply_limits: bool,
    known_cargo: float | None = None,
    seed: int | None = None,
) -> FeedbackLaw:
    """The control law of ``design`` on ``truck_model`` (built with ``damping="control"``) over the road inputs.

    Parameters
    ----------
    road : (front, rear) arrays, one entry a step
        Road heights under the wheels at each step's start, m.
    road_rate : (front, rear) arrays, one entry a step
        Mean road velocity under the wheels over each step, m/s.
    apply_limits : bool
        Whether the design's power limit applies (``limited`` and ``nonlinear`` mode).
    known_cargo : float, optional
        The cargo the truck knows it carries (kg), at which a scheduled design's gains are taken; by default the
        cargo it carries. Designs that are not scheduled ignore it.
    seed : int, optional
        The run's seed, which seeds a preview sensor's noise (None: 0).
    """
    model, truck = truck_model.model, truck_model.truck
    if design.scheduled:
        known_cargo = truck.cargo_mass if known_cargo is None else float(known_cargo)
        gain, integral = design.law_gains(truck, known_cargo)
    else:
        known_cargo = None
        gain, integral = design.feedback_gain(truck), design.integral_gain(truck.vehicle)
    integral_gain = integral if design.integral is not None else None
    suspension = np.array([truck_model.actuator_front, truck_model.actuator_rear])
    dampers = (truck_model.damper_front, truck_model.damper_rear)
    tires = (truck_model.tire_front, truck_model.tire_rear)
    law = np.zeros((model.nu, model.nsensordata))  # on the sensors with centred velocities
    law[suspension] = -gain @ state_selection(truck_model)
    kind, coefficients, side = np.zeros(model.nu, dtype=np.int64), np.zeros((model.nu, 3)), np.zeros(model.nu, np.int64)
    # −G·x with x3 = s3 − (z_rf + rest), x7 = s7 − (z_rr + rest)
    kind[suspension] = OFFSET_SUSPENSION
    coefficients[suspension, 0], coefficients[suspension, 1] = (gain[:, state] for state in TIRE_DEFLECTION_STATES)
    coefficients[suspension, 2] = hub_rest_height(truck)
    skyhook = design.skyhook
    for axle, name in enumerate(("front", "rear")):
        parameters = truck.front if axle == 0 else truck.rear
        damping = parameters.suspension_damping if skyhook is None else skyhook.b_min[axle]
        law[dampers[axle], _column(truck_model, f"suspension_{name}_vel")] = -damping
        kt, bt = truck_model.tire_stiffness[axle], truck_model.tire_damping[axle]
        law[tires[axle], _column(truck_model, f"wheel_{name}_linvel", 2)] = -bt
        kind[tires[axle]], side[tires[axle]] = OFFSET_TIRE, axle
        coefficients[tires[axle]] = kt, bt, truck_model.tire_preload[axle]
    velocity = np.zeros(model.nsensordata)
    velocity[[_column(truck_model, name, component) for name, component in VELOCITY_SENSORS]] = 1.0
    # centred velocity 1.5·v_k − 0.5·v_{k−1} on the velocity columns, positions as they are
    K = law + 0.5 * law * velocity
    K_previous = -0.5 * law * velocity
    limits = None
    if apply_limits and design.power_limits is not None and design.approach != "passive":
        limits = np.asarray(design.power_limits, dtype=float)
    velocity_columns = np.array(
        [_column(truck_model, "suspension_front_vel"), _column(truck_model, "suspension_rear_vel")]
    )
    semi_active = None if skyhook is None else semi_active_law(truck_model, design)
    register = design.preview_register(truck, known_cargo)
    preview = None if register is None else PreviewLaw(register, design.preview.noise, 0 if seed is None else seed)
    return FeedbackLaw(
        K, K_previous, np.column_stack(road), np.column_stack(road_rate), kind, coefficients, side, gain, limits,
        velocity_columns, suspension, integral_gain, known_cargo, semi_active, design.approach, design.parameters,
        preview,
    )  # fmt: skip


def semi_active_law(truck_model: TruckModel, design: ControllerDesign) -> SemiActiveLaw:
    """A skyhook design's rule on ``truck_model``: its parameters, the lever arms of the truck as loaded (+a, −b) and
    the sensor columns of the velocities it reads (:mod:`mjsusp.laws.skyhook`)."""
    parameters, truck = design.skyhook, truck_model.truck
    if parameters is None:
        raise ValueError(f"{design.name} is not a semi-active design (approach {design.approach})")
    return SemiActiveLaw(
        parameters,
        *(np.array(getattr(parameters, name), dtype=float) for name in ("c_sky", "b_min", "b_max")),
        lever=np.array([truck.cg_to_front, -truck.cg_to_rear]),
        dampers=np.array([truck_model.damper_front, truck_model.damper_rear]),
        heave=_column(truck_model, "heave_vel"),
        pitch=_column(truck_model, "pitch_vel"),
        suspension=np.array([_column(truck_model, f"suspension_{name}_vel") for name in ("front", "rear")]),
    )


def fixed_damping(law: FeedbackLaw, coefficients: tuple[float, float]) -> FeedbackLaw:
    """A semi-active ``law`` with its dampers held at ``coefficients`` (front, rear; N·s/m) and no rule: the linear law
    it is at each fixed c (for :func:`check_timestep`)."""
    if law.semi_active is None:
        raise ValueError("fixed_damping needs a semi-active law")
    K, K_previous = law.K.copy(), law.K_previous.copy()
    for damper, column, c in zip(law.semi_active.dampers, law.semi_active.suspension, coefficients):
        K[damper, column] = -c + 0.5 * -c  # the centred velocity's 1.5·v_k − 0.5·v_{k−1}, as feedback_law has it
        K_previous[damper, column] = -0.5 * -c
    return replace(law, K=K, K_previous=K_previous, semi_active=None)


def law_summary(design: ControllerDesign, law: FeedbackLaw) -> dict:
    """The summary's ``law``: the cargo the gains were taken at, and how (docs/design.md, section 7).

    ``scheduled``; ``cargo_estimated``, the cargo the truck sensed at rest (a scheduled design; else None);
    ``design_cargo``, the fixed gains' design cargo (else None); ``cargo_used``, the one of the two the gains are
    at (None for passive and skyhook); ``schedule_cargos``; ``integral`` and ``integral_gain`` (G_i). A driving run
    with integral action adds its integrators' end (:meth:`mjsusp.sim.fleet.Fleet.integrators`). A semi-active
    design adds ``semi_active``: its rule (``skyhook``), c_sky and the damper's range b_min … b_max, [front, rear]
    in N·s/m (:meth:`mjsusp.laws.skyhook.SkyhookParameters.as_dict`).
    """
    active = design.feedback
    scheduled = design.scheduled and active
    record = {
        "scheduled": scheduled,
        "cargo_estimated": law.known_cargo if scheduled else None,
        "design_cargo": design.design_cargo if active and not scheduled else None,
        "cargo_used": (law.known_cargo if scheduled else design.design_cargo) if active else None,
        "schedule_cargos": list(design.schedule) if scheduled else None,
        "integral": law.integral_gain is not None,
        "integral_gain": None if law.integral_gain is None else law.integral_gain.tolist(),
    }
    if law.semi_active is not None:
        record["semi_active"] = law.semi_active.parameters.as_dict()
    if law.preview is not None:
        record["preview"] = preview_summary(law.preview.register, design.preview)
    return record


def closed_loop_transition(truck_model: TruckModel, law: FeedbackLaw) -> np.ndarray:
    """MuJoCo's step under ``law`` at static equilibrium, linearised: the map of [x_k, x_{k−1}] to [x_{k+1}, x_k].

    x holds the positions and velocities of the heave, pitch and suspension joints (the drive and wheel-spin
    joints are decoupled from them); the law's use of the previous step's velocities makes the loop's state
    twice as long (``mujoco.mjd_transitionFD`` gives A, B and the sensors' C; the law reads only position and
    velocity sensors, on which the sensors' D is zero).
    """
    model = truck_model.model
    data = mujoco.MjData(model)
    truck_model.set_initial_state(data, float(law.offset_road[0, 0]), float(law.offset_road[0, 1]), 0.0)
    mujoco.mj_forward(model, data)
    data.ctrl[:] = (law.K + law.K_previous) @ data.sensordata + law.offset_at(0)
    nx = 2 * model.nv + model.na
    a, b = np.zeros((nx, nx)), np.zeros((nx, model.nu))
    c, d = np.zeros((model.nsensordata, nx)), np.zeros((model.nsensordata, model.nu))
    mujoco.mjd_transitionFD(model, data, 1e-6, True, a, b, c, d)
    augmented = np.block([[a + b @ law.K @ c, b @ law.K_previous @ c], [np.eye(nx), np.zeros((nx, nx))]])
    dofs = [
        truck_model.heave.qvel,
        truck_model.pitch.qvel,
        truck_model.suspension_front.qvel,
        truck_model.suspension_rear.qvel,
    ]
    keep = dofs + [model.nv + i for i in dofs]
    keep = keep + [nx + i for i in keep]
    return augmented[np.ix_(keep, keep)]


def check_timestep(design: ControllerDesign, truck_model: TruckModel, law: FeedbackLaw, dt: float) -> None:
    """Refuse a timestep at which MuJoCo's sampled closed loop is unstable (the run would diverge).

    A semi-active law is checked with its dampers held at each end of their range, b_min and b_max (the loop is
    linear at each fixed c; explicit damping is the stiffer the larger c).

    Raises
    ------
    InputError
        Naming the cause (:func:`timestep_refusal`): the timestep, where the loop is stable at a tenth of it and in
        continuous time; otherwise what is unstable whatever the step (the design on this truck, its cargo and road).
    """
    if law.semi_active is not None:
        semi = law.semi_active
        for coefficients in (tuple(semi.low), tuple(semi.high)):
            check_timestep(design, truck_model, fixed_damping(law, coefficients), dt)
        return
    eigenvalues = np.linalg.eigvals(closed_loop_transition(truck_model, law))
    radius = float(np.max(np.abs(eigenvalues)))
    if radius >= 1.0:
        raise InputError(timestep_refusal(design, truck_model, law, dt, eigenvalues))


#: The timestep's share at which :func:`timestep_refusal` checks the sampled loop again. A step makes a mode unstable
#: where the mode is fast against it (explicit damping and a sampled spring need ω·dt below about 2): at a tenth of
#: the step such a mode is stable, or still fast against it. A mode that grows at a tenth of the step too, and slowly
#: (by less than ``SLOW_MODE_PER_STEP`` a step there), is the truck's, not the step's.
REFUSAL_STEP_SHARE = 0.1
#: |log λ| of a sampled mode per step below which the mode is slow against the step (it changes by under 1 % a step)
SLOW_MODE_PER_STEP = 0.01


def timestep_refusal(
    design: ControllerDesign, truck_model: TruckModel, law: FeedbackLaw, dt: float, eigenvalues: np.ndarray
) -> str:
    """Why the sampled closed loop of ``law`` on ``truck_model`` at ``dt`` (its ``eigenvalues``, some on or beyond
    the unit circle) is unstable, as :func:`check_timestep`'s message says it: in the order tried,

    * a control MuJoCo refuses at rest (beyond ``mujoco.mjMAXVAL``, 1e10: it warns and zeroes it, and the truck
      falls through its tires), naming the actuator and the road's height;
    * the closed loop unstable in continuous time too (the linear half car's A − B·G), naming the pole, the design
      and the cargo: no timestep would hold it;
    * the sampled loop unstable at ``REFUSAL_STEP_SHARE`` of ``dt`` as well, in a slow mode (``SLOW_MODE_PER_STEP``):
      a mode the step does not make, named with the truck's cargo and sprung mass and the road's height;
    * else the step: use a smaller --dt.
    """
    truck, radius = truck_model.truck, float(np.max(np.abs(eigenvalues)))
    road = float(law.offset_road[0, 0])
    model = truck_model.model
    data = mujoco.MjData(model)
    truck_model.set_initial_state(data, road, float(law.offset_road[0, 1]), 0.0)
    mujoco.mj_forward(model, data)
    ctrl = (law.K + law.K_previous) @ data.sensordata + law.offset_at(0)
    beyond = np.flatnonzero(~(np.abs(ctrl) <= mujoco.mjMAXVAL))
    if beyond.size:
        actuator = int(beyond[0])
        return (
            f"the road's height {road:g} m is beyond what the {model.actuator(actuator).name} actuator's control can "
            f"take: {ctrl[actuator]:.3g} N at rest, beyond MuJoCo's bound {mujoco.mjMAXVAL:g} (it would zero it); "
            "shift the road's heights toward 0"
        )
    plant = half_car(truck)
    poles = np.linalg.eigvals(plant.A - plant.B @ law.gain)
    loaded = f"{shown(truck.cargo_mass)} kg of cargo (sprung mass {truck.sprung_mass:.6g} kg)"
    if np.max(poles.real) >= 0.0:
        pole = poles[np.argmax(poles.real)]
        return (
            f"{design.name} does not hold this truck with {loaded}: its closed loop is unstable in continuous time too "
            f"(the linear half car's pole {pole.real:+.3g}{pole.imag:+.3g}j 1/s), whatever the timestep "
            f"(at dt {dt:g} s the sampled loop's spectral radius is {radius:.3g})"
        )
    finer = copy.copy(model)
    finer.opt.timestep = dt * REFUSAL_STEP_SHARE
    smaller = replace(truck_model, model=finer)
    finer_eigenvalues = np.linalg.eigvals(closed_loop_transition(smaller, law))
    growing = complex(finer_eigenvalues[np.argmax(np.abs(finer_eigenvalues))])
    if abs(growing) >= 1.0 and abs(np.log(growing)) < SLOW_MODE_PER_STEP:
        rate = np.log(growing) / finer.opt.timestep
        return (
            f"the MuJoCo truck under {design.name} is unstable whatever the timestep, with {loaded} on a road at "
            f"z = {road:g} m: a slow mode grows at {rate.real:.3g} 1/s ({abs(rate.imag) / (2 * np.pi):.3g} Hz) at dt "
            f"{dt:g} s and at {finer.opt.timestep:g} s alike, while the linear half car is stable: the cargo or the "
            "road lies beyond what the model takes"
        )
    fastest = np.max(np.abs(poles))
    return (
        f"dt {dt:g} s is too large for {design.name}: the sampled closed loop is unstable (spectral radius "
        f"{radius:.3g}; fastest closed-loop pole {fastest:.0f} rad/s); use a smaller --dt"
    )
