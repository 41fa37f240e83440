"""Optimal preview control: feedforward on the road ahead from the design's own Riccati solution.

The road's velocity under the front wheel is a shift register of samples ``sample`` m long (Ts = ``sample`` /
``speed`` s at the design speed): a road sensor sees it ``distance`` m ahead of the front axle, the front wheel
meets it, and the rear wheel meets the same road one wheelbase later (Hać and Youn's wheelbase preview). With the
road known over the register and unknown (zero-mean) beyond it, the optimal control is the design's own feedback
plus a feedforward on the register (Tomizuka): u = −G·x − Σ_i K_i·w_i, w_i the front road's mean velocity over
sample i (i = 0: the one the front wheel is about to meet), and

    K_i = R⁻¹·Bᵀ·Σ_m ∫_{(i+n_m)Ts}^{(i+n_m+1)Ts} e^{A_cᵀτ} dτ · P·L_m             (terms with i + n_m ≥ 0)

where P is the design's Riccati solution, A_c = A − B·G its closed loop, L_m the road input of wheel m and n_m its
delay in samples (0 front, n_L = wheelbase / sample rear). This is the certainty-equivalent solution that the
Riccati equation of the plant augmented with the register gives; it is taken from the continuous-time solution
because the law runs at the physics step, not at Ts: the feedback is then exactly the design's without preview,
and the register only discretises the preview integral. The discrete-time statement (the plant sampled at Ts,
python-control's ``dlqr``, :func:`register_gains`) converges to it as Ts → 0 and, at Ts, equals the Riccati
solution of the augmented plant (:func:`augmented_feedforward`); both are kept as its checks. At the default
Ts = 5 ms the discrete-time feedback would differ from the loop's by 22 % (ride quality, 9 t): a design held over
Ts, not the one the loop runs.

The feedforward is applied on the road's heights at the register's points, h_j at j·sample from the front axle
(j = −n_L … n_P, n_P = distance / sample):

    u_ff = Σ_j F_j·h_j,   F_j = (K_j − K_{j−1}) / Ts                  (w_i = (h_{i+1} − h_i) / Ts)

so that Σ_j F_j = 0: a road's height itself moves no actuator, only its shape does. ``sample`` is rounded so that
the wheelbase is a whole number of samples, and ``distance`` to whole samples of it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mjsusp.core.errors import InputError, is_finite_number, shown
from mjsusp.design.lqr import LqrDesign

#: m: the previewed distance the design files take at most (2 s at 40 m/s)
MAX_DISTANCE = 80.0
#: m: the spacing of previewed points a design may ask for (1 cm … 1 m)
SAMPLE_RANGE = (0.01, 1.0)
#: m: the sensor noise a design may ask for, RMS (0 … 0.1 m: a tenth of a metre is no sensor at all)
MAX_NOISE = 0.1
#: m/s: the design speeds a preview design may take
SPEED_RANGE = (1.0, 40.0)


@dataclass(frozen=True)
class PreviewSettings:
    """A design's ``[preview]`` keys.

    Attributes
    ----------
    distance : float
        m ahead of the front axle that the road sensor sees; 0: wheelbase preview only (the rear axle's road is
        the front's, one wheelbase later).
    sample : float
        m between previewed road points (rounded to a whole number of them a wheelbase).
    noise : float
        m RMS of the sensor's height error (seeded by the run's seed).
    speed : float
        The design speed, m/s: the sample time of the design is ``sample`` / ``speed``.
    """

    distance: float = 0.0
    sample: float = 0.1
    noise: float = 0.0
    speed: float = 20.0

    def __post_init__(self) -> None:
        checks = (
            ("distance", self.distance, 0.0, MAX_DISTANCE),
            ("sample", self.sample, *SAMPLE_RANGE),
            ("noise", self.noise, 0.0, MAX_NOISE),
            ("speed", self.speed, *SPEED_RANGE),
        )
        for key, value, low, high in checks:
            if not is_finite_number(value) or isinstance(value, bool):
                raise InputError(f"preview.{key} must be a number, got {value!r}")
            if not low <= value <= high:
                raise InputError(f"preview.{key} = {shown(value)} is outside {low:g}..{high:g}")

    @property
    def time(self) -> float:
        """The preview time ahead of the front axle at the design speed, s."""
        return self.distance / self.speed


@dataclass(frozen=True, eq=False)
class PreviewRegister:
    """Where the register's points lie and the feedforward on their heights.

    Attributes
    ----------
    offsets : numpy.ndarray
        (M,) each point's distance ahead of the front axle, m (negative: behind it, down to the rear axle).
    feedforward : numpy.ndarray
        (2, M) F of u_ff = F·h on the points' heights (N/m; front and rear actuator).
    sample : float
        The points' spacing, m (a whole number of them a wheelbase).
    sample_time : float
        The design's sample time Ts, s.
    distance : float
        The previewed distance ahead of the front axle, m (whole samples).
    """

    offsets: np.ndarray
    feedforward: np.ndarray
    sample: float
    sample_time: float
    distance: float


def _expm(matrix: np.ndarray) -> np.ndarray:
    import scipy.linalg  # on first use: a design without preview needs none of it

    return scipy.linalg.expm(matrix)


def register_points(settings: PreviewSettings, wheelbase: float) -> tuple[float, int, int]:
    """The sample actually used (m), the wheelbase's samples n_L and the previewed samples n_P."""
    n_wheelbase = max(1, round(wheelbase / settings.sample))
    sample = wheelbase / n_wheelbase
    return sample, n_wheelbase, round(settings.distance / sample)


def sampled_plant(A: np.ndarray, B: np.ndarray, L: np.ndarray, Ts: float) -> tuple[np.ndarray, ...]:
    """A_d, B_d, E_d of ẋ = A·x + B·u + L·w with u and w held over each sample of Ts s (zero-order hold)."""
    n, m, r = A.shape[0], B.shape[1], L.shape[1]
    block = np.zeros((n + m + r, n + m + r))
    block[:n, :n], block[:n, n : n + m], block[:n, n + m :] = A, B, L
    phi = _expm(block * Ts)
    return phi[:n, :n], phi[:n, n : n + m], phi[:n, n + m :]


def sampled_cost(A: np.ndarray, B: np.ndarray, Q: np.ndarray, N: np.ndarray, R: np.ndarray, Ts: float) -> tuple:
    """Q_d, N_d, R_d: ∫₀^Ts (xᵀQx + 2xᵀNu + uᵀRu) dt over a sample with u held, as a quadratic form of x_k and u_k
    (Van Loan's block exponential)."""
    n, m = B.shape
    F = np.zeros((n + m, n + m))
    F[:n, :n], F[:n, n:] = A, B
    weight = np.block([[Q, N], [N.T, R]])
    block = np.zeros((2 * (n + m), 2 * (n + m)))
    block[: n + m, : n + m], block[: n + m, n + m :], block[n + m :, n + m :] = -F.T, weight, F
    phi = _expm(block * Ts)
    W = phi[n + m :, n + m :].T @ phi[: n + m, n + m :]
    W = 0.5 * (W + W.T)
    return W[:n, :n], W[:n, n:], W[n:, n:]


def discrete_design(design: LqrDesign, Ts: float) -> dict[str, np.ndarray]:
    """The sampled plant and cost of ``design`` at ``Ts`` s and their discrete-time LQR (python-control's ``dlqr``):
    A, B, E (the road velocities' input), K, P, S = R + BᵀPB and A_c = A − B·K."""
    import control as ct  # on first use: python-control's import takes ~1 s

    model = design.model
    A, B, E = sampled_plant(model.A, model.B, model.L, Ts)
    Q, N, R = sampled_cost(model.A, model.B, design.Q, design.N, design.R, Ts)
    K, P, _ = ct.dlqr(A, B, Q, R, N)
    K, P = np.asarray(K), np.asarray(P)
    return {"A": A, "B": B, "E": E, "Q": Q, "N": N, "R": R, "K": K, "P": P, "S": R + B.T @ P @ B, "A_c": A - B @ K}


def register_gains(discrete: dict[str, np.ndarray], delays: tuple[int, ...], first: int, last: int) -> np.ndarray:
    """K_i (controls × registers i = ``first`` … ``last``) on the front road's velocity w_{k+i}; road input m of the
    plant meets it ``delays[m]`` samples after the front wheel (the module's docstring)."""
    A_c, P, E, B, S = discrete["A_c"], discrete["P"], discrete["E"], discrete["B"], discrete["S"]
    gain = np.linalg.solve(S, B.T)
    gains = np.zeros((B.shape[1], last - first + 1))
    for road, delay in enumerate(delays):
        start = first + delay  # the power of A_cᵀ at the register's first element
        vector = P @ E[:, road]
        if start > 0:
            vector = np.linalg.matrix_power(A_c.T, start) @ vector
        for column in range(gains.shape[1]):
            if start + column >= 0:
                gains[:, column] += gain @ vector
                vector = A_c.T @ vector
    return gains


def continuous_register_gains(
    design: LqrDesign, Ts: float, delays: tuple[int, ...], first: int, last: int
) -> np.ndarray:
    """K_i (controls × registers i = ``first`` … ``last``) on the front road's mean velocity over sample i, from the
    design's continuous-time Riccati solution (the module's docstring); road input m meets the front's road
    ``delays[m]`` samples later."""
    model = design.model
    A_c = model.A - model.B @ design.gain
    n = A_c.shape[0]
    block = np.zeros((2 * n, 2 * n))
    block[:n, :n], block[:n, n:] = A_c.T, np.eye(n)
    phi = _expm(block * Ts)
    shift, integral = phi[:n, :n], phi[:n, n:]  # e^{A_cᵀTs}, ∫₀^Ts e^{A_cᵀτ}dτ
    gain = np.linalg.solve(design.R, model.B.T)
    gains = np.zeros((model.B.shape[1], last - first + 1))
    for road, delay in enumerate(delays):
        start = first + delay
        vector = integral @ design.riccati @ model.L[:, road]
        if start > 0:
            vector = np.linalg.matrix_power(shift, start) @ vector
        for column in range(gains.shape[1]):
            if start + column >= 0:
                gains[:, column] += gain @ vector
                vector = shift @ vector
    return gains


def augmented_feedforward(discrete: dict[str, np.ndarray], delays: tuple[int, ...], first: int, last: int):
    """The same K_i as :func:`register_gains`, from the Riccati solution of the plant augmented with the register
    itself (scipy's ``solve_discrete_are`` on the stacked system): a check for short registers, O(size³)."""
    A, B, E = discrete["A"], discrete["B"], discrete["E"]
    n, m = B.shape
    size = last - first + 1
    # register r_k = (w_{k+first}, …, w_{k+last}); r_{k+1} shifts it and takes a new (unknown, zero-mean) entry
    total = n + size
    A_aug = np.zeros((total, total))
    A_aug[:n, :n] = A
    for road, delay in enumerate(delays):
        position = -delay - first
        if 0 <= position < size:  # else the road meets the wheel unknown: zero-mean, no gain
            A_aug[:n, n + position] += E[:, road]
    A_aug[n:-1, n + 1 :] = np.eye(size - 1)
    B_aug = np.vstack([B, np.zeros((size, m))])
    Q_aug = np.zeros((total, total))
    Q_aug[:n, :n] = discrete["Q"]
    N_aug = np.vstack([discrete["N"], np.zeros((size, m))])
    import scipy.linalg

    P = scipy.linalg.solve_discrete_are(A_aug, B_aug, Q_aug, discrete["R"], s=N_aug)
    K = np.linalg.solve(discrete["R"] + B_aug.T @ P @ B_aug, B_aug.T @ P @ A_aug + N_aug.T)
    return K[:, :n], K[:, n:]


def height_feedforward(gains: np.ndarray, Ts: float) -> np.ndarray:
    """F (controls × points j = first … last + 1) of u_ff = −Σ_i K_i·w_i = F·h, from K_i on w_i = (h_{i+1} − h_i)/Ts,
    i = first … last: F_j = (K_j − K_{j−1}) / Ts with K zero outside."""
    padded = np.pad(gains, ((0, 0), (1, 1)))
    return (padded[:, 1:] - padded[:, :-1]) / Ts


def preview_register(
    designs: tuple[LqrDesign, ...], approach: str, settings: PreviewSettings, wheelbase: float
) -> PreviewRegister:
    """The register's points and the feedforward on their heights, for the half car's design (``approach`` half,
    one design: its road inputs front and rear) or the quarter cars' pair (front then rear, one road input each).

    The known road is the front's from the rear axle (i = −n_L) to the sensor's reach (i = n_P − 1; with
    ``distance`` 0 the front road is known once the front wheel has met it, i ≤ −1).
    """
    sample, n_wheelbase, n_ahead = register_points(settings, wheelbase)
    Ts = sample / settings.speed
    first, last = -n_wheelbase, n_ahead - 1
    gains = np.zeros((2, last - first + 1))
    if approach == "half":
        (design,) = designs
        gains[:] = continuous_register_gains(design, Ts, (0, n_wheelbase), first, last)
    else:
        for row, (design, delay) in enumerate(zip(designs, (0, n_wheelbase))):
            gains[row] = continuous_register_gains(design, Ts, (delay,), first, last)[0]
    feedforward = height_feedforward(gains, Ts)
    offsets = sample * np.arange(first, last + 2)
    return PreviewRegister(offsets, feedforward, sample, Ts, n_ahead * sample)


def preview_summary(register: PreviewRegister, settings: PreviewSettings) -> dict[str, float]:
    """What a run's summary says of its preview: the points, their spacing, the distance and time ahead."""
    return {
        "distance": register.distance,
        "sample": register.sample,
        "points": int(register.offsets.size),
        "time": register.distance / settings.speed,
        "noise": settings.noise,
        "speed": settings.speed,
    }
