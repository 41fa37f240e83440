"""The controller layer: state feedback u = −G·x on the MuJoCo truck, with the design's limits.

The half-car state x of eq 6-23 is read from the MuJoCo model's sensors at every physics step (after
``mj_step1``, so it is the state at the step's start): suspension deflections about static equilibrium from the
suspension joints, tire deflections as hub height minus the road height under the wheel, velocities from the
joint and frame-velocity sensors. x is an affine function of ``sensordata`` and of the road under the wheels,
so the whole control law is one matrix product and one precomputed offset per step:

    ctrl = K·sensordata + offset[k]

where the tire rows of K are zero and their offsets are the tire law's road input (kt·z_road + bt·ż_road + the
static load, sampled at the middle of the step), and the suspension rows hold −G·S (S selects x from the
sensors) with offsets +G·[road heights in x3 and x7].

Limits (``nonlinear`` mode only, when the design turns them on): the force limit is MuJoCo's ``forcerange`` on
the suspension motors; the power limit |F·v| ≤ P (v the suspension velocity at the step's start) is enforced by
clipping |F| to P/|v|, in both directions of power flow: an actuator can neither deliver nor absorb more than
its share of the engine's power (Table 7.1).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from mjsusp.designs import ControllerDesign
from mjsusp.linear import half_car
from mjsusp.mjcf import TruckModel, hub_rest_height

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
VELOCITY_EPSILON = 1e-9  # m/s, below which the power limit does not bind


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


@dataclass(frozen=True, eq=False)
class FeedbackLaw:
    """ctrl = K·sensordata + offset[k] for every actuator, and the power limit.

    Attributes
    ----------
    K : numpy.ndarray
        (nu, nsensordata).
    offset : numpy.ndarray
        (nstep, nu): the road's part of every actuator's ctrl at each step, N.
    gain : numpy.ndarray
        G (2 × 8) on the half-car state of the truck it is applied to.
    power_limits : numpy.ndarray or None
        (2,) front and rear |F·v| limits, W; None when off.
    velocity_columns : numpy.ndarray
        Columns of sensordata holding the front and rear suspension velocities.
    actuators : numpy.ndarray
        Actuator ids of the front and rear suspension motors.
    """

    K: np.ndarray
    offset: np.ndarray
    gain: np.ndarray
    power_limits: np.ndarray | None
    velocity_columns: np.ndarray
    actuators: np.ndarray


def feedback_law(
    truck_model: TruckModel,
    design: ControllerDesign,
    road_start: tuple[np.ndarray, np.ndarray],
    road_mid: tuple[np.ndarray, np.ndarray],
    road_rate_mid: tuple[np.ndarray, np.ndarray],
    apply_limits: bool,
) -> FeedbackLaw:
    """The control law of ``design`` on ``truck_model`` over precomputed road inputs.

    Parameters
    ----------
    road_start : (front, rear) arrays, one entry a step
        Road heights under the wheels at each step's start, m (the controller's tire deflections).
    road_mid, road_rate_mid : (front, rear) arrays, one entry a step
        Road heights, m, and their rates, m/s, at each step's middle (the tire law's input).
    apply_limits : bool
        Whether the design's power limit applies (``nonlinear`` mode).
    """
    model = truck_model.model
    gain = design.feedback_gain(truck_model.truck)
    selection = state_selection(truck_model)
    suspension = np.array([truck_model.actuator_front, truck_model.actuator_rear])
    tires = (truck_model.tire_front, truck_model.tire_rear)
    nstep = road_start[0].size
    K = np.zeros((model.nu, model.nsensordata))
    K[suspension] = -gain @ selection
    offset = np.zeros((nstep, model.nu))
    rest = hub_rest_height(truck_model.truck)
    # −G·x with x3 = s3 − (z_rf + rest), x7 = s7 − (z_rr + rest)
    for state, road in zip(TIRE_DEFLECTION_STATES, road_start):
        offset[:, suspension] += np.outer(road + rest, gain[:, state])
    for axle, tire in enumerate(tires):
        kt, bt, preload = (
            truck_model.tire_stiffness[axle],
            truck_model.tire_damping[axle],
            truck_model.tire_preload[axle],
        )
        offset[:, tire] = kt * road_mid[axle] + bt * road_rate_mid[axle] + preload
    limits = None
    if apply_limits and design.power_limits is not None and design.approach != "passive":
        limits = np.asarray(design.power_limits, dtype=float)
    velocity_columns = np.array(
        [truck_model.sensors["suspension_front_vel"].start, truck_model.sensors["suspension_rear_vel"].start]
    )
    return FeedbackLaw(K, offset, gain, limits, velocity_columns, suspension)


def limit_power(force: np.ndarray, velocity: np.ndarray, limits: np.ndarray) -> np.ndarray:
    """Clip |F| to P/|v| so that |F·v| ≤ P (arrays broadcast; force N, velocity m/s, limits W)."""
    bound = limits / np.maximum(np.abs(velocity), VELOCITY_EPSILON)
    return np.clip(force, -bound, bound)


def sampled_spectral_radius(design: ControllerDesign, truck_model: TruckModel, dt: float) -> float:
    """Spectral radius of the closed loop sampled every ``dt`` s (linear half car, control held over a step)."""
    model = half_car(truck_model.truck)
    n, m = model.A.shape[0], model.B.shape[1]
    block = np.zeros((n + m, n + m))
    block[:n, :n], block[:n, n:] = model.A, model.B
    transition = scipy.linalg.expm(block * dt)
    closed = transition[:n, :n] - transition[:n, n:] @ design.feedback_gain(truck_model.truck)
    return float(np.max(np.abs(np.linalg.eigvals(closed))))


def check_timestep(design: ControllerDesign, truck_model: TruckModel, dt: float) -> None:
    """Refuse a timestep at which the sampled closed loop is unstable (the run would diverge).

    Raises
    ------
    ValueError
        Naming the design, the timestep, the spectral radius and the fastest closed-loop pole.
    """
    radius = sampled_spectral_radius(design, truck_model, dt)
    if radius >= 1.0:
        model = half_car(truck_model.truck)
        fastest = np.max(np.abs(np.linalg.eigvals(model.A - model.B @ design.feedback_gain(truck_model.truck))))
        raise ValueError(
            f"dt {dt:g} s is too large for {design.name}: the sampled closed loop is unstable (spectral radius "
            f"{radius:.3g}; fastest closed-loop pole {fastest:.0f} rad/s); use a smaller --dt"
        )
