"""Metrics against hand-computed signals, the ISO 2631-1 Wk table, and a short simulation."""

import math

import numpy as np
import pytest
from scipy import signal

from mjsusp.analysis import metrics
from mjsusp.design.weights import weight_set
from mjsusp.model.vehicle import HORSEPOWER, Vehicle
from mjsusp.rollout import TRACE_COLUMNS, RunResult, RunSpec, simulate

# ISO 2631-1:1997 Table 3, Wk (×1000 in the standard) at the one-third-octave band centres, Hz.
ISO_WK_TABLE = {
    0.5: 0.418,
    0.63: 0.459,
    0.8: 0.477,
    1.0: 0.482,
    1.25: 0.484,
    1.6: 0.494,
    2.0: 0.531,
    2.5: 0.631,
    3.15: 0.804,
    4.0: 0.967,
    5.0: 1.039,
    6.3: 1.054,
    8.0: 1.036,
    10.0: 0.988,
    12.5: 0.902,
    16.0: 0.768,
    20.0: 0.636,
    25.0: 0.513,
    31.5: 0.405,
    40.0: 0.314,
    50.0: 0.246,
    63.0: 0.186,
    80.0: 0.132,
}


def iso_wk(f):
    """ISO 2631-1 Annex A's Wk, typed out independently of the module: |Hh·Hl·Ht·Hs| at f Hz."""
    s = 2j * np.pi * np.asarray(f, dtype=float)
    w1, w2, w3, w4, w5, w6 = (2 * np.pi * x for x in (0.4, 100.0, 12.5, 12.5, 2.37, 3.35))
    q = 1 / np.sqrt(2)
    hh = 1 / (1 + w1 / (q * s) + (w1 / s) ** 2)
    hl = 1 / (1 + s / (q * w2) + (s / w2) ** 2)
    ht = (1 + s / w3) / (1 + s / (0.63 * w4) + (s / w4) ** 2)
    hs = (1 + s / (0.91 * w5) + (s / w5) ** 2) / (1 + s / (0.91 * w6) + (s / w6) ** 2) * (w5 / w6) ** 2
    return np.abs(hh * hl * ht * hs)


def sine(amplitude, frequency, duration, fs):
    """t and A·sin(2πft) over whole periods, without the repeated end point."""
    t = np.arange(int(round(duration * fs))) / fs
    return t, amplitude * np.sin(2 * np.pi * frequency * t)


# ------------------------------------------------------------------------------- performance index


def constant_trace(values, t):
    """A trace in TRACE_COLUMNS order: every named column constant, the others 0, at times t."""
    trace = np.zeros((len(t), len(TRACE_COLUMNS)))
    trace[:, TRACE_COLUMNS.index("t")] = t
    for name, value in values.items():
        trace[:, TRACE_COLUMNS.index(name)] = value
    return trace


COLUMNS = {
    "zddot_cg": 2.0,
    "thetaddot": 0.5,
    "zddot_sf": 3.0,
    "zddot_sr": -1.0,
    "zdot_cg": 0.2,
    "thetadot": 0.1,
    "susp_defl_f": 0.01,
    "tire_defl_f": -0.002,
    "zdot_uf": 0.3,
    "susp_defl_r": -0.02,
    "tire_defl_r": 0.004,
    "zdot_ur": -0.1,
}
TIMES = np.array([0.0, 0.1, 0.25, 0.7, 1.0, 2.5])  # not uniform: the trapezoid rule must use them


@pytest.fixture
def constant_run():
    return RunResult(RunSpec(mode="linear", cargo=4500.0), constant_trace(COLUMNS, TIMES), {})


def test_half_car_performance_index_of_constant_signals(constant_run):
    weights = weight_set("half", "ride_quality_pitch")  # ρ1 = 20 on θ̈
    c = COLUMNS
    rho = weights.states  # eq 6-23 order
    states = [
        c["susp_defl_f"],
        c["thetadot"],
        c["tire_defl_f"],
        c["zdot_uf"],
        c["susp_defl_r"],
        c["zdot_cg"],
        c["tire_defl_r"],
        c["zdot_ur"],
    ]
    rate = 2.0**2 + 20.0 * 0.5**2 + sum(r * x**2 for r, x in zip(rho, states))
    J = metrics.performance_index(constant_run, "half", "ride_quality_pitch")
    assert J.shape == TIMES.shape and J[0] == 0.0
    np.testing.assert_allclose(J, rate * TIMES, rtol=1e-12)
    np.testing.assert_allclose(metrics.performance_index(constant_run, "half", weights), J)


def test_quarter_car_performance_index_uses_the_mount_velocity(constant_run):
    truck = Vehicle().loaded(4500.0)  # the spec's truck
    a, b = truck.cg_to_front, truck.cg_to_rear
    r1, r2, r3, r4 = weight_set("quarter", "road_holding").states
    c = COLUMNS
    front = (
        3.0**2
        + r1 * c["susp_defl_f"] ** 2
        + r2 * (0.2 + a * 0.1) ** 2
        + r3 * c["tire_defl_f"] ** 2
        + r4 * c["zdot_uf"] ** 2
    )
    rear = (
        1.0**2
        + r1 * c["susp_defl_r"] ** 2
        + r2 * (0.2 - b * 0.1) ** 2
        + r3 * c["tire_defl_r"] ** 2
        + r4 * c["zdot_ur"] ** 2
    )
    J = metrics.performance_index(constant_run, "quarter", "road_holding")
    np.testing.assert_allclose(J["front"], front * TIMES, rtol=1e-12)
    np.testing.assert_allclose(J["rear"], rear * TIMES, rtol=1e-12)
    np.testing.assert_allclose(J["total"], (front + rear) * TIMES, rtol=1e-12)
    # a mapping with an explicit truck gives the same
    mapping = {name: constant_run.column(name) for name in TRACE_COLUMNS}
    other = metrics.performance_index(mapping, "quarter", "road_holding", truck=truck)
    np.testing.assert_allclose(other["total"], J["total"])


def test_performance_index_rejects_mismatched_weights(constant_run):
    with pytest.raises(ValueError, match="half car"):
        metrics.performance_index(constant_run, "quarter", weight_set("half", "ride_quality"))
    with pytest.raises(ValueError, match="truck"):
        metrics.performance_index({n: constant_run.column(n) for n in TRACE_COLUMNS}, "quarter", "ride_quality")


# ----------------------------------------------------------------------------------------- energies


def test_energy_index_of_a_constant_power_in_watts_and_horsepower():
    t = np.array([0.0, 0.5, 2.0])
    power = np.full(3, HORSEPOWER)  # 1 hp for 2 s
    assert metrics.energy_index(power, t, unit="hp") == pytest.approx(2.0, rel=1e-12)
    assert metrics.energy_index(power, t) == pytest.approx(2.0 * HORSEPOWER**2, rel=1e-12)
    with pytest.raises(ValueError, match="unit"):
        metrics.energy_index(power, t, unit="kW")


def test_energy_index_of_a_sine():
    t, power = sine(1000.0, 2.0, 3.0, 1000.0)  # ∫(P0 sin)² dt = P0²·T/2 over whole periods
    t, power = np.append(t, 3.0), np.append(power, 0.0)
    assert metrics.energy_index(power, t) == pytest.approx(1000.0**2 * 3.0 / 2, rel=1e-9)


def test_damper_power_and_energy_of_a_sine_velocity():
    t, v = sine(0.2, 1.5, 4.0, 500.0)
    t, v = np.append(t, 4.0), np.append(v, 0.0)
    b = 10000.0
    np.testing.assert_allclose(metrics.damper_power(b, v), b * v**2)
    assert metrics.damper_energy(b, v, t) == pytest.approx(b * 0.2**2 * 4.0 / 2, rel=1e-9)  # b·V²·T/2


def test_actuator_energy_splits_positive_and_negative_work():
    # a step: +500 W for 2 s, then −200 W for 1 s, with the switch on a sample
    t = np.array([0.0, 1.0, 2.0, 2.0, 2.5, 3.0])
    power = np.array([500.0, 500.0, 500.0, -200.0, -200.0, -200.0])
    assert metrics.actuator_energy(power, t) == pytest.approx((1000.0, -200.0), rel=1e-12)
    # a sine over one period: ∫max(P0 sin, 0) = P0·T/π, the negative part its mirror
    t, p = sine(100.0, 1.0, 1.0, 20000.0)
    t, p = np.append(t, 1.0), np.append(p, 0.0)
    positive, negative = metrics.actuator_energy(p, t)
    assert positive == pytest.approx(100.0 / math.pi, rel=1e-6)
    assert negative == pytest.approx(-100.0 / math.pi, rel=1e-6)


def test_net_energy_cost_sign():
    # the actuator takes 100 J, the dampers dissipate 300 J passive and 120 J active: 180 J saved
    assert metrics.net_energy_cost(100.0, 120.0, 300.0) == pytest.approx(-80.0)
    assert metrics.net_energy_cost(500.0, 120.0, 300.0) == pytest.approx(320.0)  # costs more than it saves


# ------------------------------------------------------------------------------------- ride indices


def test_ride_indices_of_sines():
    t, heave = sine(1.5, 2.0, 5.0, 1000.0)
    _, pitch = sine(0.4, 3.0, 5.0, 1000.0)
    zi, ti = metrics.ride_indices(
        {"t": np.append(t, 5.0), "zddot_cg": np.append(heave, 0.0), "thetaddot": np.append(pitch, 0.0)}
    )
    assert zi == pytest.approx(1.5**2 * 5.0 / 2, rel=1e-9)
    assert ti == pytest.approx(0.4**2 * 5.0 / 2, rel=1e-9)


def test_ride_indices_of_a_run(constant_run):
    zi, ti = metrics.ride_indices(constant_run)
    assert zi == pytest.approx(2.0**2 * 2.5) and ti == pytest.approx(0.5**2 * 2.5)


# ------------------------------------------------------------------------------------------ ISO 2631-1


def test_analog_wk_matches_the_standard_and_its_table():
    frequencies = np.array(list(ISO_WK_TABLE))
    np.testing.assert_allclose(np.abs(metrics.wk_response(frequencies)), iso_wk(frequencies), rtol=1e-12)
    np.testing.assert_allclose(np.abs(metrics.wk_response(frequencies)), list(ISO_WK_TABLE.values()), rtol=0.005)


@pytest.mark.parametrize("prewarp", [True, False])
def test_digital_wk_at_a_high_rate_matches_the_table(prewarp):
    fs = 5000.0
    frequencies = np.array(list(ISO_WK_TABLE))
    _, response = signal.sosfreqz(metrics.wk_sos(fs, prewarp), worN=frequencies, fs=fs)
    np.testing.assert_allclose(np.abs(response), list(ISO_WK_TABLE.values()), rtol=0.01)


def test_digital_wk_shape():
    fs = 2000.0
    f = np.geomspace(0.1, 200.0, 2000)
    _, response = signal.sosfreqz(metrics.wk_sos(fs), worN=f, fs=fs)
    magnitude = np.abs(response)
    peak = f[np.argmax(magnitude)]
    assert 4.0 < peak < 8.0 and magnitude.max() == pytest.approx(1.055, abs=0.01)
    assert np.all(magnitude[f < 1.0] < 0.49) and np.all(magnitude[f > 20.0] < 0.64)
    assert magnitude[f < 0.2].max() < 0.2 and magnitude[f > 100.0].max() < 0.1


def test_digital_wk_at_the_log_rate_leaves_out_the_low_pass_and_stays_close_below_12_hz():
    fs = 100.0
    assert metrics.wk_sos(fs).shape == (3, 6) and metrics.wk_sos(1000.0).shape == (4, 6)
    f = np.array([0.5, 1.0, 2.0, 4.0, 5.0, 8.0, 10.0, 12.5])
    _, response = signal.sosfreqz(metrics.wk_sos(fs), worN=f, fs=fs)
    np.testing.assert_allclose(np.abs(response), iso_wk(f), rtol=0.01)
    with pytest.raises(ValueError, match="too low"):
        metrics.wk_sos(20.0)


@pytest.mark.parametrize("fs", [100.0, 1000.0])
def test_weighted_rms_and_vdv_of_a_5_hz_sine(fs):
    amplitude, duration = 2.0, 60.0
    _, a = sine(amplitude, 5.0, duration, fs)
    gain = iso_wk(5.0)
    assert metrics.weighted_rms(a, fs) == pytest.approx(gain * amplitude / math.sqrt(2), rel=0.01)
    # ∫(G·A·sin)⁴ dt = (G·A)⁴·3T/8
    assert metrics.vdv(a, fs) == pytest.approx(gain * amplitude * (3 * duration / 8) ** 0.25, rel=0.01)


def test_wk_filter_of_a_steady_sine_after_the_transient():
    fs = 1000.0
    _, a = sine(1.0, 2.0, 20.0, fs)
    weighted = metrics.wk_filter(a, fs)[int(10 * fs) :]  # the start-up transient has died out
    assert np.max(np.abs(weighted)) == pytest.approx(iso_wk(2.0), rel=0.005)


# ------------------------------------------------------------------------------- tire load, travel


def test_dynamic_tire_load_coefficient_of_a_sine():
    _, ripple = sine(4000.0, 3.0, 2.0, 1000.0)
    static = 40000.0
    assert metrics.dynamic_tire_load_coefficient(static + ripple, static) == pytest.approx(
        4000.0 / math.sqrt(2) / static, rel=1e-9
    )
    with pytest.raises(ValueError, match="positive"):
        metrics.dynamic_tire_load_coefficient(ripple, 0.0)


def test_suspension_working_space_of_a_sine():
    _, deflection = sine(0.03, 2.0, 1.0, 400.0)
    sws = metrics.suspension_working_space(deflection)
    assert sws["peak"] == pytest.approx(0.03, rel=1e-9)
    assert sws["rms"] == pytest.approx(0.03 / math.sqrt(2), rel=1e-9)
    assert metrics.suspension_working_space(np.array([-0.05, 0.01]))["peak"] == pytest.approx(0.05)


def test_sampling_rate():
    assert metrics.sampling_rate(np.arange(11) * 0.01) == pytest.approx(100.0)
    with pytest.raises(ValueError, match="uniform"):
        metrics.sampling_rate(TIMES)


# ----------------------------------------------------------------------------------------- one run


@pytest.fixture(scope="module")
def short_run():
    return simulate(RunSpec(controller="ride_quality_half", cargo=9000, road="rough", duration=5, mode="linear"))


def test_run_metrics_of_a_simulation(short_run):
    result = metrics.run_metrics(short_run)
    truck = Vehicle().loaded(9000)
    assert result == metrics.run_metrics(short_run, truck)
    assert all(math.isfinite(v) for v in result.values())
    ledger = short_run.summary["energy"]
    # the trace's rows (100 Hz) against the every-step ledger
    assert result["damper_energy_f"] == pytest.approx(ledger["damper_f"], rel=0.03)
    assert result["damper_energy_r"] == pytest.approx(ledger["damper_r"], rel=0.03)
    for s in "FR":
        assert result[f"EI_{s}_W2s"] == pytest.approx(result[f"EI_{s}_hp2s"] * HORSEPOWER**2, rel=1e-12)
    for s in "fr":
        assert result[f"actuator_positive_work_{s}"] > 0 > result[f"actuator_negative_work_{s}"]
        assert result[f"sws_peak_{s}"] >= result[f"sws_rms_{s}"] > 0
        assert 0 < result[f"dtlc_{s}"] < 1
    t = short_run.column("t")
    assert result["ZI"] == pytest.approx(np.trapezoid(short_run.column("zddot_cg") ** 2, t))
    assert result["TI"] == pytest.approx(np.trapezoid(short_run.column("thetaddot") ** 2, t))
    assert 0 < result["wk_rms_zddot_cg"] < np.sqrt(np.mean(short_run.column("zddot_cg") ** 2)) * 1.1
    assert result["vdv_zddot_cg"] > 0


def test_run_metrics_counts_a_semi_active_damper_at_its_own_coefficient():
    """A skyhook run's damper coefficient changes every step (its trace's damping_f/_r): run_metrics integrates
    c·V² over the rows, and agrees with the summary's every-step ledger within 2 %. The trace pairs each row's c_k
    with that row's velocity, the damper's force acts at the step's centred velocity (the ledger's), and where c
    jumps the two part by a bias that logging faster does not remove: measured -0.1 to -1.1 % over 0 and 9 t, rough
    and ISO C, every mode, at 100 Hz as at 1 kHz (passive -0.2 %). The passive b would be 3 times the ledger here."""
    run = simulate(RunSpec(controller="skyhook", cargo=9000, road="rough", duration=5, mode="linear"), progress=False)
    result, ledger, t = metrics.run_metrics(run), run.summary["energy"], run.column("t")
    columns = {name: run.column(name) for name in run.columns}
    assert metrics.run_metrics(columns, Vehicle().loaded(9000)) == result  # a mapping of the columns alike
    for s, axle in (("f", "front"), ("r", "rear")):
        energy = result[f"damper_energy_{s}"]
        assert energy == pytest.approx(ledger[f"damper_{s}"], rel=0.02)
        assert energy == pytest.approx(np.trapezoid(run.column(f"damper_power_{s}"), t), rel=1e-12)
        b = getattr(Vehicle().loaded(9000), axle).suspension_damping
        assert metrics.damper_energy(b, run.column(f"susp_vel_{s}"), t) > 2 * ledger[f"damper_{s}"]
