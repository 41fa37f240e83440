"""Whether a state-feedback law holds the truck up in pitch once its CG stands above the hubs: the linear half car
with the weight's overturning stiffness, and (integral action) the driving plant with its integrators."""

from __future__ import annotations

import numpy as np

from mjsusp.core import defaults
from mjsusp.design.linear import driving_half_car_matrices, half_car_matrices
from mjsusp.model.vehicle import GRAVITY, LoadedTruck


def pitch_stability(
    truck: LoadedTruck, gain: np.ndarray, integral_gain: np.ndarray | None = None, speed: float = defaults.SPEED
) -> dict[str, float | bool]:
    """Whether u = −G·x (− G_i·ξ) holds the truck up in pitch once its CG stands ``cg_above_hubs`` above the hubs.

    The linear half car has no heights. With the CG h above the hubs, the weight adds an overturning pitch
    stiffness −h·Ms·g (θ ≈ (x1 + x3 − x5 − x7)/l). Passive springs dwarf it (3.9 MN m/rad against 0.04–0.15),
    but an LQR that cancels the springs may not: ride-quality gains leave about 0.1 MN m/rad. With integral action
    (``integral_gain``, a levelled design) the judgement is the driving plant's at ``speed`` m/s
    (:func:`mjsusp.design.linear.driving_half_car_matrices`: the overturning and the cruise's load transfer, its modes
    within 2 % of the complex model's) with both integrators appended; ``pitch_stiffness`` is then the
    proportional part's, which holds the truck until the integrators have levelled it (theirs is unbounded).

    Returns
    -------
    dict
        ``pitch_stiffness`` (closed loop, static, without gravity, N m/rad), ``overturning_stiffness``
        (h·Ms·g, N m/rad), ``max_real_part`` (of the closed loop with gravity, 1/s) and ``stable``.
    """
    a_matrix, b_matrix, _ = half_car_matrices(truck)
    closed = a_matrix - b_matrix @ gain
    moment = np.zeros(8)
    moment[1] = 1.0 / truck.pitch_inertia
    response = -np.linalg.solve(closed, moment)
    lean = np.array([1.0, 0.0, 1.0, 0.0, -1.0, 0.0, -1.0, 0.0]) / truck.wheelbase  # θ from the deflections
    overturning = truck.vehicle.body.cg_above_hubs * truck.sprung_mass * GRAVITY
    if integral_gain is None:
        with_gravity = closed.copy()
        with_gravity[1] += overturning / truck.pitch_inertia * lean
    else:
        a_driving, b_driving, _ = driving_half_car_matrices(truck, speed)
        with_gravity = augmented_plant(a_driving, b_driving, gain, integral_gain)
    max_real = float(np.max(np.linalg.eigvals(with_gravity).real))
    return {
        "pitch_stiffness": float(1.0 / (lean @ response)),
        "overturning_stiffness": overturning,
        "max_real_part": max_real,
        "stable": max_real < 0.0,
    }


def augmented_plant(
    model_a: np.ndarray, model_b: np.ndarray, gain: np.ndarray, integral_gain: np.ndarray | None = None
) -> np.ndarray:
    """The continuous closed loop A − B·G of a half-car plant, with [A 0; E 0] integrators under G_i appended."""
    closed = model_a - model_b @ gain
    if integral_gain is None:
        return closed
    selection = np.zeros((2, model_a.shape[0]))
    selection[0, 0] = selection[1, 4] = 1.0
    return np.block([[closed, -model_b @ integral_gain], [selection, np.zeros((2, 2))]])
