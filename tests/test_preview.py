"""Road preview (mjsusp.design.preview, the lqr family's feedforward, the batch's previewed rows): the register's gains
against the Riccati solution of the augmented plant, the cost's prediction against a Lyapunov solution and against
the simulated truck, what preview buys, the sensor's noise, and the shipped designs alone and batched."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
import scipy.linalg

from mjsusp.core.errors import InputError
from mjsusp.design import preview as pv
from mjsusp.design import road_response as rr
from mjsusp.design.lqr import design_gains
from mjsusp.laws.designs import load_design
from mjsusp.model.iso8608 import ISO_8608_GD, ISO_8608_N0
from mjsusp.model.vehicle import Vehicle
from mjsusp.rollout import RunSpec, simulate, simulate_many

SPEED = 20.0
ISO_C = (2 * math.pi * ISO_8608_N0) ** 2 * ISO_8608_GD["C"] * SPEED  # m²/s² per Hz, white road velocity
BAND = (0.011 * SPEED, 3.0 * SPEED)  # Hz: the iso roads' band at 20 m/s


def _white(level: float):
    return lambda f: np.full_like(f, level)


@pytest.fixture(scope="module")
def ride_quality_9t():
    return design_gains("half", "ride_quality", 9000.0).designs[0]


def test_the_register_gains_are_the_riccati_solution_of_the_plant_augmented_with_the_register(ride_quality_9t):
    """The closed form K_i = S⁻¹Bᵀ(A_cᵀ)^i·P·E equals the feedforward of scipy's DARE on the plant stacked with
    the register, with a sensor (front road known 5 samples ahead) and with the wheelbase alone."""
    discrete = pv.discrete_design(ride_quality_9t, 0.005)
    for first, last in ((-8, 4), (-8, -1)):
        closed = pv.register_gains(discrete, (0, 8), first, last)
        feedback, augmented = pv.augmented_feedforward(discrete, (0, 8), first, last)
        np.testing.assert_allclose(feedback, discrete["K"], rtol=1e-7, atol=1e-7 * np.abs(discrete["K"]).max())
        np.testing.assert_allclose(augmented, closed, atol=1e-7 * np.abs(closed).max())


def test_the_discrete_register_gains_converge_to_the_continuous_ones_at_first_order(ride_quality_9t):
    """At a quarter of the sample time the discrete-time register's gains lie about four times closer to the
    continuous-time solution's (O(Ts)), and within 1 % at 0.1 ms."""
    errors = []
    for Ts in (0.0004, 0.0001):
        n = round(0.05 / Ts)
        discrete = pv.register_gains(pv.discrete_design(ride_quality_9t, Ts), (0, n), -n, n - 1)
        continuous = pv.continuous_register_gains(ride_quality_9t, Ts, (0, n), -n, n - 1)
        errors.append(np.abs(discrete - continuous).max() / np.abs(continuous).max())
    assert 3.0 < errors[0] / errors[1] < 5.0 and errors[1] < 0.01


def test_the_sample_divides_the_wheelbase_and_heights_alone_move_no_actuator():
    truck = Vehicle().loaded(9000.0)
    gains = design_gains("half", "road_holding", 9000.0)
    register = pv.preview_register(gains.designs, "half", pv.PreviewSettings(distance=6.0, sample=0.1), truck.wheelbase)
    sample, n_wheelbase, n_ahead = pv.register_points(pv.PreviewSettings(distance=6.0, sample=0.1), truck.wheelbase)
    assert n_wheelbase * sample == pytest.approx(truck.wheelbase) and abs(sample - 0.1) < 0.01
    assert register.offsets[0] == pytest.approx(-truck.wheelbase) and register.offsets[-1] == pytest.approx(
        6.0, abs=0.06
    )
    assert register.distance == pytest.approx(n_ahead * sample)
    np.testing.assert_allclose(register.feedforward.sum(axis=1), 0.0, atol=1e-9 * np.abs(register.feedforward).max())
    # wheelbase preview alone: no point ahead of the front axle, and the front actuator still gets feedforward
    alone = pv.preview_register(gains.designs, "half", pv.PreviewSettings(distance=0.0), truck.wheelbase)
    assert alone.offsets[-1] == pytest.approx(0.0, abs=1e-12) and np.abs(alone.feedforward[0]).max() > 0


def test_the_quarter_cars_register_gives_each_corner_its_own_road():
    """Two quarter cars: the front corner's feedforward is on the road ahead of the front axle only (its gains on
    the points behind it are 0); the rear's reaches back to the rear axle."""
    truck = Vehicle().loaded(9000.0)
    gains = design_gains("quarter", "ride_quality", 9000.0)
    register = pv.preview_register(gains.designs, "quarter", pv.PreviewSettings(distance=2.0), truck.wheelbase)
    behind = register.offsets < -1e-9
    assert np.all(register.feedforward[0, behind] == 0.0) and np.abs(register.feedforward[1, behind]).max() > 0


def test_the_predicted_cost_without_preview_is_the_lyapunov_solution(ride_quality_9t):
    """With both wheels on one road at once, white velocity over a wide band: the frequency integral equals
    (S/2)·tr(Lᵀ·X·L), X the closed loop's Lyapunov solution of (I; −G)ᵀM(I; −G)."""
    truck = Vehicle().loaded(9000.0)
    gain = ride_quality_9t.gain
    M = rr.cost_matrix(ride_quality_9t.weights, truck)
    predicted = rr.expected_cost(truck, gain, M, SPEED, _white(1.0), (1e-4, 1e4), wheelbase_delay=False)
    A, B, L = ride_quality_9t.model.A, ride_quality_9t.model.B, ride_quality_9t.model.L
    closed = A - B @ gain
    weight = np.vstack([np.eye(8), -gain]).T @ M @ np.vstack([np.eye(8), -gain])
    X = scipy.linalg.solve_continuous_lyapunov(closed.T, -weight)
    road = L.sum(axis=1)
    assert predicted == pytest.approx(0.5 * road @ X @ road, rel=2e-3)


def test_the_cost_matrix_is_the_designs_own():
    """On the design's own truck, M's blocks are the LQR's Q, N, R (the half car's; the quarter cars' on their
    corners' states)."""
    truck = Vehicle().loaded(18000.0)
    design = design_gains("half", "road_holding", 18000.0).designs[0]
    M = rr.cost_matrix(design.weights, truck)
    np.testing.assert_allclose(M[:8, :8], design.Q, rtol=1e-12)
    np.testing.assert_allclose(M[:8, 8:], design.N, rtol=1e-12, atol=1e-18)
    np.testing.assert_allclose(M[8:, 8:], design.R, rtol=1e-12)
    front = design_gains("quarter", "ride_quality", 18000.0).designs[0]
    M = rr.cost_matrix(front.weights, truck)
    assert M[0, 0] == pytest.approx(front.Q[0, 0]) and M[8, 8] == pytest.approx(front.R[0, 0])


@pytest.mark.parametrize("weights", ["ride_quality", "road_holding"])
@pytest.mark.parametrize("cargo", [0.0, 9000.0, 18000.0])
def test_the_predicted_cost_falls_with_preview_time(weights, cargo):
    """Predicted on ISO C at 20 m/s, the shipped gains (18 t): the cost never rises with the preview time; at
    0.5 s it is below no preview, at 9 t by over 10 % (ride quality) and 20 % (road holding)."""
    truck = Vehicle().loaded(cargo)
    gains = design_gains("half", weights, 18000.0)
    gain = gains.on_half_car_state(truck)
    M = rr.cost_matrix(gains.designs[0].weights, truck)
    costs = [rr.expected_cost(truck, gain, M, SPEED, _white(ISO_C), BAND, spacing=0.05)]
    for time in (0.0, 0.05, 0.1, 0.2, 0.3, 0.5):
        settings = pv.PreviewSettings(distance=time * SPEED)
        register = pv.preview_register(gains.designs, "half", settings, truck.wheelbase)
        costs.append(
            rr.expected_cost(
                truck, gain, M, SPEED, _white(ISO_C), BAND, spacing=0.05, feedforward=register.feedforward,
                offsets=register.offsets,
            )
        )  # fmt: skip
    assert all(b <= a * (1 + 1e-9) for a, b in zip(costs, costs[1:]))
    if cargo == 9000.0:
        assert costs[-1] < (0.9 if weights == "ride_quality" else 0.8) * costs[0]


def test_a_preview_table_is_read_and_checked(tmp_path):
    path = tmp_path / "p.toml"
    path.write_text('approach = "half"\nweights = "ride_quality"\n[preview]\ndistance = 4.0\nnoise = 0.002\n')
    design = load_design(str(path))
    assert design.preview == pv.PreviewSettings(distance=4.0, sample=0.1, noise=0.002, speed=20.0)
    for body, message in (
        ('approach = "half"\nweights = "ride_quality"\n[preview]\nreach = 4.0\n', "unknown key preview.reach"),
        ('approach = "half"\nweights = "ride_quality"\n[preview]\ndistance = -1.0\n', r"preview.distance = -1"),
        ('approach = "half"\nweights = "ride_quality"\n[preview]\nspeed = "fast"\n', "preview.speed must be a number"),
        ('approach = "half"\nweights = "ride_quality"\npreview = 3\n', r"preview must be a table \[preview\]"),
        ('approach = "passive"\n[preview]\ndistance = 4.0\n', "does not apply|needs a state-feedback design"),
    ):
        path.write_text(body)
        with pytest.raises(InputError, match=message):
            load_design(str(path))


def _spec(controller, cargo=9000.0, mode="linear", duration=60.0, **kwargs) -> RunSpec:
    return RunSpec(controller=controller, cargo=cargo, road=kwargs.pop("road", "iso-C"), mode=mode, duration=duration,
                   speed=SPEED, **kwargs)  # fmt: skip


def _prediction(design, cargo: float, summary: dict) -> float:
    truck = Vehicle().loaded(cargo)
    register = design.preview_register(truck)
    extra = {} if register is None else {"feedforward": register.feedforward, "offsets": register.offsets}
    M = rr.cost_matrix(design.weights, truck)
    return rr.expected_cost(truck, np.array(summary["gain"]), M, SPEED, _white(ISO_C), BAND, spacing=0.05, **extra)


@pytest.fixture(scope="module")
def linear_runs():
    """No preview, wheelbase preview and the 6 m sensor, both families, 9 t, ISO C, 60 s in linear mode."""
    names = [f"{w}_half{kind}" for w in ("ride_quality", "road_holding") for kind in ("", "_wheelbase", "_preview")]
    return dict(zip(names, simulate_many([_spec(name) for name in names], progress=False)))


@pytest.mark.slow
def test_the_simulated_cost_is_the_predicted_one_within_5_percent(linear_runs):
    for name, result in linear_runs.items():
        predicted = _prediction(load_design(name), 9000.0, result.summary)
        assert result.summary["cost"] == pytest.approx(predicted, rel=0.05), name


@pytest.mark.slow
def test_preview_lowers_the_simulated_cost(linear_runs):
    """Wheelbase preview lowers the cost and the sensor lowers it further: at 9 t by over 10 % (ride quality) and
    20 % (road holding) against no preview."""
    for weights, share in (("ride_quality", 0.9), ("road_holding", 0.8)):
        costs = [linear_runs[f"{weights}_half{kind}"].summary["cost"] for kind in ("", "_wheelbase", "_preview")]
        assert costs[2] < costs[1] < costs[0] and costs[2] < share * costs[0]


@pytest.mark.slow
def test_the_summarys_cost_is_the_quadratic_form_on_every_step():
    """The summary's cost equals (x; u)ᵀM(x; u) averaged over a 1 kHz trace's rows (every physics step)."""
    result = simulate(_spec("road_holding_half_preview", duration=2.0, log_rate=1000.0), progress=False)
    design = load_design("road_holding_half_preview")
    M = rr.cost_matrix(design.weights, Vehicle().loaded(9000.0))
    names = ("susp_defl_f", "thetadot", "tire_defl_f", "zdot_uf", "susp_defl_r", "zdot_cg", "tire_defl_r", "zdot_ur",
             "act_force_f", "act_force_r")  # fmt: skip
    xu = np.column_stack([result.column(name) for name in names])[:-1]
    assert result.summary["cost"] == pytest.approx(np.mean(np.einsum("ki,ij,kj->k", xu, M, xu)), rel=1e-9)
    assert simulate(_spec("passive", duration=0.1), progress=False).summary["cost"] is None


@pytest.mark.slow
def test_sensor_noise_never_helps():
    """3 and 10 mm RMS of sensor noise: the cost rises with the noise and stays above the noise-free preview's."""
    base = load_design("ride_quality_half_preview")
    designs = [replace(base, name=f"noise_{n}", preview=replace(base.preview, noise=n)) for n in (0.0, 0.003, 0.01)]
    costs = [r.summary["cost"] for r in simulate_many([_spec(d, duration=30.0) for d in designs], progress=False)]
    assert costs[0] < costs[1] < costs[2]


@pytest.mark.slow
@pytest.mark.parametrize(
    ("names", "mode"),
    [
        (("ride_quality_half_preview", "road_holding_half_wheelbase"), "limited"),
        (("ride_quality_half_levelled_preview", "road_holding_half_levelled_wheelbase"), "nonlinear"),
    ],
)
def test_the_shipped_designs_run_alone_and_batched_bit_for_bit(names, mode):
    specs = [
        _spec(name, cargo=cargo, mode=mode, duration=4.0, road="custom") for name in names for cargo in (0.0, 18e3)
    ]
    batched = simulate_many(specs, progress=False)
    for spec, together in zip(specs, batched):
        alone = simulate(spec, progress=False)
        assert np.array_equal(alone.trace, together.trace), spec.controller
        assert alone.summary["law"]["preview"] == together.summary["law"]["preview"]


@pytest.mark.slow
def test_the_levelled_preview_rides_the_complex_model_better():
    """In the complex model on ISO C at 9 t the levelled preview design's cost is below the levelled design's, and
    the previewed points move with the truck: its summary states them."""
    runs = simulate_many(
        [_spec(name, mode="nonlinear", duration=30.0) for name in ("ride_quality_half_levelled",
                                                                  "ride_quality_half_levelled_preview")],
        progress=False,
    )  # fmt: skip
    assert runs[1].summary["cost"] < 0.8 * runs[0].summary["cost"]
    assert runs[1].summary["law"]["preview"]["distance"] == pytest.approx(6.0, abs=0.06)


def test_a_levelled_law_draws_no_feedforward_from_a_steady_grade():
    """The lqr family's step on a road that climbs at a constant slope, the law's climb w = v·slope: the
    feedforward's F·h is cancelled by its grade term, so the command is the one on a level previewed road."""
    from mjsusp.laws import lqr
    from mjsusp.laws.batch import LawBatch
    from mjsusp.sim.prepare import prepare

    run = prepare(_spec("ride_quality_half_levelled_preview", mode="nonlinear", duration=0.1))
    batch = LawBatch([run.law], [run.truck_model], 0.001)
    params, offsets = batch.params[0], run.law.preview.offsets
    sensors = np.zeros(run.truck_model.model.nsensordata)
    columns = int(params[lqr.HUB_VX_F]), int(params[lqr.HUB_VX_R])
    sensors[list(columns)] = SPEED
    slope = 0.07
    outs = []
    for heights in (slope * offsets, np.zeros(offsets.size)):
        road = np.zeros((1 + offsets.size, 4))
        road[1:, 0] = heights
        road[0, 2:] = slope if heights.any() else 0.0  # the climb under the wheels, as the state has it
        state = np.zeros(lqr.NSTATE)
        state[lqr.CLIMB] = SPEED * slope if heights.any() else 0.0
        out = np.zeros(6)
        lqr.step(0, 0.001, sensors, sensors, road, params, state, out)
        outs.append(out[:2] - params[[lqr.LEVELLING + 2, lqr.LEVELLING + 5]] * state[lqr.CLIMB])
    np.testing.assert_allclose(outs[0], outs[1], atol=1e-6 * np.abs(run.law.preview.feedforward).sum())
