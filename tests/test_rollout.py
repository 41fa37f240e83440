import copy
import dataclasses
import json

import numpy as np
import pytest

from mjsusp.laws.designs import load_design
from mjsusp.model.road import Road
from mjsusp.model.vehicle import GRAVITY, Vehicle
from mjsusp.rollout import (
    TRACE_COLUMNS,
    EnergyRecorder,
    RunSpec,
    SimulationDiverged,
    StatisticsRecorder,
    TraceRecorder,
    _simulate_batch,
    prepare,
    run_steps,
    simulate,
    simulate_prepared,
)


def flat_road(length=300.0):
    return Road("flat", np.zeros(int(length / 0.05) + 1))


@pytest.fixture(scope="module")
def rough_runs():
    """Passive and ride_quality_half on the rough road, 9 t, 30 s, linear and nonlinear."""
    return {
        (c, m): simulate(RunSpec(controller=c, cargo=9000.0, road="rough", duration=30.0, mode=m, seed=3))
        for c in ("passive", "ride_quality_half", "ride_quality_quarter")
        for m in ("linear", "nonlinear")
    }


def test_trace_has_the_fixed_columns_at_the_log_rate(rough_runs):
    result = rough_runs[("passive", "linear")]
    assert result.trace.shape == (3001, len(TRACE_COLUMNS))
    np.testing.assert_allclose(result.column("t"), np.arange(3001) * 0.01, atol=1e-12)
    np.testing.assert_allclose(result.column("x"), 20.0 * result.column("t"), rtol=1e-6, atol=1e-6)
    assert np.all(np.isfinite(result.trace))
    summary = result.summary
    for key in (
        "damper_f",
        "damper_r",
        "tire_damper_f",
        "tire_damper_r",
        "actuator_f",
        "actuator_r",
        "balance_residual",
    ):
        assert key in summary["energy"]
    assert summary["seed"] == 3 and summary["versions"]["mujoco"] == "4.0.1"


@pytest.mark.parametrize("controller", ["passive", "ride_quality_half", "ride_quality_quarter"])
@pytest.mark.parametrize("mode", ["linear", "nonlinear"])
def test_energy_balance_closes(rough_runs, controller, mode):
    energy = rough_runs[(controller, mode)].summary["energy"]
    assert abs(energy["balance_residual"]) < 0.01
    assert energy["damper_f"] > 0 and energy["damper_r"] > 0 and energy["tire_damper_f"] > 0
    if controller == "passive":
        assert energy["actuator_f"] == energy["actuator_r"] == 0.0


def test_damper_power_is_dissipation_and_matches_the_ledger(rough_runs):
    """The trace's damper power is b·v² of its own suspension velocity at every row, and the ledger's damper work
    is that power integrated at every physics step (a 1 kHz trace: a row a step).

    The ledger counts the force on the centred velocity v̂_k = 1.5·v_k − 0.5·v_(k−1) held over step k on the
    step's mid velocity (v_k + v_(k+1))/2 (docs/design.md, section 8): that sum, rebuilt from the trace's
    velocities, is the ledger's to rounding (measured 2e-16). The trapezoid of the rows' b·v_k² (velocities half
    a step behind) falls short of it by a steady 0.20 % front and 0.24 % rear on this road (measured), so 4e-3
    holds it and a 2 % change of either fails."""
    spec = RunSpec(controller="passive", cargo=9000.0, road="rough", duration=30.0, mode="linear", seed=3)
    result = simulate(dataclasses.replace(spec, log_rate=1.0 / spec.dt))
    assert len(result.trace) == spec.nstep + 1  # a row every physics step
    truck = Vehicle().loaded(9000.0)
    t, dt = result.column("t"), spec.dt
    for suffix, axle in (("f", truck.front), ("r", truck.rear)):
        v, power = result.column(f"susp_vel_{suffix}"), result.column(f"damper_power_{suffix}")
        np.testing.assert_allclose(power, axle.suspension_damping * v**2, rtol=1e-12, atol=0.0)
        assert power.max() > 1e4  # the road excites the damper
        ledger = result.summary["energy"][f"damper_{suffix}"]
        # the log rate does not touch the ledger: the 100 Hz run of the same spec booked the same work
        assert ledger == rough_runs[("passive", "linear")].summary["energy"][f"damper_{suffix}"]
        centred = np.concatenate([v[:1], 1.5 * v[1:] - 0.5 * v[:-1]])[:-1]
        middle = 0.5 * (v[:-1] + v[1:])
        assert axle.suspension_damping * np.dot(centred, middle) * dt == pytest.approx(ledger, rel=1e-12)
        assert np.trapezoid(power, t) == pytest.approx(ledger, rel=4e-3)


def test_ride_quality_lowers_heave_acceleration(rough_runs):
    passive = rough_runs[("passive", "nonlinear")].summary["rms"]["zddot_cg"]
    for controller in ("ride_quality_half", "ride_quality_quarter"):
        active = rough_runs[(controller, "nonlinear")].summary["rms"]["zddot_cg"]
        assert active < 0.7 * passive, (controller, active, passive)


@pytest.mark.parametrize("controller", ["ride_quality_half", "ride_quality_quarter", "heavily_road_holding_half"])
def test_actuator_force_is_minus_g_x_of_the_logged_state(controller):
    """Linear mode: the logged actuator force equals −G·x rebuilt from the trace's own columns."""
    spec = RunSpec(
        controller=controller, cargo=4500.0, road="iso-C", duration=5.0, mode="linear", seed=1, log_rate=1000.0
    )
    result = simulate(spec)
    truck = Vehicle().loaded(4500.0)
    gain = load_design(controller).feedback_gain(truck)
    c = result.column

    def centred(name):  # the law's velocity at the step's middle: 1.5·v_k − 0.5·v_(k−1) (mjsusp.laws.controller)
        v = c(name)
        return np.concatenate([v[:1], 1.5 * v[1:] - 0.5 * v[:-1]])

    x = np.column_stack(
        [
            c("susp_defl_f"),
            centred("thetadot"),
            c("tire_defl_f"),
            centred("zdot_uf"),
            c("susp_defl_r"),
            centred("zdot_cg"),
            c("tire_defl_r"),
            centred("zdot_ur"),
        ]
    )
    expected = -x @ gain.T
    force = np.column_stack([c("act_force_f"), c("act_force_r")])
    scale = np.abs(expected).max()
    assert scale > 100.0
    np.testing.assert_allclose(force, expected, atol=1e-6 * scale)


def test_rest_on_a_flat_road():
    for cargo in (0.0, 18000.0):
        result = simulate(
            RunSpec(mode="linear", controller="ride_quality_half", cargo=cargo, road=flat_road(), duration=3.0)
        )
        truck = Vehicle().loaded(cargo)
        for name in ("susp_defl_f", "susp_defl_r", "tire_defl_f", "tire_defl_r", "z_cg", "theta", "act_force_f"):
            assert np.abs(result.column(name)).max() < 1e-6, name
        front, rear = truck.static_axle_loads
        np.testing.assert_allclose(result.column("tire_force_f"), front, rtol=1e-6)
        np.testing.assert_allclose(result.column("tire_force_r"), rear, rtol=1e-6)
        assert front + rear == pytest.approx(
            (truck.sprung_mass + truck.front.unsprung_mass + truck.rear.unsprung_mass) * GRAVITY
        )


def test_same_seed_same_trace_other_seed_other_road():
    spec = RunSpec(mode="linear", controller="road_holding_half", cargo=0.0, road="rough", duration=3.0, seed=5)
    first, second = simulate(spec), simulate(spec)
    np.testing.assert_array_equal(first.trace, second.trace)
    other = simulate(dataclasses.replace(spec, seed=6))
    assert not np.allclose(first.column("z_rf"), other.column("z_rf"))


def test_rear_wheel_meets_the_road_a_wheelbase_later():
    spec = RunSpec(mode="linear", controller="passive", cargo=9000.0, road="custom", duration=25.0, speed=20.0)
    result = simulate(spec)
    t, front, rear = result.column("t"), result.column("z_rf"), result.column("z_rr")
    delay = Vehicle().wheelbase / 20.0
    hit_front = t[np.argmax(front > 0.01)]
    hit_rear = t[np.argmax(rear > 0.01)]
    assert hit_rear - hit_front == pytest.approx(delay, abs=0.011)
    assert 19.0 < hit_front < 20.5  # the custom road's first bump after ~20 s at 20 m/s


def test_liftoff_only_in_limited_and_nonlinear_modes():
    x = np.arange(0.0, 400.0, 0.05)
    # 0.2 m high, 2 m long: a 0.3 m one is refused in the complex model (its slope turns by 25° within a wheel's
    # diameter: docs/design.md, "Sharp edges")
    bump = 0.1 * (1 - np.cos(np.pi * (x - 100.0))) * ((x > 100.0) & (x < 102.0))
    bumpy = Road("bump", bump)
    linear = simulate(RunSpec(controller="passive", cargo=0.0, road=bumpy, duration=15.0, mode="linear"))
    assert linear.summary["tire_force_min"]["front"] < 0
    for mode in ("limited", "nonlinear"):
        result = simulate(RunSpec(controller="passive", cargo=0.0, road=bumpy, duration=15.0, mode=mode))
        assert result.summary["liftoff_time"]["front"] > 0
        assert result.summary["tire_force_min"]["front"] == 0.0
    # the constant-speed ledger closes to 0.5 % even over this bump (measured 0.14 %); the complex one, whose tire
    # acts along the normal of a road that tilts by up to 17° within 5 cm cells, to 1 % (measured 0.32 %)
    assert abs(result.summary["energy"]["balance_residual"]) < 0.01
    limited = simulate(RunSpec(controller="passive", cargo=0.0, road=bumpy, duration=15.0, mode="limited"))
    assert abs(limited.summary["energy"]["balance_residual"]) < 0.005


@pytest.mark.parametrize("mode", ["limited", "nonlinear"])
def test_force_and_power_limits_hold_at_every_step(mode):
    """A row every physics step (log_rate = 1/dt) over the custom road's bumps: at every step |F| ≤ the force limit
    and |F·v| ≤ P, F the force MuJoCo applied over the step (``act_force``) and v the suspension velocity at the
    step's start (``susp_vel``), the one the power limit reads (``mjsusp.laws.family.power_limited_force`` on the
    law's ``velocity_columns``, the suspension joints' velocity sensors; mjsusp/laws/lqr.py). MuJoCo's
    ``forcerange`` clamps exactly, so the force bound has no tolerance; the power limit sets F = ±P/|v|, and F·v
    rounds to within an ulp of P (measured: 1 ulp, 2.2e-16 of P), so 4 ulps hold it. Both limits bind."""
    spec = RunSpec(controller="ride_quality_quarter", cargo=18000.0, road="custom", duration=40.0, mode=mode)
    result = simulate(dataclasses.replace(spec, log_rate=1.0 / spec.dt))
    assert len(result.trace) == spec.nstep + 1  # every step
    design = load_design("ride_quality_quarter")
    for axle, suffix in enumerate("fr"):
        force, velocity = result.column(f"act_force_{suffix}"), result.column(f"susp_vel_{suffix}")
        limit = design.power_limits[axle]
        assert np.abs(force).max() <= design.force_limit
        power = np.abs(force * velocity)
        assert power.max() <= limit * (1.0 + 4.0 * np.finfo(float).eps)
        assert np.sum(power >= limit * (1.0 - 1e-9)) > 100, suffix  # steps at the power limit
        np.testing.assert_array_equal(result.column(f"act_power_{suffix}"), force * velocity)
    rear = result.column("act_force_r")
    assert np.sum(np.abs(rear) == design.force_limit) > 100  # steps at the force limit
    assert result.summary["peak"]["act_power_r"] == pytest.approx(design.power_limits[1], rel=1e-6)


def test_divergence_is_reported_with_time_and_quantity():
    run = prepare(RunSpec(controller="ride_quality_half", cargo=0.0, road="rough", duration=5.0, mode="linear"))
    broken = dataclasses.replace(run, law=dataclasses.replace(run.law, K=run.law.K * 300.0))
    with pytest.raises(SimulationDiverged, match=r"diverged at t = \d+\.\d+ s: \w+"):
        run_steps(broken, (TraceRecorder(), StatisticsRecorder(), EnergyRecorder()))
    with pytest.raises(SimulationDiverged, match=r"diverged (at|before) t = \d+\.\d+ s"):
        _simulate_batch([broken], 0, False)


@pytest.mark.parametrize(
    "changes, named",
    [
        ({"duration": 0.0}, "duration"),
        ({"speed": -3.0}, "speed"),
        ({"mode": "fast"}, "mode"),
        ({"dt": 0.05}, "dt"),
        ({"dt": 0.005, "controller": "heavily_road_holding_half"}, "too large"),
        ({"log_rate": 333.0}, "log-rate"),
        ({"controller": "comfy"}, "unknown controller"),
        ({"road": "iso-Z"}, "iso-Z"),
        ({"cargo": 20000.0}, "cargo"),
    ],
)
def test_bad_spec_raises_value_error(changes, named):
    spec = dataclasses.replace(RunSpec(mode="linear", duration=2.0), **changes)
    with pytest.raises(ValueError, match=named):
        prepare(spec)


def test_summary_json_round_trip(tmp_path, rough_runs):
    result = rough_runs[("ride_quality_half", "linear")]
    result.write(tmp_path / "out")
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["energy"]["actuator_f"] == pytest.approx(result.summary["energy"]["actuator_f"])
    header = (tmp_path / "out" / "trace.csv").read_text().splitlines()[0]
    assert header.split(",") == list(TRACE_COLUMNS)


@pytest.mark.parametrize("cargo", [0.0, 18000.0])
def test_initial_state_is_set_exactly(cargo):
    x0 = (0.02, -0.05, 0.004, 0.3, -0.015, 0.2, -0.003, -0.4)
    spec = RunSpec(
        mode="linear", controller="passive", cargo=cargo, road="iso-C", duration=0.1, initial_state=x0, seed=4
    )
    first = simulate(spec).trace[0]
    names = ("susp_defl_f", "thetadot", "tire_defl_f", "zdot_uf", "susp_defl_r", "zdot_cg", "tire_defl_r", "zdot_ur")
    measured = [first[TRACE_COLUMNS.index(n)] for n in names]
    np.testing.assert_allclose(measured, x0, rtol=1e-9, atol=1e-12)
    with pytest.raises(ValueError, match="initial_state must be None or 8 finite numbers.*got 7 values"):
        prepare(dataclasses.replace(spec, initial_state=(0.0,) * 7))


@pytest.mark.parametrize("mode", ["linear", "limited", "nonlinear"])
def test_a_run_without_the_visual_geoms_is_the_rendered_models_run_bit_for_bit(mode):
    spec = RunSpec(controller="ride_quality_half", cargo=9000.0, road="rough", duration=3.0, mode=mode, seed=2)
    headless, rendered = prepare(spec), prepare(spec, visuals=True)
    assert headless.truck_model.model.ngeom == 1 < rendered.truck_model.model.ngeom
    a, b = simulate_prepared(headless), simulate_prepared(rendered)
    assert a.trace.tobytes() == b.trace.tobytes()
    assert json.dumps(a.summary, sort_keys=True) == json.dumps(b.summary, sort_keys=True)
    assert json.dumps(simulate(spec).summary, sort_keys=True) == json.dumps(a.summary, sort_keys=True)


@pytest.mark.parametrize("mode", ["linear", "limited", "nonlinear"])
def test_the_runs_euler_step_is_implicitfasts_bit_for_bit(mode):
    import mujoco

    spec = RunSpec(controller="ride_quality_half", cargo=18000.0, road="rough", duration=3.0, mode=mode, seed=4)
    run = prepare(spec)
    assert run.truck_model.model.opt.integrator == mujoco.mjtIntegrator.mjINT_EULER
    model = copy.deepcopy(run.truck_model.model)
    model.opt.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    implicit = dataclasses.replace(run, truck_model=dataclasses.replace(run.truck_model, model=model))
    assert simulate_prepared(run).trace.tobytes() == simulate_prepared(implicit).trace.tobytes()
