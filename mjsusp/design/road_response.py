"""A design's expected quadratic cost on a random road, from the closed loop alone (no simulation).

The half car at constant speed v on one track: the rear wheel's road is the front's one wheelbase later,
ż_rr(t) = ż_rf(t − L/v), and a preview law reads the road's heights at points d_j ahead of the front axle,
h_j(t) = h_f(t + d_j/v). In the frequency domain, with the front road's velocity W(ω) (heights W/(jω)),

    X = (jωI − A + B·G)⁻¹ · [L_f + L_r·e^{−jωL/v} + B·F·e(ω)/(jω)]·W,    U = −G·X + F·e(ω)/(jω)·W,

e_j(ω) = e^{jω·d_j/v}. The cost's mean rate is E[(x; u)ᵀ·M·(x; u)] = ∫ (X; U)ᴴ·M·(X; U) · G_ż(f) df over the road's
one-sided velocity PSD G_ż (m²/s² per Hz). On an ISO 8608 road of waviness 2, G_ż = (2π·n₀)²·G_d(n₀)·v, flat over
the road's band; on any road G_ż(f) = (2πf)²·G_d(f/v)/v. A road given on a grid and interpolated linearly between
its points (the heightfield, the engine's road) has its heights' spectrum multiplied by sinc²(n·Δx): the
velocity PSD by sinc⁴(n·Δx), 0.86 at the ISO band's top (3 cycles/m, 5 cm grid), which the integral includes.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from mjsusp.design.linear import half_car_matrices, quarter_car_matrices
from mjsusp.design.weights import WeightSet
from mjsusp.model.vehicle import LoadedTruck

#: Frequencies of the cost's integral, a log-spaced grid: enough that a wheel-hop resonance (ζ ≈ 0.1 at 10-14 Hz)
#: has some 50 points across its half-power width.
FREQUENCY_POINTS = 6000


def cost_matrix(weights: WeightSet, truck: LoadedTruck) -> np.ndarray:
    """M (10 × 10) of a design's cost (xᵀQx + 2xᵀNu + uᵀRu) on the half-car state x (8, eq 6-23) and the front and
    rear actuator forces u, with the design's weights on ``truck`` as loaded (the physical standard plant).

    The half car's cost output weighs Z̈cg and θ̈ (rows 6 and 2 of A and B) and each state, as
    :func:`mjsusp.design.lqr.cost_output` has it; the quarter cars' is the sum of their two costs, each on its
    corner's state read from the half car's (the mounts' velocities Żcg ± a, b·θ̇ of ``truck``). Built from the
    matrices alone: a run that weighs its cost loads no python-control.
    """
    if weights.approach == "half":
        A, B, _ = half_car_matrices(truck)
        rows = [np.sqrt(w) * np.concatenate([A[i], B[i]]) for w, i in zip(weights.accelerations, (5, 1))]
        z = np.vstack([*rows, np.hstack([np.diag(np.sqrt(weights.states)), np.zeros((8, 2))])])
        return z.T @ z
    M = np.zeros((10, 10))
    a, b = truck.cg_to_front, truck.cg_to_rear
    for corner, (sprung, axle) in enumerate(
        ((truck.sprung_mass_front, truck.front), (truck.sprung_mass_rear, truck.rear))
    ):
        A, B, _ = quarter_car_matrices(sprung, axle)
        rows = np.vstack([np.sqrt(weights.accelerations[0]) * np.concatenate([A[1], B[1]]),
                          np.hstack([np.diag(np.sqrt(weights.states)), np.zeros((4, 1))])])  # fmt: skip
        select = np.zeros((5, 10))  # the corner's [x1, ż_s, x3, x4, u] from the half car's [x; u]
        base = 4 * corner
        select[0, base], select[2, base + 2], select[3, base + 3] = 1.0, 1.0, 1.0
        select[1, 5], select[1, 1] = 1.0, a if corner == 0 else -b
        select[4, 8 + corner] = 1.0
        z = rows @ select
        M += z.T @ z
    return M


def _check_shapes(gain: np.ndarray, feedforward: np.ndarray | None, offsets: np.ndarray | None) -> None:
    if gain.shape != (2, 8):
        raise ValueError(f"the gain must be 2 × 8 on the half-car state, got {gain.shape}")
    if (feedforward is None) != (offsets is None):
        raise ValueError("a feedforward needs its points' offsets, and offsets their feedforward")
    if feedforward is not None and feedforward.shape != (2, np.asarray(offsets).size):
        raise ValueError(f"the feedforward must be 2 × points, got {feedforward.shape}")


def expected_cost(
    truck: LoadedTruck,
    gain: np.ndarray,
    M: np.ndarray,
    speed: float,
    velocity_psd: Callable[[np.ndarray], np.ndarray],
    band: tuple[float, float],
    *,
    feedforward: np.ndarray | None = None,
    offsets: np.ndarray | None = None,
    spacing: float = 0.0,
    wheelbase_delay: bool = True,
) -> float:
    """The mean rate of the cost (x; u)ᵀ·M·(x; u) of u = −G·x (+ F·h at the previewed points) on a random road.

    Parameters
    ----------
    truck : LoadedTruck
        The truck as loaded (the physical half car, :func:`mjsusp.design.linear.half_car_matrices`).
    gain : numpy.ndarray
        G (2 × 8) on the half-car state.
    M : numpy.ndarray
        (10 × 10) on (x, u) (:func:`cost_matrix`).
    speed : float
        m/s.
    velocity_psd : callable
        The road's one-sided velocity PSD under a wheel, m²/s² per Hz, of frequency f (Hz, an array).
    band : (float, float)
        The road's frequency band, Hz (the integral's limits).
    feedforward, offsets : numpy.ndarray, optional
        F (2 × points) on the heights at ``offsets`` m ahead of the front axle (:mod:`mjsusp.design.preview`).
    spacing : float
        The road grid's spacing, m, where the road is interpolated linearly between its points (0: a smooth road).
    wheelbase_delay : bool
        Whether the rear wheel meets the front's road a wheelbase later (False: both at once, a check's case).

    Returns
    -------
    float
        The cost per second of driving (units of M times m²/s²·s… i.e. the cost's own per second).
    """
    gain = np.asarray(gain, dtype=float)
    _check_shapes(gain, feedforward, offsets)
    A, B, L = half_car_matrices(truck)
    f = np.geomspace(band[0], band[1], FREQUENCY_POINTS)
    s = 2j * np.pi * f
    delay = truck.wheelbase / speed if wheelbase_delay else 0.0
    road = L[:, 0][None, :] + L[:, 1][None, :] * np.exp(-s * delay)[:, None]  # (nf, 8) per unit W
    ahead = np.zeros((f.size, 2), dtype=complex)
    if feedforward is not None:
        phases = np.exp(s[:, None] * np.asarray(offsets)[None, :] / speed)  # (nf, points)
        ahead = (phases @ np.asarray(feedforward).T) / s[:, None]  # F·e/(jω): (nf, 2)
        road = road + ahead @ B.T
    closed = A - B @ gain
    system = s[:, None, None] * np.eye(8)[None] - closed[None]
    X = np.linalg.solve(system, road[..., None])[..., 0]
    U = -X @ gain.T + ahead
    xi = np.concatenate([X, U], axis=1)
    density = np.real(np.einsum("fi,ij,fj->f", xi.conj(), M, xi))
    psd = np.asarray(velocity_psd(f), dtype=float)
    if spacing > 0:
        psd = psd * np.sinc(f / speed * spacing) ** 4
    return float(np.trapezoid(density * psd, f))
