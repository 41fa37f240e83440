"""Metrics of a run: the thesis's indices, energies, ISO 2631-1 ride comfort, tire load and working space.

Every metric is a small function of numpy arrays; those marked so take a run (a
:class:`~mjsusp.sim.rollout.RunResult`, anything with a ``column(name)`` method, or a mapping from trace column
names to arrays). Integrals over time use the trapezoid rule on the samples' own times, so rows need not be
uniformly spaced; RMS values, standard deviations and the ISO filter assume uniform rows (the trace's are).

Thesis indices
--------------
* :func:`performance_index` — the LQR cost J as a running integral (eq 5-14 quarter car, eq 6-28 half car).
* :func:`energy_index` — EI = ∫P² dt (eqs 5-36/5-37, 6-45/6-46).
* :func:`ride_indices` — ZI = ∫Z̈cg² dt and TI = ∫θ̈² dt (eqs 6-48/6-49, Table 6.5).
* :func:`damper_energy`, :func:`damper_power` — W_b = b∫V² dt (eq 7-5); c∫V² dt of a semi-active damper whose
  coefficient c(t) varies.
* :func:`actuator_energy`, :func:`net_energy_cost` — the actuator's work and §1.7's net energy cost.

Beyond the thesis
-----------------
* :func:`wk_filter`, :func:`weighted_rms`, :func:`vdv` — ISO 2631-1:1997 frequency weighting Wk (vertical,
  seated), weighted RMS acceleration and vibration dose value.
* :func:`dynamic_tire_load_coefficient`, :func:`suspension_working_space`.
* :func:`run_metrics` — all of the above from one run's trace.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Protocol

import numpy as np
from numpy.typing import ArrayLike
from scipy import integrate

from mjsusp.core.errors import InputError
from mjsusp.design.linear import HALF_CAR_STATES, quarter_car_states
from mjsusp.design.weights import WeightSet, weight_set
from mjsusp.model.iso2631 import (  # noqa: F401 (the Wk weighting is importable from here)
    WK,
    WK_LOWPASS_MIN_RATE,
    FrequencyWeighting,
    wk_filter,
    wk_response,
    wk_sos,
)
from mjsusp.model.vehicle import HORSEPOWER, LoadedTruck

AXLES: tuple[tuple[str, str], ...] = (("front", "f"), ("rear", "r"))
ENERGY_UNITS: dict[str, float] = {"W": 1.0, "hp": HORSEPOWER}  # W per unit of power


class TraceLike(Protocol):
    """Anything that hands out a trace column by name (a RunResult)."""

    def column(self, name: str) -> np.ndarray: ...


TraceSource = TraceLike | Mapping[str, ArrayLike]


# --------------------------------------------------------------------------------------------- helpers


def _columns(source: TraceSource, *names: str) -> list[np.ndarray]:
    """The named columns of a run (``.column``) or of a mapping, as float arrays."""
    if hasattr(source, "column"):
        return [np.asarray(source.column(name), dtype=float) for name in names]
    try:
        return [np.asarray(source[name], dtype=float) for name in names]
    except KeyError as error:
        raise InputError(f"the trace has no column {error.args[0]!r}") from None


def _has_column(source: TraceSource, name: str) -> bool:
    """Whether a run (its ``columns``, or else ``column(name)``) or a mapping has the trace column ``name``."""
    if not hasattr(source, "column"):
        return name in source
    columns = getattr(source, "columns", None)
    if columns is not None:
        return name in columns
    try:
        source.column(name)
    except (KeyError, ValueError, IndexError, InputError):
        return False
    return True


def _integral(values: ArrayLike, t: ArrayLike) -> float:
    """∫ values dt by the trapezoid rule over the samples' times."""
    return float(np.trapezoid(np.asarray(values, dtype=float), np.asarray(t, dtype=float)))


def _running_integral(values: ArrayLike, t: ArrayLike) -> np.ndarray:
    """∫₀ᵗ values dt at every sample (trapezoid rule), 0 at the first."""
    return integrate.cumulative_trapezoid(np.asarray(values, dtype=float), np.asarray(t, dtype=float), initial=0.0)


def _rms(values: ArrayLike) -> float:
    """Root mean square of uniformly spaced samples."""
    values = np.asarray(values, dtype=float)
    return float(np.sqrt(np.mean(values**2)))


def sampling_rate(t: ArrayLike) -> float:
    """Rate of uniformly spaced sample times ``t`` (s), Hz; ValueError if they are not uniform."""
    t = np.asarray(t, dtype=float)
    if t.size < 2:
        raise InputError("need at least two samples to know the sampling rate")
    steps = np.diff(t)
    if steps[0] <= 0 or not np.allclose(steps, steps[0], rtol=1e-6, atol=0.0):
        raise InputError("sample times must be increasing and uniformly spaced")
    return 1.0 / float(steps[0])


def _weights(approach: str, weights: WeightSet | str) -> WeightSet:
    """``weights`` as a WeightSet of ``approach``."""
    values = weights if isinstance(weights, WeightSet) else weight_set(approach, weights)
    if values.approach != approach:
        raise InputError(f"weights {values.name!r} are for the {values.approach} car, not {approach}")
    return values


def _truck_of(result: TraceSource, truck: LoadedTruck | None) -> LoadedTruck:
    """``truck``, or the loaded truck of the run's spec."""
    if truck is not None:
        return truck
    spec = getattr(result, "spec", None)
    if spec is None:
        raise InputError("pass truck= (the run carries no spec to take the truck from)")
    return spec.vehicle.loaded(spec.cargo)


def mount_velocity(zdot_cg: ArrayLike, thetadot: ArrayLike, lever: float) -> np.ndarray:
    """Vertical velocity of the sprung body at ``lever`` m ahead of the CG, Żcg + lever·θ̇, m/s.

    The front mount is at lever = a, the rear at lever = −b (θ positive nose-up; linear in θ, as the
    controllers' quarter-car state).
    """
    return np.asarray(zdot_cg, dtype=float) + lever * np.asarray(thetadot, dtype=float)


# ---------------------------------------------------------------------------------- performance index


def _quadratic_cost(signals: list[np.ndarray], weights: tuple[float, ...]) -> np.ndarray:
    """Σ wᵢ·sᵢ², the integrand of an LQR cost."""
    return sum(w * s**2 for w, s in zip(weights, signals, strict=True))


def performance_index(
    result: TraceSource,
    approach: str,
    weights: WeightSet | str,
    truck: LoadedTruck | None = None,
) -> np.ndarray | dict[str, np.ndarray]:
    """The thesis's performance index J(t), a running integral over the trace's rows.

    Half car (eq 6-28): J = ∫ Z̈cg² + ρ1·θ̈² + Σᵢ ρᵢ·xᵢ² dt over the eq 6-23 state
    (``susp_defl_f, thetadot, tire_defl_f, zdot_uf, susp_defl_r, zdot_cg, tire_defl_r, zdot_ur``).

    Quarter car (eq 5-14), per axle: J = ∫ Z̈s² + ρ1·(Zs − Zus)² + ρ2·Żs² + ρ3·(Zus − Zr)² + ρ4·Żus² dt, with
    Z̈s the mount acceleration (``zddot_sf``/``zddot_sr``) and Żs the mount velocity Żcg + a·θ̇ (front),
    Żcg − b·θ̇ (rear) of the actual truck (:func:`mount_velocity`).

    The index is evaluated on the simulated signals (the measured accelerations), not on the design model's
    cost output, so it is the same for the physical and the thesis variant. The acceleration terms carry the
    weight set's acceleration weights (1 for Z̈s and Z̈cg in every shipped set).

    Parameters
    ----------
    result : RunResult or mapping
        The run (its trace columns, SI units).
    approach : str
        ``"quarter"`` or ``"half"``.
    weights : WeightSet or str
        A weight set of ``approach`` or its name (:func:`mjsusp.design.weights.weight_set`).
    truck : LoadedTruck, optional
        The truck the run carried, for a and b (quarter car only); by default the run's spec's.

    Returns
    -------
    numpy.ndarray or dict
        Half car: J at every row, same length as ``t``, J(0) = 0. Quarter car: ``{"front": J_f, "rear": J_r,
        "total": J_f + J_r}``. Units: the integrand's terms are m²/s⁴ (accelerations) and weighted squares of
        m, rad/s and m/s (the ρ's carry the units that make them commensurate), times s: m²/s³ nominally.
    """
    values = _weights(approach, weights)
    (t,) = _columns(result, "t")
    if approach == "half":
        signals = _columns(result, "zddot_cg", "thetaddot", *HALF_CAR_STATES)
        return _running_integral(_quadratic_cost(signals, (*values.accelerations, *values.states)), t)
    loaded = _truck_of(result, truck)
    zdot_cg, thetadot = _columns(result, "zdot_cg", "thetadot")
    levers = {"front": loaded.cg_to_front, "rear": -loaded.cg_to_rear}
    out: dict[str, np.ndarray] = {}
    for axle, suffix in AXLES:
        deflection, _, tire, wheel = quarter_car_states(axle)  # the second is the mount velocity, not a column
        acceleration, susp, tire_defl, wheel_vel = _columns(result, f"zddot_s{suffix}", deflection, tire, wheel)
        mount = mount_velocity(zdot_cg, thetadot, levers[axle])
        signals = [acceleration, susp, mount, tire_defl, wheel_vel]
        out[axle] = _running_integral(_quadratic_cost(signals, (*values.accelerations, *values.states)), t)
    out["total"] = out["front"] + out["rear"]
    return out


# ----------------------------------------------------------------------------------------- energies


def energy_index(power: ArrayLike, t: ArrayLike, unit: str = "W") -> float:
    """The thesis's energy index EI = ∫P² dt (eqs 5-36/5-37 and 6-45/6-46).

    The thesis computes the power as "this actuator force multiplied by its vertical velocity"; here P is
    the actuator force times the suspension (relative) velocity, the trace's ``act_power_f``/``act_power_r``,
    which is the power the actuator delivers (with the sprung mass's absolute velocity instead, the product
    would include work the road does through the actuator's reaction on the wheel).
    The thesis names the integrand "HorsePower²", and the magnitudes of its Tables 5.4 and 6.3 (EI_R of
    19…317 over 180 s) fit hp²·s, not W²·s; ``unit="hp"`` reproduces that scale.

    Parameters
    ----------
    power : array_like
        Actuator power at the sample times, W.
    t : array_like
        Sample times, s (need not be uniform).
    unit : str
        ``"W"``: result in W²·s; ``"hp"``: the power is first divided by 745.69987 W/hp, result in hp²·s.

    Returns
    -------
    float
        EI, W²·s or hp²·s.
    """
    try:
        scale = ENERGY_UNITS[unit]
    except KeyError:
        raise InputError(f"unit must be one of {', '.join(ENERGY_UNITS)}, got {unit!r}") from None
    return _integral((np.asarray(power, dtype=float) / scale) ** 2, t)


def damper_power(damping: float | ArrayLike, velocity: ArrayLike) -> np.ndarray:
    """Power a linear damper dissipates, b·V², W (≥ 0).

    Parameters
    ----------
    damping : float or array_like
        Damping coefficient b, N·s/m: one value, or a semi-active damper's c at each sample of ``velocity``.
    velocity : array_like
        Suspension (relative) velocity V, m/s.
    """
    return damping * np.asarray(velocity, dtype=float) ** 2


def damper_energy(damping: float | ArrayLike, velocity: ArrayLike, t: ArrayLike) -> float:
    """Energy a linear damper dissipates, W_b = b∫V(t)² dt (eq 7-5), J; ∫c(t)·V(t)² dt for a coefficient c(t).

    Parameters
    ----------
    damping : float or array_like
        Damping coefficient b, N·s/m: one value, or a semi-active damper's c at each sample time.
    velocity : array_like
        Suspension (relative) velocity V at the sample times, m/s.
    t : array_like
        Sample times, s (need not be uniform).
    """
    return _integral(damper_power(damping, velocity), t)


def actuator_energy(power: ArrayLike, t: ArrayLike) -> tuple[float, float]:
    """The work an actuator does, split by sign: (∫max(P, 0) dt, ∫min(P, 0) dt), J.

    The first is the energy the actuator must be supplied (positive), the second the energy it absorbs
    (negative; recoverable only by a regenerative actuator). Their sum is the net work. A sign change between
    two samples is integrated as if it fell on a sample (trapezoid of the clipped samples).

    Parameters
    ----------
    power : array_like
        Actuator power (force × suspension velocity, positive when the actuator does work), W.
    t : array_like
        Sample times, s (need not be uniform).
    """
    power = np.asarray(power, dtype=float)
    return _integral(np.maximum(power, 0.0), t), _integral(np.minimum(power, 0.0), t)


def net_energy_cost(actuator_work: float, damper_energy_active: float, damper_energy_passive: float) -> float:
    """Net energy cost of an active suspension (§1.7), J.

    "Subtracting passive damper power savings from the required actuator power":
    cost = actuator_work − (damper_energy_passive − damper_energy_active).

    Positive: the active suspension needs more energy than it saves in its dampers; negative: it saves more
    than it needs. ``actuator_work`` is what the actuators take from the vehicle: the positive work of
    :func:`actuator_energy` for actuators that cannot regenerate, the net work if they can.

    Parameters
    ----------
    actuator_work : float
        Energy the actuators take, J.
    damper_energy_active, damper_energy_passive : float
        Energy dissipated in the suspension dampers with the active and with the passive suspension, over
        the same road and speed, J.
    """
    return actuator_work - (damper_energy_passive - damper_energy_active)


# ------------------------------------------------------------------------------------------ ride quality


def ride_indices(source: TraceSource) -> tuple[float, float]:
    """The thesis's ride quality indices (ZI, TI) of a run (eqs 6-48/6-49, Table 6.5).

    ZI = ∫Z̈² dt, m²/s³, of the heave acceleration of the CG: eq 6-48 writes Z̈s, but the nomenclature
    defines ZI as "Vertical Acceleration of Vehicle Centre of Gravity Index" and Table 6.5 calls it the
    "Zsddot Index" beside Z̈s = "Heave Acceleration", so Z̈s is Z̈cg (``zddot_cg``).
    TI = ∫θ̈² dt, rad²/s³, of the pitch acceleration (``thetaddot``; "Thetaddot Index").
    Both integrate over the whole run, unweighted; both are 0 on a flat road.

    Parameters
    ----------
    source : RunResult or mapping
        A run, or a mapping with arrays ``t`` (s), ``zddot_cg`` (m/s²) and ``thetaddot`` (rad/s²).
    """
    t, heave, pitch = _columns(source, "t", "zddot_cg", "thetaddot")
    return _integral(heave**2, t), _integral(pitch**2, t)


def weighted_rms(acceleration: ArrayLike, fs: float) -> float:
    """Frequency-weighted RMS acceleration a_w = [(1/T)∫a_w² dt]^½ (ISO 2631-1 eq 1, weighting Wk), m/s².

    Parameters
    ----------
    acceleration : array_like
        Vertical acceleration sampled uniformly at ``fs``, m/s² (unweighted).
    fs : float
        Sampling rate, Hz.
    """
    return _rms(wk_filter(acceleration, fs))


def vdv(acceleration: ArrayLike, fs: float) -> float:
    """Vibration dose value VDV = [∫a_w⁴ dt]^¼ (ISO 2631-1 eq 4, weighting Wk), m/s^1.75.

    Parameters
    ----------
    acceleration : array_like
        Vertical acceleration sampled uniformly at ``fs``, m/s² (unweighted).
    fs : float
        Sampling rate, Hz.
    """
    weighted = wk_filter(acceleration, fs)
    return float(np.trapezoid(weighted**4, dx=1.0 / fs)) ** 0.25


# -------------------------------------------------------------------------------- tire load, travel


def dynamic_tire_load_coefficient(tire_force: ArrayLike, static_load: float) -> float:
    """Dynamic tire load coefficient std(F − F_static)/F_static (dimensionless).

    Parameters
    ----------
    tire_force : array_like
        Total normal force of the tire on the road, uniformly sampled, N.
    static_load : float
        The tire's static load, N (> 0).
    """
    if not static_load > 0:
        raise InputError(f"static load must be positive, got {static_load!r}")
    return float(np.std(np.asarray(tire_force, dtype=float) - static_load)) / static_load


def suspension_working_space(deflection: ArrayLike) -> dict[str, float]:
    """Suspension working space: ``{"peak": max |deflection|, "rms": RMS deflection}``, m.

    Parameters
    ----------
    deflection : array_like
        Suspension deflection about static equilibrium, uniformly sampled, m.
    """
    deflection = np.asarray(deflection, dtype=float)
    return {"peak": float(np.max(np.abs(deflection))), "rms": _rms(deflection)}


# ----------------------------------------------------------------------------------------- one run


def run_metrics(result: TraceSource, truck: LoadedTruck | None = None) -> dict[str, float]:
    """The metrics of one run, from its trace's rows.

    Keys (``_f``/``_r`` front/rear):

    * ``EI_F_hp2s``, ``EI_R_hp2s`` (hp²·s) and ``EI_F_W2s``, ``EI_R_W2s`` (W²·s): :func:`energy_index`;
    * ``damper_energy_f``/``_r`` (J): ∫c·V² dt of the trace's suspension velocity V (:func:`damper_energy`), c the
      passive damping b, or a semi-active run's coefficient at each row where the trace has one (``damping_f``/``_r``);
    * ``actuator_positive_work_f``/``_r``, ``actuator_negative_work_f``/``_r`` (J): :func:`actuator_energy`;
    * ``ZI`` (m²/s³), ``TI`` (rad²/s³): :func:`ride_indices`;
    * ``wk_rms_zddot_cg`` (m/s²) and ``vdv_zddot_cg`` (m/s^1.75): Wk-weighted RMS and VDV of the CG's heave
      acceleration (a ride metric of the body: the trace has no seat);
    * ``dtlc_f``/``_r``: :func:`dynamic_tire_load_coefficient`, static loads ``truck.static_axle_loads``;
    * ``sws_peak_f``/``_r``, ``sws_rms_f``/``_r`` (m): :func:`suspension_working_space`.

    The rows are at the log rate (default 100 Hz, fs = 1/(t[1] − t[0])), so integrals are over those rows,
    not over every physics step (the summary's ``energy`` ledger is: at 100 Hz on the rough road the dampers'
    energies agree with it within 0.5 %, a skyhook run's within about 1 % (each row's c with that row's velocity,
    the applied force at the step's centred velocity: logging faster does not close it), the actuators' net work
    only within about 5 %: use the ledger for energy totals). At fs < 250 Hz the Wk filter leaves out its 100 Hz
    band-limiting low-pass (above or near Nyquist), and at 100 Hz its response above ~15 Hz falls short of the
    standard's (:func:`wk_sos`): log faster (``--log-rate 500`` or more) for a Wk value that counts wheel hop in full.

    Parameters
    ----------
    result : RunResult or mapping
        The run (the trace columns of docs/design.md).
    truck : LoadedTruck, optional
        The truck the run carried (damping coefficients, static loads); by default the run's spec's.
    """
    loaded = _truck_of(result, truck)
    (t,) = _columns(result, "t")
    fs = sampling_rate(t)
    metrics: dict[str, Any] = {}
    static = dict(zip(("f", "r"), loaded.static_axle_loads))
    for axle, s in AXLES:
        power, velocity, force, deflection = _columns(
            result, f"act_power_{s}", f"susp_vel_{s}", f"tire_force_{s}", f"susp_defl_{s}"
        )
        for unit, label in (("hp", "hp2s"), ("W", "W2s")):
            metrics[f"EI_{s.upper()}_{label}"] = energy_index(power, t, unit)
        damping = getattr(loaded, axle).suspension_damping
        if _has_column(result, f"damping_{s}"):  # a semi-active run: its coefficient at each row
            (damping,) = _columns(result, f"damping_{s}")
        metrics[f"damper_energy_{s}"] = damper_energy(damping, velocity, t)
        positive, negative = actuator_energy(power, t)
        metrics[f"actuator_positive_work_{s}"] = positive
        metrics[f"actuator_negative_work_{s}"] = negative
        metrics[f"dtlc_{s}"] = dynamic_tire_load_coefficient(force, static[s])
        for name, value in suspension_working_space(deflection).items():
            metrics[f"sws_{name}_{s}"] = value
    metrics["ZI"], metrics["TI"] = ride_indices(result)
    (heave,) = _columns(result, "zddot_cg")
    metrics["wk_rms_zddot_cg"] = weighted_rms(heave, fs)
    metrics["vdv_zddot_cg"] = vdv(heave, fs)
    return {key: float(value) for key, value in metrics.items()}
