"""Linear models of the truck as python-control state-space systems.

Quarter car (eqs 5-9…5-13), one per axle, state ``[Zs − Zus, Żs, Zus − Zr, Żus]``.
Half car (eqs 6-23…6-27), state ``[Zsf − Zuf, θ̇, Zuf − Zrf, Żuf, Zsr − Zur, Żcg, Zur − Zrr, Żur]``.

Inputs are the actuator forces (N, positive pushing the body up) followed by the road velocities under the
wheels (m/s, the disturbance). Outputs are the states followed by the accelerations the costs and the
validation use. Signs: z up, θ positive nose-up (Zsf = Zcg + a·θ), deflections sprung minus unsprung, all
about static equilibrium.

The ``physical`` variant is derived from the equations of motion; the ``thesis`` variant applies the named
errata of :mod:`mjsusp.design.errata` that the printed gain tables need.

Two plants: ``standard`` (the thesis's models, no heights: the default) and ``driving``, the same states
linearised about the truck as the complex model drives it, its CG ``cg_above_hubs`` above the hubs
(:func:`driving_half_car_matrices`, :func:`driving_quarter_car_matrices`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

import numpy as np

from mjsusp.core import defaults
from mjsusp.core.errors import InputError, is_finite_number
from mjsusp.design import errata
from mjsusp.model.vehicle import GRAVITY, AxleParameters, LoadedTruck

if TYPE_CHECKING:
    import control as ct

Variant = Literal["physical", "thesis"]
Axle = Literal["front", "rear"]
VARIANTS: tuple[str, ...] = defaults.VARIANTS
#: Design plants: ``standard``, the thesis's linear models as they are (no heights); ``driving``, linearised
#: about steady cruise with the CG ``cg_above_hubs`` above the hubs (the complex model's truck).
PLANTS: tuple[str, ...] = defaults.PLANTS
DEFAULT_PLANT = defaults.PLANT

HALF_CAR_STATES = (
    "susp_defl_f",
    "thetadot",
    "tire_defl_f",
    "zdot_uf",
    "susp_defl_r",
    "zdot_cg",
    "tire_defl_r",
    "zdot_ur",
)
HALF_CAR_CONTROLS = ("act_force_f", "act_force_r")
HALF_CAR_ROAD_INPUTS = ("zdot_rf", "zdot_rr")
HALF_CAR_ACCELERATIONS = ("zddot_cg", "thetaddot", "zddot_sf", "zddot_sr")


def quarter_car_states(axle: Axle) -> tuple[str, ...]:
    """State names of the quarter car at ``axle`` (eq 5-9)."""
    s = axle[0]
    return (f"susp_defl_{s}", f"zdot_s{s}", f"tire_defl_{s}", f"zdot_u{s}")


@dataclass(frozen=True, eq=False)
class LinearModel:
    """A linear truck model: ẋ = A·x + B·u + L·ż_r, y = [x; accelerations].

    Attributes
    ----------
    approach : str
        ``"quarter"`` or ``"half"``.
    variant : str
        ``"physical"`` or ``"thesis"``.
    truck : LoadedTruck
        The truck the model describes (with the thesis variant's rounded lever arms, where it applies).
    system : control.StateSpace
        Named states, inputs (actuator forces, then road velocities) and outputs.
    n_controls : int
        How many of the inputs are actuator forces.
    axle : str or None
        The quarter car's axle.
    plant : str
        ``"standard"`` or ``"driving"`` (:data:`PLANTS`).
    speed : float
        The speed the driving plant is linearised at, m/s (0 for the standard plant).
    """

    approach: str
    variant: str
    truck: LoadedTruck
    system: ct.StateSpace
    n_controls: int
    axle: str | None = None
    plant: str = DEFAULT_PLANT
    speed: float = 0.0

    @property
    def A(self) -> np.ndarray:
        return np.asarray(self.system.A)

    @property
    def B(self) -> np.ndarray:
        """Input matrix of the actuator forces."""
        return np.asarray(self.system.B)[:, : self.n_controls]

    @property
    def L(self) -> np.ndarray:
        """Input matrix of the road velocities."""
        return np.asarray(self.system.B)[:, self.n_controls :]

    @property
    def state_names(self) -> tuple[str, ...]:
        return tuple(self.system.state_labels)

    def output(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """Row of C and the control part of the row of D of output ``name``."""
        index = list(self.system.output_labels).index(name)
        return np.asarray(self.system.C)[index].copy(), np.asarray(self.system.D)[index, : self.n_controls].copy()


def _check_variant(variant: str) -> None:
    if variant not in VARIANTS:
        raise InputError(f"unknown variant {variant!r} (expected one of {', '.join(VARIANTS)})")


def _check_plant(plant: str, variant: str, speed: float) -> None:
    if plant not in PLANTS:
        raise InputError(f"unknown plant {plant!r} (expected one of {', '.join(PLANTS)})")
    if plant == "driving" and variant != "physical":
        raise InputError(
            "the driving plant is built on the physical variant (the thesis variant reproduces the "
            "printed tables of the standard plant)"
        )
    if not is_finite_number(speed) or speed < 0:
        raise InputError(f"speed must be a number of m/s ≥ 0, got {speed!r}")


def quarter_car_matrices(sprung_mass: float, axle: AxleParameters) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A, B, L of the quarter car (eqs 5-11…5-13, A corrected: erratum ``quarter_car_a``)."""
    ms, mu = sprung_mass, axle.unsprung_mass
    ks, bs, kt, bt = axle.suspension_stiffness, axle.suspension_damping, axle.tire_stiffness, axle.tire_damping
    a_matrix = np.array(
        [
            [0.0, 1.0, 0.0, -1.0],
            [-ks / ms, -bs / ms, 0.0, bs / ms],
            [0.0, 0.0, 0.0, 1.0],
            [ks / mu, bs / mu, -kt / mu, -(bs + bt) / mu],
        ]
    )
    b_matrix = np.array([[0.0], [1.0 / ms], [0.0], [-1.0 / mu]])
    l_matrix = np.array([[0.0], [0.0], [-1.0], [bt / mu]])
    return a_matrix, b_matrix, l_matrix


def quarter_car(
    truck: LoadedTruck,
    axle: Axle,
    variant: Variant = "physical",
    plant: str = DEFAULT_PLANT,
    speed: float = defaults.SPEED,
) -> LinearModel:
    """The quarter car of ``axle``: the axle's share of the sprung mass (Msf or Msr) on its suspension.

    The thesis variant takes the sprung share from a and b rounded to 3 decimals (erratum
    ``lever_arms_rounded``). ``plant="driving"`` gives the corner model of the truck as it drives at ``speed``
    (:func:`driving_quarter_car_matrices`); ``speed`` does nothing for the standard plant.
    """
    _check_variant(variant)
    _check_plant(plant, variant, speed)
    if axle not in ("front", "rear"):
        raise InputError(f"unknown axle {axle!r} (expected front or rear)")
    if variant == "thesis":
        truck = errata.round_lever_arms(truck)
    if plant == "driving":
        a_matrix, b_matrix, l_matrix = driving_quarter_car_matrices(truck, axle, speed)
    else:
        sprung = truck.sprung_mass_front if axle == "front" else truck.sprung_mass_rear
        parameters = truck.front if axle == "front" else truck.rear
        a_matrix, b_matrix, l_matrix = quarter_car_matrices(sprung, parameters)
    s = axle[0]
    c_matrix = np.vstack([np.eye(4), a_matrix[1]])
    d_matrix = np.zeros((5, 2))
    d_matrix[4, 0] = b_matrix[1, 0]
    import control as ct  # on first use: python-control's import takes ~1 s (scipy.signal, matplotlib)

    system = ct.ss(
        a_matrix,
        np.hstack([b_matrix, l_matrix]),
        c_matrix,
        d_matrix,
        states=list(quarter_car_states(axle)),
        inputs=[f"act_force_{s}", f"zdot_r{s}"],
        outputs=[*quarter_car_states(axle), f"zddot_s{s}"],
        name=f"quarter_car_{axle}" if plant == DEFAULT_PLANT else f"quarter_car_{axle}_{plant}",
    )
    return LinearModel("quarter", variant, truck, system, 1, axle, plant, float(speed) if plant == "driving" else 0.0)


def half_car_matrices(truck: LoadedTruck) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A, B, L of the half car from its equations of motion (eqs 6-19…6-22, the physical model)."""
    a, b = truck.cg_to_front, truck.cg_to_rear
    ms, j = truck.sprung_mass, truck.pitch_inertia
    f, r = truck.front, truck.rear
    muf, mur = f.unsprung_mass, r.unsprung_mass
    ksf, bsf, ktf, btf = f.suspension_stiffness, f.suspension_damping, f.tire_stiffness, f.tire_damping
    ksr, bsr, ktr, btr = r.suspension_stiffness, r.suspension_damping, r.tire_stiffness, r.tire_damping
    pitch = np.array([-a * ksf, -(a * a * bsf + b * b * bsr), 0, a * bsf, b * ksr, -a * bsf + b * bsr, 0, -b * bsr])
    heave = np.array([-ksf, -(a * bsf - b * bsr), 0, bsf, -ksr, -(bsf + bsr), 0, bsr])
    a_matrix = np.array(
        [
            [0, a, 0, -1, 0, 1, 0, 0],
            pitch / j,
            [0, 0, 0, 1, 0, 0, 0, 0],
            np.array([ksf, a * bsf, -ktf, -(btf + bsf), 0, bsf, 0, 0]) / muf,
            [0, -b, 0, 0, 0, 1, 0, -1],
            heave / ms,
            [0, 0, 0, 0, 0, 0, 0, 1],
            np.array([0, -b * bsr, 0, 0, ksr, bsr, -ktr, -(btr + bsr)]) / mur,
        ],
        dtype=float,
    )
    b_matrix = np.array(
        [[0, 0], [a / j, -b / j], [0, 0], [-1 / muf, 0], [0, 0], [1 / ms, 1 / ms], [0, 0], [0, -1 / mur]],
        dtype=float,
    )
    l_matrix = np.array([[0, 0], [0, 0], [-1, 0], [btf / muf, 0], [0, 0], [0, 0], [0, -1], [0, btr / mur]], dtype=float)
    return a_matrix, b_matrix, l_matrix


def half_car(
    truck: LoadedTruck, variant: Variant = "physical", plant: str = DEFAULT_PLANT, speed: float = defaults.SPEED
) -> LinearModel:
    """The half car (eqs 6-23…6-27).

    The thesis variant rounds a and b to 3 decimals (erratum ``lever_arms_rounded``) and takes A(4,6) as
    printed, a·bsf/Muf (erratum ``front_unsprung_heave_damping``); its cost's erratum is applied in
    :func:`mjsusp.design.lqr.cost_output`. ``plant="driving"`` gives the half car as it drives at ``speed``
    (:func:`driving_half_car_matrices`); ``speed`` does nothing for the standard plant.
    """
    _check_variant(variant)
    _check_plant(plant, variant, speed)
    if variant == "thesis":
        truck = errata.round_lever_arms(truck)
    if plant == "driving":
        a_matrix, b_matrix, l_matrix = driving_half_car_matrices(truck, speed)
    else:
        a_matrix, b_matrix, l_matrix = half_car_matrices(truck)
    if variant == "thesis":
        a_matrix = errata.front_unsprung_heave_damping(a_matrix, truck)
    a, b = truck.cg_to_front, truck.cg_to_rear
    # Accelerations at the CG and at the suspension mounts: Z''sf = Z''cg + a·θ'', Z''sr = Z''cg − b·θ''.
    heave_c, heave_d = a_matrix[5], b_matrix[5]
    pitch_c, pitch_d = a_matrix[1], b_matrix[1]
    c_matrix = np.vstack([np.eye(8), heave_c, pitch_c, heave_c + a * pitch_c, heave_c - b * pitch_c])
    d_controls = np.vstack([np.zeros((8, 2)), heave_d, pitch_d, heave_d + a * pitch_d, heave_d - b * pitch_d])
    d_matrix = np.hstack([d_controls, np.zeros((12, 2))])
    import control as ct  # on first use: python-control's import takes ~1 s (scipy.signal, matplotlib)

    system = ct.ss(
        a_matrix,
        np.hstack([b_matrix, l_matrix]),
        c_matrix,
        d_matrix,
        states=list(HALF_CAR_STATES),
        inputs=[*HALF_CAR_CONTROLS, *HALF_CAR_ROAD_INPUTS],
        outputs=[*HALF_CAR_STATES, *HALF_CAR_ACCELERATIONS],
        name="half_car" if plant == DEFAULT_PLANT else f"half_car_{plant}",
    )
    return LinearModel("half", variant, truck, system, 2, None, plant, float(speed) if plant == "driving" else 0.0)


# ------------------------------------------------------------------------------------- the plant as it drives


@dataclass(frozen=True)
class CruiseLoads:
    """The steady longitudinal forces of the truck cruising at ``speed`` on a level road (N, forward positive).

    Attributes
    ----------
    speed : float
        m/s.
    drag : float
        D = ½·C_D·A·ρ·v² (eq 4-5), at the CG along the body's x axis.
    traction_front, traction_rear : float
        The tire forces along the road at the hubs. The front wheel rolls free: its slip force balances its
        rolling moment, F_f = −R_f (eq 4-7 at its static load). The rear is driven: the cruise control makes the
        traction meet the drag and the front's rolling resistance, F_r = D + R_f (the rear's own rolling moment is
        balanced on the wheel by the drive torque and reaches the hub no more than the torque does).
    pitch_stiffness : float
        K_θ = h·Ms·g + b·F_r − a·F_f (N m/rad): the overturning stiffness of the truck pitching on its tires
        with its suspensions locked, against the body's pitch relative to the road; positive destabilises.
    """

    speed: float
    drag: float
    traction_front: float
    traction_rear: float
    pitch_stiffness: float


def cruise_loads(truck: LoadedTruck, speed: float = defaults.SPEED) -> CruiseLoads:
    """The longitudinal forces and the overturning stiffness of ``truck`` cruising at ``speed`` (m/s)."""
    from mjsusp.model.driving import drag_force, rolling_resistance  # the complex model's force laws (eq 4-5, 4-7)

    vehicle = truck.vehicle
    drag = drag_force(vehicle, speed)
    # the rolling moment is regularised to 0 at standstill below v_min, as the complex model does
    rolling = rolling_resistance(truck.static_axle_loads[0], vehicle) * min(1.0, speed / vehicle.tire.slip_speed_min)
    front, rear = -rolling, drag + rolling
    h = vehicle.body.cg_above_hubs
    stiffness = h * truck.sprung_mass * GRAVITY + truck.cg_to_rear * rear - truck.cg_to_front * front
    return CruiseLoads(float(speed), drag, front, rear, stiffness)


def _relative_pitch(truck: LoadedTruck, size: int) -> np.ndarray:
    """The body's pitch relative to the road under the axles, θ_r = (x1 + x3 − x5 − x7)/l, as a row on the state."""
    row = np.zeros(size)
    row[[0, 2, 4, 6]] = np.array([1.0, 1.0, -1.0, -1.0]) / truck.wheelbase
    return row


def driving_half_car_matrices(
    truck: LoadedTruck, speed: float = defaults.SPEED
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A, B, L of the half car as the complex model drives it: the CG h = ``cg_above_hubs`` above the hubs.

    Linearised about steady cruise at ``speed`` on a level road, the truck levelled (both deflections at 0, as
    integral action holds them), in the states of eq 6-23. With :class:`CruiseLoads`' D, F_f, F_r and K_θ, and
    θ_r = (x1 + x3 − x5 − x7)/l the body's pitch relative to the road under the axles, eqs 6-19…6-22 gain these
    generalised forces (on the pitch with the suspensions locked, on the suspensions, on the heave):

    * pitch, K_θ·θ_r + F_f·x1 + F_r·x5, K_θ = h·Ms·g + b·F_r − a·F_f. Gravity's term h·Ms·g: the tires carry the
      weight at the hubs (ΣN less the unsprung weights is Ms·g), and the hubs, h below the CG on the pitching
      body, swing h·θ fore and aft. The tire normal acts along the road's normal, so the overturning goes with the
      pitch relative to the road (on a grade the weight's share along the road is a steady load, which integral
      action takes out). The tractions act at the hubs, which rise and fall by ±l·θ as the truck pitches on its
      tires (b·F_r − a·F_f), and a suspension's extension lengthens its traction's arm (F_i·x_i);
    * suspensions: the tractions' component along the tilted suspension, F_i·θ_r, acts as an extra active force
      at axle i (B's columns);
    * heave, −D·θ_r: the drag acts along the body's x axis.

    In A's rows, whose coordinates are the hub heights, the pitch row nets h·Ms·g·θ_r + F_f·x1 + F_r·x5: the
    along-suspension forces' moment (a·F_f − b·F_r)·θ_r takes the tractions' lever term back out.

    At ``cg_above_hubs`` = 0 and ``speed`` = 0 every term is 0 and this is :func:`half_car_matrices`. At h = 0 and
    20 m/s the load-transfer terms are left (K_θ = 2.0 kN m/rad empty, 1.6 kN m/rad at 18 t, against h·Ms·g =
    43 and 149 kN m/rad at h = 0.6 m).

    Against the complex model's own linearisation about steady cruise at 20 m/s (:func:`mjsusp.sim.linearise.linearise`,
    levelled, 1 ms step; tests/test_driving_plant.py): the static stiffnesses (generalised forces on heave, pitch
    and the suspensions) agree to 4 digits once the drag and the rolling resistance are zeroed; the heave, pitch
    and wheel-hop modes agree within 1.1 % in frequency and damping passive, and within 1.6 % under the LQI gains
    of all four half-car weight sets at 0, 9 and 18 t, where the standard plant is off by up to 160 % (the pitch
    mode of ride_quality_pitch at 18 t). Under the thesis's ride-quality gains at 18 t the complex model diverges
    at +0.347 1/s, which this plant gives to three digits and the standard plant calls stable.

    Left out, because the complex model does not show them: the horizontal inertia of the unsprung masses and
    wheels as the hubs swing (h²·m'·Ms/(Ms + m') is 1.4 % of J empty, −0.4 % on the passive body modes; the
    complex model's modes move by −0.25 % only once the cruise control's derivative term, which answers the speed
    the swing causes, is off); the rolling resistance's dependence on the tire loads through the drive torque's
    reaction (< 0.1 % on any mode); the slip and the wheels' spin (real modes at −57…−262 1/s) and the cruise's
    speed mode (−2.3 1/s empty, −1.0 1/s at 18 t), which the state of eq 6-23 does not hold.
    """
    a_matrix, b_matrix, l_matrix = (m.copy() for m in half_car_matrices(truck))
    loads = cruise_loads(truck, speed)
    lean = _relative_pitch(truck, 8)
    pitch = loads.pitch_stiffness * lean  # at locked suspensions; B's columns below move it by (a·F_f − b·F_r)·θ_r
    pitch[0] += loads.traction_front
    pitch[4] += loads.traction_rear
    a_matrix[1] += pitch / truck.pitch_inertia
    a_matrix += np.outer(b_matrix[:, 0], loads.traction_front * lean) + np.outer(
        b_matrix[:, 1], loads.traction_rear * lean
    )
    a_matrix[5] -= loads.drag * lean / truck.sprung_mass
    return a_matrix, b_matrix, l_matrix


#: The share of the overturning stiffness K_θ/l² each corner model carries (Gershgorin's bound, see below).
CORNER_OVERTURNING_SHARE = 2.0


def driving_quarter_car_matrices(
    truck: LoadedTruck, axle: Axle, speed: float = defaults.SPEED
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A, B, L of the corner model at ``axle`` of the truck as it drives (the quarter car of eqs 5-11…5-13).

    The CG height couples the corners: the overturning moment K_θ·θ_r (:class:`CruiseLoads`), θ_r = (z_sf −
    z_sr)/l with z_s the body's height above the road at each axle, pushes the mounts with the stiffness
    (K_θ/l²)·[[1, −1], [−1, 1]] on (z_sf, z_sr). Each corner model takes a negative stiffness
    k_c = 2·K_θ/l² on its own x1 + x3 = z_s − z_r (Ms_axle·Z̈s += k_c·(x1 + x3)): by Gershgorin's theorem the
    diagonal 2·K_θ/l² bounds the coupled matrix (its pitch eigenvalue is 2·K_θ/l²), so corners that each hold
    against k_c hold the coupled truck. Measured on the complex model's linearisation (LQI at the default
    integral weights, gains designed at 18 t, cargo 0…18 t every 1.5 t): with the share 2 the slowest pole is at
    −0.11 1/s or faster for all three quarter-car weight sets; with share 1 ride quality keeps −0.05 1/s at 18 t,
    and without the CG height (share 0) ride quality is unstable from 6 t up and road holding from 13.5 t. The
    tractions' smaller couplings of :func:`driving_half_car_matrices` (F_i·x_i, F_i·θ_r, D·θ_r) are left to the
    half car.
    """
    sprung = truck.sprung_mass_front if axle == "front" else truck.sprung_mass_rear
    parameters = truck.front if axle == "front" else truck.rear
    a_matrix, b_matrix, l_matrix = (m.copy() for m in quarter_car_matrices(sprung, parameters))
    corner = CORNER_OVERTURNING_SHARE * cruise_loads(truck, speed).pitch_stiffness / truck.wheelbase**2
    a_matrix[1, 0] += corner / sprung
    a_matrix[1, 2] += corner / sprung
    return a_matrix, b_matrix, l_matrix


def quarter_pair_on_half_car_state(front: np.ndarray, rear: np.ndarray, truck: LoadedTruck) -> np.ndarray:
    """The quarter-car gain pair as one 2×8 gain on the half-car state.

    Each quarter-car controller reads the velocity of its own suspension mount on the actual truck:
    Żsf = Żcg + a·θ̇ at the front and Żsr = Żcg − b·θ̇ at the rear, with the a and b of ``truck`` (the
    cargo it carries, whatever cargo the gains were designed for).
    """
    front, rear = np.asarray(front, dtype=float), np.asarray(rear, dtype=float)
    if front.shape != (4,) or rear.shape != (4,):
        raise InputError("quarter-car gains have 4 entries each")
    a, b = truck.cg_to_front, truck.cg_to_rear
    gain = np.zeros((2, 8))
    # front quarter state [x1, x6 + a·x2, x3, x4]; rear [x5, x6 − b·x2, x7, x8] (0-based indices below)
    gain[0, [0, 2, 3]] = front[[0, 2, 3]]
    gain[0, 5] = front[1]
    gain[0, 1] = a * front[1]
    gain[1, [4, 6, 7]] = rear[[0, 2, 3]]
    gain[1, 5] = rear[1]
    gain[1, 1] = -b * rear[1]
    return gain
