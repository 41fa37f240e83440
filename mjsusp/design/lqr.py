"""LQR design from the linear models: each cost is an output z = C·x + D·u, so Q = CᵀC, N = CᵀD, R = DᵀD.

This one rule replaces the thesis's term-by-term derivatives (eqs 5-20…5-31, 6-32…6-38) for both
approaches; the gains are python-control's ``lqr(A, B, Q, R, N)``, u = −G·x, G = R⁻¹(BᵀP + Nᵀ) (eq 1-5).

With integral action (LQI, :func:`lqi_gain`) the integrated suspension deflections are extra states of the design
and u = −G·x − G_i·ξ. :class:`GainSchedule` designs on a grid of cargo masses and interpolates; and
:func:`estimate_cargo` gives the cargo from the static suspension deflections at rest.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np

from mjsusp.core import defaults
from mjsusp.core.errors import InputError, is_finite_number
from mjsusp.design import errata
from mjsusp.design.linear import (
    DEFAULT_PLANT,
    LinearModel,
    half_car,
    quarter_car,
    quarter_pair_on_half_car_state,
)
from mjsusp.design.weights import WeightSet, weight_set
from mjsusp.model.vehicle import GRAVITY, LoadedTruck, Vehicle

#: Closed-loop eigenvalues must have real parts below this, 1/s, for a design to count as stabilizing.
STABILITY_MARGIN = -1e-6
#: rad/s: the default integral weight is the deflection's own state weight times this squared
#: (:func:`default_integral_weights`).
INTEGRAL_BANDWIDTH = 1.0
#: kg: the cargo masses a :class:`GainSchedule` designs at by default.
SCHEDULE_CARGOS = (0.0, 4500.0, 9000.0, 13500.0, 18000.0)


@dataclass(frozen=True, eq=False)
class LqrDesign:
    """One solved LQR problem.

    Attributes
    ----------
    model : LinearModel
        The model it was designed on.
    weights : WeightSet
        The cost's weights.
    gain : numpy.ndarray
        G (controls × states), u = −G·x.
    riccati : numpy.ndarray
        P, the stabilizing solution of the CARE (eq 1-3).
    Q, N, R : numpy.ndarray
        The cost's matrices.
    poles : numpy.ndarray
        Closed-loop eigenvalues of A − B·G, 1/s.
    """

    model: LinearModel
    weights: WeightSet
    gain: np.ndarray
    riccati: np.ndarray
    Q: np.ndarray
    N: np.ndarray
    R: np.ndarray
    poles: np.ndarray

    def care_residual(self) -> float:
        """‖AᵀP + PA + Q − (PB + N)R⁻¹(BᵀP + Nᵀ)‖ relative to the largest of its terms' norms."""
        return care_residual(self.model.A, self.model.B, self.Q, self.R, self.N, self.riccati)

    def cost(self, x0: np.ndarray) -> float:
        """Optimal cost x0ᵀ·P·x0 of the initial-condition response from x0."""
        x0 = np.asarray(x0, dtype=float)
        return float(x0 @ self.riccati @ x0)


def cost_output(model: LinearModel, weights: WeightSet) -> tuple[np.ndarray, np.ndarray]:
    """C and D of the cost output z = C·x + D·u.

    z stacks the weighted accelerations (the quarter car's Z̈s; the half car's Z̈cg and θ̈), taken from the
    model's own outputs, and √ρ times each state. In the thesis variant of the half car the Z̈cg row carries
    the printed θ̇ coefficient (erratum ``heave_cost_pitch_rate``).
    """
    if weights.approach != model.approach:
        raise InputError(f"weights {weights.name!r} are for the {weights.approach} car, the model is {model.approach}")
    if model.approach == "quarter":
        names = [f"zddot_s{model.axle[0]}"]
    else:
        names = ["zddot_cg", "thetaddot"]
    rows, feedthrough = [], []
    for name, weight in zip(names, weights.accelerations):
        c_row, d_row = model.output(name)
        if name == "zddot_cg" and model.variant == "thesis":
            c_row = errata.heave_cost_pitch_rate(c_row, model.truck)
        rows.append(np.sqrt(weight) * c_row)
        feedthrough.append(np.sqrt(weight) * d_row)
    n = model.A.shape[0]
    c_matrix = np.vstack([*rows, np.diag(np.sqrt(weights.states))])
    d_matrix = np.vstack([*feedthrough, np.zeros((n, model.n_controls))])
    return c_matrix, d_matrix


def care_residual(A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray, N: np.ndarray, P: np.ndarray) -> float:
    """Relative residual of the CARE AᵀP + PA + Q − (PB + N)R⁻¹(BᵀP + Nᵀ) = 0 (eq 1-3)."""
    coupling = P @ B + N
    quadratic = coupling @ np.linalg.solve(R, coupling.T)
    residual = A.T @ P + P @ A + Q - quadratic
    scale = max(np.linalg.norm(A.T @ P), np.linalg.norm(Q), np.linalg.norm(quadratic))
    return float(np.linalg.norm(residual) / scale)


def _uncontrollable_mode(A: np.ndarray, B: np.ndarray) -> complex | None:
    """An eigenvalue with Re ≥ 0 that B cannot reach (PBH test), or None."""
    n = A.shape[0]
    for eigenvalue in np.linalg.eigvals(A):
        if eigenvalue.real >= STABILITY_MARGIN:
            pencil = np.hstack([A - eigenvalue * np.eye(n), B])
            if np.linalg.matrix_rank(pencil, tol=1e-9 * np.linalg.norm(pencil)) < n:
                return complex(eigenvalue)
    return None


def lqr_gain(model: LinearModel, weights: WeightSet) -> LqrDesign:
    """Solve the LQR problem of ``weights`` on ``model``.

    Raises
    ------
    ValueError
        If (A, B) is not stabilizable, the CARE has no stabilizing solution, or the closed loop is not
        stable, naming the design and the eigenvalue at fault.
    """
    label = f"{weights.name} on the {model.approach} car" + (f" ({model.axle})" if model.axle else "")
    return _solved(model, weights, label, cost_output(model, weights))


def _integrators_controllable(model: LinearModel, label: str) -> None:
    """InputError unless the actuators can hold any static deflections (E·A⁻¹·B nonsingular).

    The augmented system [A 0; E 0] is stabilizable exactly when the plant is and this holds (the PBH test at the
    integrators' eigenvalue 0); tested on the static gain itself, which is far better scaled than the pencil.
    """
    try:
        static = np.linalg.solve(model.A, model.B)[_deflection_states(model)]
    except np.linalg.LinAlgError:
        raise InputError(f"design {label}: the plant has a pole at 0, its deflections cannot be integrated") from None
    values = np.linalg.svd(static, compute_uv=False)
    if values[-1] <= 1e-12 * values[0]:
        raise InputError(f"design {label} is not stabilizable: the actuators cannot hold the deflections apart")


def _solved(
    model: LinearModel,
    weights: WeightSet,
    label: str,
    cost: tuple[np.ndarray, np.ndarray],
    stabilizable: LinearModel | None = None,
) -> LqrDesign:
    """Solve on ``model``; the stabilizability test runs on ``stabilizable`` (``model`` itself by default)."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)  # numpy's overflows and scipy's LinAlgWarning among them
        try:
            return _lqr_gain(model, weights, label, cost, stabilizable or model)
        except RuntimeWarning as warning:  # a cost the solver cannot weigh: one line, not a page of warnings
            raise InputError(
                f"design {label} has no reliable LQR solution: {str(warning).splitlines()[0]} (weights too far "
                "apart or too large?)"
            ) from None


def _lqr_gain(
    model: LinearModel,
    weights: WeightSet,
    label: str,
    cost: tuple[np.ndarray, np.ndarray],
    stabilizable: LinearModel,
) -> LqrDesign:
    A, B = model.A, model.B
    mode = _uncontrollable_mode(stabilizable.A, stabilizable.B)
    if mode is not None:
        raise InputError(f"design {label} is not stabilizable: mode {mode:.4g} 1/s cannot be controlled")
    c_matrix, d_matrix = cost
    Q, N, R = c_matrix.T @ c_matrix, c_matrix.T @ d_matrix, d_matrix.T @ d_matrix
    import control as ct  # on first use: python-control's import takes ~1 s (scipy.signal, matplotlib)

    try:
        gain, riccati, poles = ct.lqr(A, B, Q, R, N)
    except (ValueError, np.linalg.LinAlgError, ct.ControlArgument) as error:
        raise InputError(f"design {label} has no stabilizing LQR solution: {str(error).splitlines()[0]}") from None
    gain, riccati, poles = np.asarray(gain), np.asarray(riccati), np.asarray(poles)
    worst = poles[np.argmax(poles.real)]
    if not np.all(np.isfinite(gain)) or worst.real >= STABILITY_MARGIN:
        raise InputError(
            f"design {label} does not stabilize the truck: closed-loop eigenvalue {complex(worst):.4g} 1/s "
            "(a mode the cost does not see; give the states positive weights)"
        )
    return LqrDesign(model, weights, gain, riccati, Q, N, R, poles)


# --------------------------------------------------------------------------------------- integral action (LQI)


def _deflection_states(model: LinearModel) -> list[int]:
    """Indices of the suspension deflections in the model's state: x1 (quarter car); x1 and x5 (half car)."""
    return [0] if model.approach == "quarter" else [0, 4]


def default_integral_weights(weights: WeightSet) -> tuple[float, float]:
    """The default weights of the integrated front and rear deflections: each deflection's state weight × ω_i².

    ω_i = ``INTEGRAL_BANDWIDTH`` = 1 rad/s. In the cost, the deflection x costs ρ·x² and its integral ξ costs
    w·ξ²; at frequency ω, ξ = x/ω, so w = ρ·ω_i² weighs the integral as much as the deflection at ω_i and more
    below it. The thesis's weights keep their scale (ride quality 0.4, road holding 1.6, heavily road holding 160
    on the deflections, all relative to the acceleration's 1), so the integral action takes the same share of
    each cost. Measured on the driving plant at 18 t (half car): the integrators' closed-loop poles lie at
    −0.80 and −0.93 1/s (ride quality), −1.00 and −1.00 1/s (road holding, heavily road holding): the truck levels
    a steady load to 5 % in about 3 s, slower than the body's closed-loop modes, which the integrators move
    little (ride quality: −0.63 ± 0.57j and −1.03 ± 1.00j 1/s without, −0.58 ± 0.76j and −0.96 ± 1.13j with).
    A tenth of the weight (ω_i ≈ 0.3 rad/s) levels in ~10 s; ten times it (3 rad/s) pulls the integrators into the
    body's modes.
    """
    omega2 = INTEGRAL_BANDWIDTH**2
    if weights.approach == "quarter":
        return weights.states[0] * omega2, weights.states[0] * omega2
    return weights.states[0] * omega2, weights.states[4] * omega2


def check_integral_weights(
    integral: tuple[float, float] | list[float], source: str = "integral weights"
) -> tuple[float, float]:
    """The two integral weights as floats; InputError unless each is a finite number > 0."""
    values = tuple(integral)
    if len(values) != 2:
        raise InputError(f"{source} must be two numbers (front, rear), got {integral!r}")
    for value in values:
        if not is_finite_number(value) or value <= 0:
            raise InputError(
                f"{source} must be finite numbers > 0 (an unweighed integrator is never stabilized), got {value!r}"
            )
    return float(values[0]), float(values[1])


def integral_model(model: LinearModel) -> LinearModel:
    """``model`` with the integrated suspension deflections as extra states: ξ̇ = x1 (and ξ̇_r = x5)."""
    deflections = _deflection_states(model)
    n, k = model.A.shape[0], len(deflections)
    selection = np.zeros((k, n))
    selection[range(k), deflections] = 1.0
    system = model.system
    a_matrix = np.block([[np.asarray(system.A), np.zeros((n, k))], [selection, np.zeros((k, k))]])
    b_matrix = np.vstack([np.asarray(system.B), np.zeros((k, system.ninputs))])
    c_matrix = np.block([[np.asarray(system.C), np.zeros((system.noutputs, k))], [np.zeros((k, n)), np.eye(k)]])
    d_matrix = np.vstack([np.asarray(system.D), np.zeros((k, system.ninputs))])
    names = [f"integral_{system.state_labels[i]}" for i in deflections]
    import control as ct

    augmented = ct.ss(
        a_matrix,
        b_matrix,
        c_matrix,
        d_matrix,
        states=[*system.state_labels, *names],
        inputs=list(system.input_labels),
        outputs=[*system.output_labels, *names],
        name=f"{system.name}_integral",
    )
    return LinearModel(
        model.approach, model.variant, model.truck, augmented, model.n_controls, model.axle, model.plant, model.speed
    )


def lqi_gain(model: LinearModel, weights: WeightSet, integral: tuple[float, float]) -> LqrDesign:
    """LQR with integral action on the suspension deflections: ``control.lqr`` on the augmented system.

    The cost is :func:`cost_output`'s with √w·ξ appended for each integrated deflection ξ (``integral`` =
    (front, rear) weights; a quarter car takes its own axle's). The design's gain is [G, G_i] on [x; ξ],
    u = −G·x − G_i·ξ.

    What the loop must do (the design does not): integrate each suspension deflection about static equilibrium,
    ξ_{k+1} = ξ_k + dt·x_k; and stop integrating while the actuator saturates (conditional integration: hold ξ
    whenever the force limit or the power limit clips that actuator's command and the deflection would drive the
    command further into the limit), so that the integrator does not wind up over a long bump or a grade the
    actuator cannot hold and overshoot once it comes back. ξ starts at the value that gives the actuators'
    static force at the start (0 at static equilibrium on a level road). Where the gains change while the truck
    drives (a new cargo estimate, :class:`GainSchedule`), carry the integrators' force over: ξ_new =
    G_i,new⁻¹·G_i,old·ξ, so that the actuators' force does not jump.

    Measured on the complex model's linearisation about levelled cruise at 20 m/s, integrators appended
    (:meth:`mjsusp.sim.linearise.Linearisation.closed_loop`), default integral weights, driving plant, gains designed
    at 18 t and applied at every cargo 0…18 t in steps of 1.5 t: the slowest closed-loop pole lies at −0.11 1/s
    or faster (half car: ride quality −0.39, road holding −0.55, heavily road holding −0.91, ride quality pitch
    −0.13; quarter car: −0.11, −0.19, −0.68), and with the gains scheduled on cargo (:func:`gain_schedule`) at
    −0.14 1/s or faster.
    """
    label = f"{weights.name} with integral action on the {model.approach} car" + (
        f" ({model.axle})" if model.axle else ""
    )
    front, rear = check_integral_weights(integral)
    augmented = integral_model(model)
    c_matrix, d_matrix = cost_output(model, weights)
    if model.approach == "quarter":
        integral_weights = [front if model.axle == "front" else rear]
    else:
        integral_weights = [front, rear]
    k = len(integral_weights)
    c_augmented = np.block(
        [
            [c_matrix, np.zeros((c_matrix.shape[0], k))],
            [np.zeros((k, c_matrix.shape[1])), np.diag(np.sqrt(integral_weights))],
        ]
    )
    d_augmented = np.vstack([d_matrix, np.zeros((k, d_matrix.shape[1]))])
    _integrators_controllable(model, label)
    return _solved(augmented, weights, label, (c_augmented, d_augmented), stabilizable=model)


@dataclass(frozen=True, eq=False)
class Gains:
    """The gains of one controller design at one design cargo mass, u = −G·x (− G_i·ξ with integral action).

    ``front`` and ``rear`` are the rows of G: 4 entries each in the quarter car's state order (eq 5-9), or
    8 each in the half car's (eq 6-23). ``designs`` holds the LQR solutions (front and rear for the quarter
    approach, one for the half). ``integral`` is G_i (2 × 2) on the integrated front and rear deflections
    ξ = (∫x1 dt, ∫x5 dt), or None without integral action (diagonal for the quarter approach: each corner
    integrates its own deflection). ``plant`` and ``speed`` say which plant the gains were designed on.
    """

    approach: str
    weights: str
    cargo: float
    variant: str
    front: np.ndarray
    rear: np.ndarray
    designs: tuple[LqrDesign, ...]
    plant: str = DEFAULT_PLANT
    integral: np.ndarray | None = None
    speed: float = 0.0

    def on_half_car_state(self, truck: LoadedTruck) -> np.ndarray:
        """The 2×8 gain on the half-car state of ``truck`` (the truck the controller is applied to)."""
        if self.approach == "half":
            return np.vstack([self.front, self.rear])
        return quarter_pair_on_half_car_state(self.front, self.rear, truck)

    def integral_gain(self) -> np.ndarray:
        """G_i (2 × 2) on the integrated front and rear deflections; zeros without integral action."""
        return np.zeros((2, 2)) if self.integral is None else self.integral.copy()

    def as_dict(self) -> dict:
        """The ``mjsusp gains --json`` record (``plant`` and ``integral`` only where they are not the default)."""
        record = {
            "approach": self.approach,
            "weights": self.weights,
            "cargo": self.cargo,
            "variant": self.variant,
            "front": self.front.tolist(),
            "rear": self.rear.tolist(),
        }
        if self.plant != DEFAULT_PLANT:
            record["plant"] = self.plant
            record["speed"] = self.speed
        if self.integral is not None:
            record["integral"] = self.integral.tolist()
        return record


def design_gains(
    approach: str,
    weights: str | WeightSet,
    cargo: float,
    variant: str = "physical",
    vehicle: Vehicle | None = None,
    *,
    plant: str = DEFAULT_PLANT,
    integral: bool | tuple[float, float] | None = None,
    speed: float = defaults.SPEED,
) -> Gains:
    """LQR gains of ``approach`` (``"quarter"`` or ``"half"``) with a weight set, designed at ``cargo`` kg.

    Parameters
    ----------
    approach : str
        ``"quarter"``: one quarter-car controller per axle (Chapter 5); ``"half"``: one half-car
        controller (Chapter 6).
    weights : str or WeightSet
        A weight-set name (``ride_quality``, ``road_holding``, ``heavily_road_holding``,
        ``ride_quality_pitch``) or a WeightSet of one's own.
    cargo : float
        Design cargo mass, kg.
    variant : str
        ``"physical"`` (default) or ``"thesis"`` (reproduces the printed tables).
    vehicle : Vehicle, optional
        The truck; the thesis's by default.
    plant : str
        ``"standard"`` (default: the thesis's models) or ``"driving"`` (the truck as the complex model drives it,
        :func:`mjsusp.design.linear.driving_half_car_matrices`).
    integral : bool or (float, float), optional
        Integral action on the suspension deflections (:func:`lqi_gain`): True for
        :func:`default_integral_weights`, or the front and rear weights; None or False for none.
    speed : float
        The speed the driving plant is linearised at, m/s.
    """
    weight_values = weights if isinstance(weights, WeightSet) else weight_set(approach, weights)
    if weight_values.approach != approach:
        raise InputError(f"weights {weight_values.name!r} are for the {weight_values.approach} car, not {approach}")
    if integral is True:
        integral = default_integral_weights(weight_values)
    elif integral is False:
        integral = None
    truck = (vehicle or Vehicle()).loaded(cargo)

    def solve(model: LinearModel) -> LqrDesign:
        return lqr_gain(model, weight_values) if integral is None else lqi_gain(model, weight_values, integral)

    integral_gain = None
    if approach == "quarter":
        designs = tuple(solve(quarter_car(truck, axle, variant, plant, speed)) for axle in ("front", "rear"))
        front, rear = designs[0].gain[0, :4], designs[1].gain[0, :4]
        if integral is not None:
            integral_gain = np.diag([designs[0].gain[0, 4], designs[1].gain[0, 4]])
    else:
        design = solve(half_car(truck, variant, plant, speed))
        designs = (design,)
        front, rear = design.gain[:, :8]
        if integral is not None:
            integral_gain = design.gain[:, 8:].copy()
    speed_used = float(speed) if plant != DEFAULT_PLANT else 0.0
    return Gains(
        approach,
        weight_values.name,
        float(cargo),
        variant,
        front.copy(),
        rear.copy(),
        designs,
        plant,
        integral_gain,
        speed_used,
    )


# ------------------------------------------------------------------------------------------ cargo scheduling


@dataclass(frozen=True, eq=False)
class GainSchedule:
    """Gains designed at a grid of cargo masses, interpolated at the cargo the truck carries.

    Build it with :func:`gain_schedule`; :meth:`at` gives the gains at a cargo mass, which the loop may take from
    :func:`estimate_cargo` (the static deflections at rest before the truck drives off).
    """

    cargos: tuple[float, ...]
    gains: tuple[Gains, ...]

    def rows(self, cargo: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The rows of G (front, rear) and G_i (2 × 2), each linear in cargo between the grid's neighbours.

        Outside the grid the end's gains hold.
        """
        cargos = np.asarray(self.cargos)
        if not (isinstance(cargo, (int, float)) and math.isfinite(cargo)):
            raise InputError(f"cargo mass must be a finite number of kg, got {cargo!r}")
        if cargo <= cargos[0]:
            upper = lower = 0
            share = 0.0
        elif cargo >= cargos[-1]:
            upper = lower = len(cargos) - 1
            share = 0.0
        else:
            upper = int(np.searchsorted(cargos, cargo, side="right"))
            lower = upper - 1
            share = (cargo - cargos[lower]) / (cargos[upper] - cargos[lower])
        low, high = self.gains[lower], self.gains[upper]

        def mix(x: np.ndarray, y: np.ndarray) -> np.ndarray:
            return (1.0 - share) * x + share * y

        return mix(low.front, high.front), mix(low.rear, high.rear), mix(low.integral_gain(), high.integral_gain())

    def at(self, truck: LoadedTruck) -> tuple[np.ndarray, np.ndarray]:
        """G (2 × 8, on the half-car state of ``truck``) and G_i (2 × 2) at ``truck``'s cargo."""
        front, rear, integral = self.rows(truck.cargo_mass)
        approach = self.gains[0].approach
        if approach == "half":
            return np.vstack([front, rear]), integral
        return quarter_pair_on_half_car_state(front, rear, truck), integral


def gain_schedule(
    approach: str,
    weights: str | WeightSet,
    variant: str = "physical",
    vehicle: Vehicle | None = None,
    *,
    plant: str = DEFAULT_PLANT,
    integral: bool | tuple[float, float] | None = None,
    speed: float = defaults.SPEED,
    cargos: tuple[float, ...] = SCHEDULE_CARGOS,
) -> GainSchedule:
    """:func:`design_gains` at each of ``cargos`` (kg, increasing), as a :class:`GainSchedule`."""
    grid = tuple(float(c) for c in cargos)
    if len(grid) < 1 or any(b <= a for a, b in zip(grid, grid[1:])):
        raise InputError(f"a gain schedule's cargo masses must increase, got {list(cargos)!r}")
    vehicle = vehicle or Vehicle()
    gains = tuple(
        design_gains(approach, weights, c, variant, vehicle, plant=plant, integral=integral, speed=speed) for c in grid
    )
    return GainSchedule(grid, gains)


def estimate_cargo(deflections: tuple[float, float] | np.ndarray, vehicle: Vehicle | None = None) -> float:
    """The cargo mass the truck carries, kg, from its static suspension deflections at rest (load sensing).

    ``deflections`` are the front and rear suspension deflections at rest, m, measured from the empty truck's
    static rest and positive in extension as everywhere (so negative when loaded). The springs' forces are
    the axle loads of the sprung mass: ks·(s0 − e) with s0 = Ms_axle(0)·g/ks the empty truck's static
    compression, so Ms = Σ ks·(s0 − e)/g and the cargo is Ms less the empty body's mass. (The share on the front
    axle also gives the CG, b = l·F_f/ΣF, and from it a second estimate M0·(b0 − b)/(b − X1); the sum is the
    better conditioned, since b − X1 is small for a full truck.) The result is held within 0…``cargo.max_mass``.
    """
    vehicle = vehicle or Vehicle()
    values = np.asarray(deflections, dtype=float)
    if values.shape != (2,) or not np.all(np.isfinite(values)):
        raise InputError(f"deflections must be two finite numbers of m (front, rear), got {deflections!r}")
    empty = vehicle.loaded(0.0)
    forces = [
        empty.sprung_mass_front * GRAVITY - vehicle.front.suspension_stiffness * values[0],
        empty.sprung_mass_rear * GRAVITY - vehicle.rear.suspension_stiffness * values[1],
    ]
    cargo = sum(forces) / GRAVITY - vehicle.body.sprung_mass
    return float(min(max(cargo, 0.0), vehicle.cargo.max_mass))
