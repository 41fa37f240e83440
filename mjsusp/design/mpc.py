"""Model predictive control within the actuators' limits: the condensed quadratic program a plan solves.

A plan at rate r (Ts = 1/r) predicts the plant sampled at Ts (zero-order hold on the forces and the road's velocity,
:func:`mjsusp.design.preview.sampled_plant`) over ``horizon`` = N steps from the state x₀ it starts at, the forces
the sampled LQR's plus the plan's own moves c (the pre-stabilised, or closed-loop, prediction of Rossiter):

    x_{k+1} = A·x_k + B·u_k + E·w_k,   u_k = −K·x_k + c_k,

and minimises the design's own cost sampled at Ts (Van Loan, :func:`mjsusp.design.preview.sampled_cost`) over the
horizon, with the cost-to-go of the sampled LQR as terminal cost (``terminal = "riccati"``: K and P of
python-control's ``dlqr``), plus a penalty ρ·s² on each axle's travel slack s:

    J = Σ_{k<N} (x_kᵀQx_k + 2x_kᵀNu_k + u_kᵀRu_k) + x_NᵀPx_N + ρ·(s_f² + s_r²)

subject to |u_k| ≤ the force limit and the power limit's bound P/|v̂_k| on each actuator (v̂_0 the suspension
velocity measured at the plan's start: exact for the move applied; v̂_k, k ≥ 1, the velocity the last plan
predicted: the power limit linearised about the predicted velocity), and the soft travel limit
|d_k| ≤ travel + s (d the suspension deflection from static; s ≥ 0, one slack an axle for the whole horizon: the
worst excursion is what is penalised).

With ``blocks`` (move blocking) the plan makes M < N moves, c_j held over its block of b_j steps; the stage cost is
still summed over every step, the force and power limits are taken at each move's start and the travel at its
end. A plan made every 1 ms so looks 0.25 s ahead with 18 moves: a short horizon keeps the travel within its
limit only to the horizon's end and hands the rest to the LQR's cost-to-go, which knows no limit (on the custom
road at 18 t, 20 moves of 1 ms chattered against the travel limit at the wheels' hop; ISO D at 18 t cost 19 % more
than the clipped LQR). Because the moves are the LQR's corrections, blocking them costs nothing where no limit
binds: the unconstrained optimum is c = 0 with the road held level, the LQR, for any blocks (open-loop moves
blocked the same way cost 10 % more than the LQR on ISO C empty).

Condensed (the states eliminated), the decision z = (c_0 … c_{M−1}, s_f, s_r) has 2M + 2 entries and the problem
is DAQP's form: min ½zᵀHz + fᵀz, the slacks ≥ 0, and the general rows G·z: the travel's (−∞ ≤ · ≤ g) and the
forces' (−b − U_x·x₀ − U_w·W ≤ · ≤ b − U_x·x₀ − U_w·W, b each move's bound), with f and g affine in x₀ and the
road's velocities W over each move's block:

    f = F_x·x₀ + F_w·W,   g = travel + T_x·x₀ + T_w·W.

With no constraint active, the first move of the plan is the discrete-time LQR of the sampled cost, u₀ = −K·x₀, at
every horizon: :meth:`Plan.unconstrained_gain` checks it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mjsusp.core.errors import InputError, is_finite_number, shown
from mjsusp.design.lqr import LqrDesign
from mjsusp.design.preview import sampled_cost, sampled_plant

#: The keys' ranges: steps a plan looks ahead, the moves it plans (without ``blocks`` a move a step), the plans a
#: second, travel (m from static) and its penalty (1/m², in the cost's units per second of travel beyond the limit
#: squared)
HORIZON_RANGE = (1, 1000)
MAX_MOVES = 100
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
    limit, None for DAQP's own: a plan past it falls back to the clipped LQR) and ``blocks`` (move blocking: the
    steps each planned move is held, first to last, summing to the horizon; None: a move a step), so that a plan
    made every step can look ahead a quarter of a second with a few dozen moves; ``climb``: whether a plan
    without preview takes the road's mean climb as held over the horizon (True) or the road as level (False: the
    plan's unconstrained first move is then the sampled LQR's, at every horizon)."""

    horizon: int = 20
    rate: float = 200.0
    terminal: str = "riccati"
    travel: float = DEFAULT_TRAVEL
    penalty: float = DEFAULT_PENALTY
    iterations: int | None = None
    blocks: tuple[int, ...] | None = None
    climb: bool = True

    def __post_init__(self) -> None:
        if isinstance(self.horizon, bool) or not isinstance(self.horizon, int):
            raise InputError(f"mpc.horizon must be a whole number of steps, got {self.horizon!r}")
        if not HORIZON_RANGE[0] <= self.horizon <= HORIZON_RANGE[1]:
            raise InputError(f"mpc.horizon = {self.horizon} is outside {HORIZON_RANGE[0]}..{HORIZON_RANGE[1]}")
        self._check_blocks()
        if not isinstance(self.climb, bool):
            raise InputError(f"mpc.climb must be true or false, got {self.climb!r}")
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

    def _check_blocks(self) -> None:
        if self.blocks is None:
            if self.horizon > MAX_MOVES:
                raise InputError(
                    f"mpc.horizon = {self.horizon} steps is more than {MAX_MOVES} moves: give mpc.blocks, the steps "
                    "each move is held"
                )
            return
        if isinstance(self.blocks, (str, bytes)) or not isinstance(self.blocks, (list, tuple)):
            raise InputError(f"mpc.blocks must be a list of whole numbers of steps, got {self.blocks!r}")
        blocks = tuple(self.blocks)
        if not 1 <= len(blocks) <= MAX_MOVES:
            raise InputError(f"mpc.blocks has {len(blocks)} moves, expected 1..{MAX_MOVES}")
        for value in blocks:
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise InputError(f"mpc.blocks must be whole numbers of steps ≥ 1, got {value!r}")
        if sum(blocks) != self.horizon:
            raise InputError(f"mpc.blocks sum to {sum(blocks)} steps, not the horizon's {self.horizon}")
        object.__setattr__(self, "blocks", blocks)  # a list from a file: a tuple, so the settings hash

    @property
    def sample_time(self) -> float:
        """Ts = 1/rate, s."""
        return 1.0 / self.rate

    @property
    def moves(self) -> tuple[int, ...]:
        """The steps each planned move is held, first to last (``blocks``, or one step each)."""
        return self.blocks if self.blocks is not None else (1,) * self.horizon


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
    F_x, F_w : (nz, n), (nz, 2M)
        f = F_x·x₀ + F_w·W, W = (w_f,0, w_r,0, w_f,1, …): the road's velocities under the wheels over each move's
        block, m/s (M moves; without blocks M = N, a move a step).
    G : (6M, nz)
        The travel rows (front and rear, +d and −d, at each move's end), then the forces' (front and rear at each
        move's start, in 10 kN: the U_c of u = U_x·x₀ + U_c·C + U_w·W).
    T_x, T_w : (4M, n), (4M, 2M)
        g = travel + T_x·x₀ + T_w·W.
    U_x, U_w : (2M, n), (2M, 2M)
        The forces' rows' other terms (N): each within ±its limit, so −b − U_x·x₀ − U_w·W ≤ U_c·C ≤ b − ….
    V_x, V_u, V_w : (2M, n), (2M, 2M), (2M, 2M)
        The predicted suspension velocities (front, rear at each move's start) = V_x·x₀ + V_u·U + V_w·W, for the
        power limit's bounds of the later moves.
    K, P : (2, n), (n, n)
        The sampled LQR's gain and cost-to-go (the terminal cost).
    horizon, sample_time, travel, blocks : int, float, float, tuple of int
        The steps ahead, Ts (s), the travel limit (m) and the steps each move is held.
    """

    scale: np.ndarray
    H: np.ndarray
    F_x: np.ndarray
    F_w: np.ndarray
    G: np.ndarray
    T_x: np.ndarray
    T_w: np.ndarray
    U_x: np.ndarray
    U_w: np.ndarray
    V_x: np.ndarray
    V_u: np.ndarray
    V_w: np.ndarray
    K: np.ndarray
    P: np.ndarray
    horizon: int
    sample_time: float
    travel: float
    blocks: tuple[int, ...]

    @property
    def moves(self) -> int:
        """M, the moves a plan makes (each held over its block of ``blocks``' steps)."""
        return len(self.blocks)

    @property
    def size(self) -> int:
        """nz, the plan's decision variables."""
        return self.H.shape[0]

    def unconstrained_gain(self) -> np.ndarray:
        """The first move's gain on x₀ with no constraint active (N per unit of each state): −K − [H⁻¹·F_x] of its
        first two rows (c₀), in N."""
        return -self.K - self.scale[:2, None] * np.linalg.solve(self.H, self.F_x)[:2]


def _prediction(A: np.ndarray, B: np.ndarray, E: np.ndarray, blocks: tuple[int, ...]) -> tuple[np.ndarray, ...]:
    """Φ, Γ, Ψ (each step's k = 0 … N: (N+1, n, ·)) of x_k = Φ_k·x₀ + Γ_k·U + Ψ_k·W, move j held over its block's
    steps."""
    n, m, r = A.shape[0], B.shape[1], E.shape[1]
    move_of = np.repeat(np.arange(len(blocks)), blocks)
    steps = move_of.size
    Phi = np.zeros((steps + 1, n, n))
    Gamma = np.zeros((steps + 1, n, len(blocks) * m))
    Psi = np.zeros((steps + 1, n, len(blocks) * r))
    Phi[0] = np.eye(n)
    for k, j in enumerate(move_of):
        Phi[k + 1] = A @ Phi[k]
        Gamma[k + 1] = A @ Gamma[k]
        Psi[k + 1] = A @ Psi[k]
        Gamma[k + 1][:, j * m : (j + 1) * m] += B
        Psi[k + 1][:, j * r : (j + 1) * r] += E
    return Phi, Gamma, Psi


def _block_sums(values: np.ndarray, blocks: tuple[int, ...]) -> np.ndarray:
    """Each block's sum of ``values`` (steps, …) over its steps: (moves, …)."""
    return np.add.reduceat(values, np.cumsum((0, *blocks[:-1])), axis=0)


def condensed_plan(design: LqrDesign, settings: MpcSettings, velocity_rows: np.ndarray) -> Plan:
    """The plan of ``design`` (half car, its model's states; a levelled design's with its integrators) at
    ``settings`` (its moves held over ``settings.moves``' steps); ``velocity_rows`` (2, n): the front and rear
    suspension velocities as rows on the state."""
    import control as ct  # on first use

    if design.model.approach != "half":
        raise InputError("an MPC design plans on the half car (approach half)")
    model, Ts, N, blocks = design.model, settings.sample_time, settings.horizon, settings.moves
    A, B, E = sampled_plant(model.A, model.B, model.L, Ts)
    Q, Nq, R = sampled_cost(model.A, model.B, design.Q, design.N, design.R, Ts)
    K, P, _ = ct.dlqr(A, B, Q, R, Nq)
    K, P = np.asarray(K), np.asarray(P)
    n, m = B.shape
    M = len(blocks)
    # u_k = −K·x_k + c_k: the plant and the stage cost on (x, c)
    closed = A - B @ K
    Qc = Q - Nq @ K - K.T @ Nq.T + K.T @ R @ K
    Nc = Nq - K.T @ R
    Phi, Gamma, Psi = _prediction(closed, B, E, blocks)
    weights = np.concatenate([np.broadcast_to(Qc, (N, n, n)), P[None]])  # the stages' cost, the terminal P
    weighted = np.einsum("kia,kij->kaj", Gamma, weights)  # Γ_kᵀ·Q_k
    cross_x = _block_sums(np.einsum("ij,kia->kja", Nc, Phi[:N]), blocks)  # Σ_block N_cᵀ·Φ_k: (M, m, n)
    cross_w = _block_sums(np.einsum("ij,kia->kja", Nc, Psi[:N]), blocks)
    cross_u = _block_sums(np.einsum("kia,ij->kaj", Gamma[:N], Nc), blocks)  # Σ_block Γ_kᵀ·N_c: (M, Mm, m)
    nz = M * m + 2
    H = np.zeros((nz, nz))
    Huu = np.einsum("kaj,kjb->ab", weighted, Gamma)
    for j, steps in enumerate(blocks):
        columns = slice(j * m, (j + 1) * m)
        Huu[:, columns] += cross_u[j]
        Huu[columns, :] += cross_u[j].T
        Huu[columns, columns] += steps * R
    H[: M * m, : M * m] = 2.0 * Huu
    H[M * m :, M * m :] = 2.0 * settings.penalty * np.eye(2)
    H = 0.5 * (H + H.T)
    F_x = np.zeros((nz, n))
    F_w = np.zeros((nz, M * E.shape[1]))
    F_x[: M * m] = 2.0 * (np.einsum("kaj,kjb->ab", weighted, Phi) + cross_x.reshape(M * m, n))
    F_w[: M * m] = 2.0 * (np.einsum("kaj,kjb->ab", weighted, Psi) + cross_w.reshape(M * m, -1))
    ends = np.cumsum(blocks)
    starts = ends - np.asarray(blocks)
    G = np.zeros((6 * M, nz))  # the travel rows, then the forces'
    T_x = np.zeros((4 * M, n))
    T_w = np.zeros((4 * M, M * E.shape[1]))
    row = 0
    for k in ends:  # at each move's end
        for side, state in enumerate(DEFLECTIONS):
            for sign in (1.0, -1.0):  # sign·d_k − s ≤ travel
                G[row, : M * m] = sign * Gamma[k, state]
                G[row, M * m + side] = -1.0
                T_x[row] = -sign * Phi[k, state]
                T_w[row] = -sign * Psi[k, state]
                row += 1
    U_x = np.zeros((2 * M, n))
    U_w = np.zeros((2 * M, M * E.shape[1]))
    V_x = np.zeros((2 * M, n))
    V_u = np.zeros((2 * M, M * m))
    V_w = np.zeros((2 * M, M * E.shape[1]))
    for j, k in enumerate(starts):  # at each move's start: its force u = U_x·x₀ + U_c·C + U_w·W, the velocities
        force = -K @ Gamma[k]
        force[:, j * m : (j + 1) * m] += np.eye(m)
        G[4 * M + 2 * j : 4 * M + 2 * j + 2, : M * m] = force / FORCE_UNIT
        U_x[2 * j : 2 * j + 2] = -K @ Phi[k]
        U_w[2 * j : 2 * j + 2] = -K @ Psi[k]
        for side in range(2):
            V_x[2 * j + side] = velocity_rows[side] @ Phi[k]
            V_u[2 * j + side] = velocity_rows[side] @ Gamma[k]
            V_w[2 * j + side] = velocity_rows[side] @ Psi[k]
    scale = np.concatenate([np.full(M * m, FORCE_UNIT), np.full(2, SLACK_UNIT)])
    H = scale[:, None] * H * scale[None, :]
    F_x, F_w, G = scale[:, None] * F_x, scale[:, None] * F_w, G * scale[None, :]
    return Plan(scale, H, F_x, F_w, G, T_x, T_w, U_x, U_w, V_x, V_u, V_w, K, P, N, Ts, settings.travel, blocks)


def suspension_velocity_rows(design: LqrDesign) -> np.ndarray:
    """The front and rear suspension velocities (ẋ1, ẋ5: the deflections' rates) as rows on the state x, from the
    model's A (the road's velocity does not enter them)."""
    A = design.model.A
    return np.vstack([A[DEFLECTIONS[0]], A[DEFLECTIONS[1]]])
