"""Model predictive control within the actuators' limits: the condensed quadratic program a plan solves.

A plan at rate r (Ts = 1/r) predicts the plant sampled at Ts (zero-order hold on the forces and the road's velocity,
:func:`mjsusp.design.preview.sampled_plant`) over ``horizon`` steps from the state x₀ it starts at,

    x_{k+1} = A·x_k + B·u_k + E·w_k,

and minimises the design's own cost sampled at Ts (Van Loan, :func:`mjsusp.design.preview.sampled_cost`) over the
horizon, with the cost-to-go of the sampled LQR as terminal cost (``terminal = "riccati"``: P of python-control's
``dlqr``), plus a penalty ρ·s² on each axle's travel slack s:

    J = Σ_{k<N} (x_kᵀQx_k + 2x_kᵀNu_k + u_kᵀRu_k) + x_NᵀPx_N + ρ·(s_f² + s_r²)

subject to |u_k| ≤ the force limit and the power limit's bound P/|v̂_k| on each actuator (v̂_0 the suspension
velocity measured at the plan's start: exact for the move applied; v̂_k, k ≥ 1, the velocity the last plan
predicted: the power limit linearised about the predicted velocity), and the soft travel limit
|d_k| ≤ travel + s (d the suspension deflection from static, k = 1 … N; s ≥ 0, one slack an axle for the whole
horizon: the worst excursion is what is penalised). Condensed (the states eliminated), the decision z = (U, s_f, s_r)
has 2N + 2 entries and the problem is DAQP's form: min ½zᵀHz + fᵀz, lower ≤ z ≤ upper on the bounds and
−∞ ≤ G·z ≤ g on the travel rows, with f and g affine in x₀ and the road's velocities W over the horizon:

    f = F_x·x₀ + F_w·W,   g = travel + T_x·x₀ + T_w·W.

With no constraint active, the first move of the plan is the discrete-time LQR of the sampled cost, u₀ = −K·x₀, at
every horizon (the terminal cost is the infinite horizon's cost-to-go): :meth:`Plan.unconstrained_gain` checks it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mjsusp.core.errors import InputError, is_finite_number, shown
from mjsusp.design.lqr import LqrDesign
from mjsusp.design.preview import sampled_cost, sampled_plant

#: The keys' ranges: steps a plan looks ahead, the plans a second, travel (m from static) and its penalty (1/m²,
#: in the cost's units per second of travel beyond the limit squared)
HORIZON_RANGE = (1, 100)
RATE_RANGE = (10.0, 2000.0)
TRAVEL_RANGE = (0.005, 0.5)
MAX_PENALTY = 1e12
DEFAULT_TRAVEL = 0.1  # m: the bushings' travel from static (the complex model's bump stops)
DEFAULT_PENALTY = 1e4  # weight of the slack²: a centimetre beyond the limit costs 1, a hundred times what a plan's
#: whole horizon costs on ISO C (the cost's rate, about 0.1 a second, over 0.1 s)
#: The decision's units: forces in 10 kN, slacks in cm (N and m would leave H's condition number near 1e17)
FORCE_UNIT, SLACK_UNIT = 1e4, 0.01
#: The deflection states of the half car (eq 6-23: x1 front, x5 rear), the travel limit's
DEFLECTIONS = (0, 4)
TERMINALS = ("riccati",)


@dataclass(frozen=True)
class MpcSettings:
    """A design's ``[mpc]`` keys: ``horizon`` (steps), ``rate`` (plans a second, Hz; the force is held between
    plans), ``terminal`` (the terminal cost: ``"riccati"``, the sampled LQR's cost-to-go), ``travel`` (the soft
    travel limit, m from static), ``penalty`` (ρ of the slack's ρ·s²) and ``iterations`` (the QP solver's iteration
    limit, None for DAQP's own: a plan past it falls back to the clipped LQR)."""

    horizon: int = 20
    rate: float = 200.0
    terminal: str = "riccati"
    travel: float = DEFAULT_TRAVEL
    penalty: float = DEFAULT_PENALTY
    iterations: int | None = None

    def __post_init__(self) -> None:
        if isinstance(self.horizon, bool) or not isinstance(self.horizon, int):
            raise InputError(f"mpc.horizon must be a whole number of steps, got {self.horizon!r}")
        if not HORIZON_RANGE[0] <= self.horizon <= HORIZON_RANGE[1]:
            raise InputError(f"mpc.horizon = {self.horizon} is outside {HORIZON_RANGE[0]}..{HORIZON_RANGE[1]}")
        for key, value, (low, high) in (
            ("rate", self.rate, RATE_RANGE),
            ("travel", self.travel, TRAVEL_RANGE),
            ("penalty", self.penalty, (0.0, MAX_PENALTY)),
        ):
            if isinstance(value, bool) or not is_finite_number(value):
                raise InputError(f"mpc.{key} must be a number, got {value!r}")
            if not low <= value <= high:
                raise InputError(f"mpc.{key} = {shown(value)} is outside {low:g}..{high:g}")
        if self.iterations is not None and (
            isinstance(self.iterations, bool)
            or not isinstance(self.iterations, int)
            or not 1 <= self.iterations <= 10**6
        ):
            raise InputError(f"mpc.iterations must be a whole number in 1..1000000, got {self.iterations!r}")
        if self.terminal not in TERMINALS:
            raise InputError(f"mpc.terminal must be one of {', '.join(TERMINALS)}, got {self.terminal!r}")

    @property
    def sample_time(self) -> float:
        """Ts = 1/rate, s."""
        return 1.0 / self.rate


@dataclass(frozen=True, eq=False)
class Plan:
    """The condensed problem of one design (the module's docstring): z = (u_0 … u_{N−1}, s_f, s_r), each entry in
    the units of ``scale`` (z·scale is in N and m).

    Attributes
    ----------
    scale : (nz,)
        Each decision's unit: ``FORCE_UNIT`` N for a force, ``SLACK_UNIT`` m for a slack.
    H : (nz, nz)
        The Hessian (2× the quadratic form).
    F_x, F_w : (nz, n), (nz, 2N)
        f = F_x·x₀ + F_w·W, W = (w_f,0, w_r,0, w_f,1, …): the road's velocities under the wheels over each step, m/s.
    G : (4N, nz)
        The travel rows: front and rear, +d and −d, each step k = 1 … N.
    T_x, T_w : (4N, n), (4N, 2N)
        g = travel + T_x·x₀ + T_w·W.
    V_x, V_u, V_w : (2N, n), (2N, 2N), (2N, 2N)
        The predicted suspension velocities (front, rear at k = 0 … N−1) = V_x·x₀ + V_u·U + V_w·W, for the power
        limit's bounds of the later moves.
    K, P : (2, n), (n, n)
        The sampled LQR's gain and cost-to-go (the terminal cost).
    horizon, sample_time, travel : int, float, float
    """

    scale: np.ndarray
    H: np.ndarray
    F_x: np.ndarray
    F_w: np.ndarray
    G: np.ndarray
    T_x: np.ndarray
    T_w: np.ndarray
    V_x: np.ndarray
    V_u: np.ndarray
    V_w: np.ndarray
    K: np.ndarray
    P: np.ndarray
    horizon: int
    sample_time: float
    travel: float

    @property
    def size(self) -> int:
        """nz, the plan's decision variables."""
        return self.H.shape[0]

    def unconstrained_gain(self) -> np.ndarray:
        """The first move's gain on x₀ with no constraint active (N per unit of each state): −[H⁻¹·F_x] of its first
        two rows, in N."""
        return -self.scale[:2, None] * np.linalg.solve(self.H, self.F_x)[:2]


def _prediction(A: np.ndarray, B: np.ndarray, E: np.ndarray, horizon: int) -> tuple[np.ndarray, ...]:
    """Φ, Γ, Ψ of the stacked states x_0 … x_N = Φ·x₀ + Γ·U + Ψ·W."""
    n, m, r = A.shape[0], B.shape[1], E.shape[1]
    Phi = np.zeros(((horizon + 1) * n, n))
    Gamma = np.zeros(((horizon + 1) * n, horizon * m))
    Psi = np.zeros(((horizon + 1) * n, horizon * r))
    Phi[:n] = np.eye(n)
    for k in range(1, horizon + 1):
        rows, before = slice(k * n, (k + 1) * n), slice((k - 1) * n, k * n)
        Phi[rows] = A @ Phi[before]
        Gamma[rows] = A @ Gamma[before]
        Psi[rows] = A @ Psi[before]
        Gamma[rows, (k - 1) * m : k * m] = B
        Psi[rows, (k - 1) * r : k * r] = E
    return Phi, Gamma, Psi


def condensed_plan(design: LqrDesign, settings: MpcSettings, velocity_rows: np.ndarray) -> Plan:
    """The plan of ``design`` (half car, its model's states; a levelled design's with its integrators) at
    ``settings``; ``velocity_rows`` (2, n): the front and rear suspension velocities as rows on the state."""
    import control as ct  # on first use

    if design.model.approach != "half":
        raise InputError("an MPC design plans on the half car (approach half)")
    model, Ts, N = design.model, settings.sample_time, settings.horizon
    A, B, E = sampled_plant(model.A, model.B, model.L, Ts)
    Q, Nq, R = sampled_cost(model.A, model.B, design.Q, design.N, design.R, Ts)
    K, P, _ = ct.dlqr(A, B, Q, R, Nq)
    K, P = np.asarray(K), np.asarray(P)
    n, m = B.shape
    Phi, Gamma, Psi = _prediction(A, B, E, N)
    Qbar = np.zeros(((N + 1) * n, (N + 1) * n))
    Nbar = np.zeros(((N + 1) * n, N * m))
    for k in range(N):
        Qbar[k * n : (k + 1) * n, k * n : (k + 1) * n] = Q
        Nbar[k * n : (k + 1) * n, k * m : (k + 1) * m] = Nq
    Qbar[N * n :, N * n :] = P
    Rbar = np.kron(np.eye(N), R)
    cross = Gamma.T @ Qbar + Nbar.T  # (Nm, (N+1)n)
    nz = N * m + 2
    H = np.zeros((nz, nz))
    H[: N * m, : N * m] = 2.0 * (Gamma.T @ Qbar @ Gamma + Gamma.T @ Nbar + Nbar.T @ Gamma + Rbar)
    H[N * m :, N * m :] = 2.0 * settings.penalty * np.eye(2)
    H = 0.5 * (H + H.T)
    F_x = np.zeros((nz, n))
    F_w = np.zeros((nz, N * E.shape[1]))
    F_x[: N * m] = 2.0 * cross @ Phi
    F_w[: N * m] = 2.0 * cross @ Psi
    G = np.zeros((4 * N, nz))
    T_x = np.zeros((4 * N, n))
    T_w = np.zeros((4 * N, N * E.shape[1]))
    row = 0
    for k in range(1, N + 1):
        for side, state in enumerate(DEFLECTIONS):
            index = k * n + state
            for sign in (1.0, -1.0):  # sign·d_k − s ≤ travel
                G[row, : N * m] = sign * Gamma[index]
                G[row, N * m + side] = -1.0
                T_x[row] = -sign * Phi[index]
                T_w[row] = -sign * Psi[index]
                row += 1
    V_x = np.zeros((2 * N, n))
    V_u = np.zeros((2 * N, N * m))
    V_w = np.zeros((2 * N, N * E.shape[1]))
    for k in range(N):
        states = slice(k * n, (k + 1) * n)
        for side in range(2):
            V_x[2 * k + side] = velocity_rows[side] @ Phi[states]
            V_u[2 * k + side] = velocity_rows[side] @ Gamma[states]
            V_w[2 * k + side] = velocity_rows[side] @ Psi[states]
    scale = np.concatenate([np.full(N * m, FORCE_UNIT), np.full(2, SLACK_UNIT)])
    H = scale[:, None] * H * scale[None, :]
    F_x, F_w, G = scale[:, None] * F_x, scale[:, None] * F_w, G * scale[None, :]
    return Plan(scale, H, F_x, F_w, G, T_x, T_w, V_x, V_u, V_w, K, P, N, Ts, settings.travel)


def suspension_velocity_rows(design: LqrDesign) -> np.ndarray:
    """The front and rear suspension velocities (ẋ1, ẋ5: the deflections' rates) as rows on the state x, from the
    model's A (the road's velocity does not enter them)."""
    A = design.model.A
    return np.vstack([A[DEFLECTIONS[0]], A[DEFLECTIONS[1]]])
