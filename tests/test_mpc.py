"""Model predictive control (mjsusp.design.mpc, mjsusp.laws.mpc): the design file, the condensed plan's identity
with the sampled LQR, the traces every horizon gives without a limit binding, the limits at every step, the plans'
QPs against an independent solver, the fallback, and the shipped designs alone and batched."""

from __future__ import annotations

import dataclasses
from dataclasses import replace

import mujoco
import numpy as np
import pytest
import scipy.optimize

from mjsusp.core.errors import InputError
from mjsusp.design import mpc as plan_module
from mjsusp.design.lqr import design_gains
from mjsusp.laws import mpc
from mjsusp.laws.batch import LawBatch
from mjsusp.laws.designs import load_design
from mjsusp.rollout import RunSpec, simulate, simulate_many
from mjsusp.sim.prepare import prepare


def _at(name: str, **settings) -> object:
    design = load_design(name)
    label = name + "".join(f"_{k}{v}" for k, v in settings.items() if v is not None)
    if "horizon" in settings:  # a move a step
        settings.setdefault("blocks", None)
    settings = replace(design.parameters.settings, **settings)
    return replace(design, name=label, parameters=replace(design.parameters, settings=settings))


def test_an_mpc_file_is_read_and_checked(tmp_path):
    design = load_design("ride_quality_half_mpc")
    assert (design.approach, design.gain_approach, design.weights.name) == ("mpc", "half", "ride_quality")
    blocks = (1, 1, 1, 1, 2, 2, 2, 4, 4, 8, 8, 16, 16, 32, 32, 40, 40, 40)
    assert design.parameters.settings == plan_module.MpcSettings(
        horizon=250, rate=1000.0, travel=0.095, penalty=1e4, blocks=blocks
    )
    assert load_design("ride_quality_half_preview_mpc").parameters.settings.horizon == 50
    path = tmp_path / "m.toml"
    for body, message in (
        ('approach = "mpc"\nweights = "ride_quality"\n[mpc]\nhorizon = 0\n', r"mpc.horizon = 0 is outside 1..100"),
        ('approach = "mpc"\nweights = "ride_quality"\n[mpc]\nhorizon = 2.5\n', "mpc.horizon must be a whole number"),
        ('approach = "mpc"\nweights = "ride_quality"\n[mpc]\nreach = 1\n', "unknown key mpc.reach"),
        ('approach = "mpc"\nweights = "ride_quality"\n[mpc]\nhorizon = 250\n', "is more than 100 moves: give mpc.b"),
        (
            'approach = "mpc"\nweights = "ride_quality"\n[mpc]\nhorizon = 5\nblocks = [2, 2]\n',
            r"mpc.blocks sum to 4 steps, not the horizon's 5",
        ),
        (
            'approach = "mpc"\nweights = "ride_quality"\n[mpc]\nhorizon = 2\nblocks = [2, 0]\n',
            "mpc.blocks must be whole numbers of steps ≥ 1, got 0",
        ),
        ('approach = "mpc"\nweights = "ride_quality"\n[mpc]\nblocks = "20"\n', "mpc.blocks must be a list"),
        ('approach = "mpc"\nweights = "ride_quality"\n[mpc]\nclimb = 1\n', "mpc.climb must be true or false"),
        ('approach = "mpc"\nweights = "ride_quality"\n[mpc]\nterminal = "none"\n', "mpc.terminal must be one of"),
        ('approach = "mpc"\nweights = "ride_quality"\n[mpc]\nrate = 5.0\n', r"mpc.rate = 5 is outside 10..2000"),
        ('approach = "mpc"\nweights = "ride_quality"\nvariant = "thesis"\n', "plans on the physical half car"),
        ('approach = "mpc"\n[mpc]\nweights = "ride_quality"\n[weights]\n', "weights given twice"),
    ):
        path.write_text(body)
        with pytest.raises(InputError, match=message):
            load_design(str(path))
    path.write_text('approach = "mpc"\n[mpc]\nweights = "road_holding"\nrate = 300.0\n')  # the spelling
    assert load_design(str(path)).weights.name == "road_holding"
    with pytest.raises(InputError, match=r"mpc.rate = 300 Hz is not a whole number of physics steps"):
        simulate(RunSpec(controller=str(path), road="flat", duration=0.1, mode="linear"))


@pytest.mark.parametrize("horizon, blocks", [(1, None), (5, None), (20, None), (50, None), (50, (1, 2, 7, 40))])
def test_with_no_constraint_active_the_first_move_is_the_sampled_lqr(horizon, blocks):
    """The condensed plan's unconstrained first move is −K·x₀, K the sampled cost's discrete LQR (python-control's
    dlqr), at every horizon and with its moves blocked: the terminal cost is the infinite horizon's cost-to-go and
    the moves are the LQR's corrections."""
    lqr = design_gains("half", "ride_quality", 18000.0).designs[0]
    plan = plan_module.condensed_plan(
        lqr, plan_module.MpcSettings(horizon=horizon, blocks=blocks), plan_module.suspension_velocity_rows(lqr)
    )
    np.testing.assert_allclose(plan.unconstrained_gain(), -plan.K, rtol=1e-8, atol=1e-9 * np.abs(plan.K).max())
    assert np.linalg.cond(plan.H) < 1e5  # the decision's units keep DAQP's factorisation well conditioned


@pytest.mark.slow
def test_every_horizon_gives_horizon_ones_trace_when_no_limit_binds():
    """linear mode (no force or power limit) on ISO C at 9 t, the road taken as level (``climb = false``): horizons
    5, 20 and 50, and 50 in 4 blocked moves, give horizon 1's trace to 1e-6 of each column's range (DAQP's
    tolerance; measured 1e-11); at 1 kHz horizon 1 lies within the step's O(dt) of
    the continuous-time LQR of the same weights (their gains differ by 4.4 %; measured: the states and
    accelerations within 5.2 % of their range, zddot_cg the largest; the powers, products of two of them, within
    10.7 %, damper_power_r), its cost 2.3 % below (the LQR of the cost as the loop samples it)."""
    designs = [_at("ride_quality_half_mpc", horizon=h, rate=200.0, climb=False) for h in (1, 5, 20, 50)]
    designs.append(_at("ride_quality_half_mpc", horizon=50, rate=200.0, climb=False, blocks=(1, 2, 7, 40)))
    runs = simulate_many([RunSpec(controller=d, cargo=9000.0, road="iso-C", mode="linear", duration=5.0)
                          for d in designs], progress=False)  # fmt: skip
    reference = runs[0].trace
    span = np.ptp(reference, axis=0) + 1e-300
    for run in runs[1:]:
        assert (np.abs(run.trace - reference).max(axis=0) / span).max() < 1e-6
        assert run.summary["law"]["mpc"]["qp_failures"] == 0
    fast = _at("ride_quality_half_mpc", horizon=1, rate=1000.0, climb=False)
    one, lqr = simulate_many([RunSpec(controller=d, cargo=9000.0, road="iso-C", mode="linear", duration=5.0)
                              for d in (fast, load_design("ride_quality_half"))], progress=False)  # fmt: skip
    difference = dict(
        zip(one.columns, np.abs(one.trace - lqr.trace).max(axis=0) / (np.ptp(lqr.trace, axis=0) + 1e-300))
    )
    assert max(v for k, v in difference.items() if "power" not in k) < 0.06 and max(difference.values()) < 0.12
    assert one.summary["cost"] < lqr.summary["cost"]


@pytest.mark.slow
def test_the_limits_hold_at_every_step_and_travel_stays_in_the_bushings():
    """limited mode over the custom road at 18 t, a row every physics step: |F| ≤ 70 kN and |F·v| ≤ P at every
    step (as the LQR's test holds them), and the travel within the soft limit (0.1 m) to 3 mm where the clipped
    LQR travels 167 mm; the preview MPC's cost below the clipped LQR's."""
    specs = [RunSpec(controller=name, cargo=18000.0, road="custom", duration=40.0, mode="limited", log_rate=1000.0)
             for name in ("ride_quality_half_preview_mpc", "ride_quality_half")]  # fmt: skip
    planned, clipped = simulate_many(specs, progress=False)
    design = load_design("ride_quality_half_preview_mpc")
    for axle, suffix in enumerate("fr"):
        force, velocity = planned.column(f"act_force_{suffix}"), planned.column(f"susp_vel_{suffix}")
        assert np.abs(force).max() <= design.force_limit
        assert np.abs(force * velocity).max() <= design.power_limits[axle] * (1 + 4 * np.finfo(float).eps)
    assert np.abs(planned.column("susp_defl_f")).max() < 0.103 < 0.15 < np.abs(clipped.column("susp_defl_f")).max()
    assert planned.summary["cost"] < clipped.summary["cost"]


def _snapshot_plan(name, push: float):
    """A plan made from a real sensor snapshot: the truck's model at rest on the custom road, its body pushed down
    at ``push`` m/s against its axles (the suspensions compressing at that speed), the law's step called once; its
    QP's data as the law left them."""
    run = prepare(RunSpec(controller=name, cargo=18000.0, road="custom", duration=1.0, mode="limited"))
    batch = LawBatch([run.law], [run.truck_model], run.spec.dt)
    tm = run.truck_model
    data = mujoco.MjData(tm.model)
    tm.set_initial_state(data, 0.0, 0.0, 0.0)
    data.qvel[tm.heave.qvel] = push
    data.qvel[tm.suspension_front.qvel] = data.qvel[tm.suspension_rear.qvel] = push
    mujoco.mj_forward(tm.model, data)
    sensors = np.array(data.sensordata)
    road = np.zeros((batch.road.shape[1], 4))
    out = np.zeros(6)
    params, state = batch.params[0], batch.state[0]
    mpc.step(0, run.spec.dt, sensors, sensors, road, params, state, out)
    return params, state


@pytest.mark.parametrize("push", [-0.2, -1.5])
def test_a_recorded_plans_qp_is_the_one_an_independent_solver_finds(push):
    """The shipped plan's QP (its H and its travel and force rows from the params, f and the bounds the law built)
    solved again by scipy's SLSQP, a solver of another kind: the same minimiser to 1e-5 of the bounds' scale and the
    same objective to 1e-6; with the suspension compressing at 1.5 m/s the first move's power bound P/|v| is
    active, and DAQP's solution has no residual."""
    params, state = _snapshot_plan("ride_quality_half_mpc", push)
    nz, moves = int(params[mpc.NZ]), int(params[mpc.MOVES])
    rows = 6 * moves
    H = mpc._block(params, mpc.AT_H, nz, nz)
    G = mpc._block(params, mpc.AT_G, rows, nz)
    x0, W, f, bupper, blower, sense, z, lam, _, predicted, work = mpc._buffers(params, state)
    lower = blower[nz:] > -1e29  # the force rows; the travel rows are one-sided
    objective = lambda v: 0.5 * v @ H @ v + f @ v  # noqa: E731
    result = scipy.optimize.minimize(
        objective, np.zeros(nz), jac=lambda v: H @ v + f, method="SLSQP",
        bounds=list(zip(np.maximum(blower[:nz], -1e6), np.minimum(bupper[:nz], 1e6))),
        constraints=[{"type": "ineq", "fun": lambda v: bupper[nz:] - G @ v, "jac": lambda v: -G},
                     {"type": "ineq", "fun": lambda v: (G @ v - blower[nz:])[lower], "jac": lambda v: G[lower]}],
        options={"ftol": 1e-14, "maxiter": 1000},
    )  # fmt: skip
    assert result.success
    first = slice(nz + 4 * moves, nz + 4 * moves + 2)  # the first move's force rows
    np.testing.assert_allclose(z, result.x, atol=1e-5 * max(1.0, np.abs(bupper[first]).max()))
    assert objective(z) == pytest.approx(objective(result.x), rel=1e-6, abs=1e-9)
    assert mpc.residual(H, f, G, bupper, blower, nz, z) < 1e-9
    held = state[mpc.HELD_F : mpc.HELD_R + 1]
    # the force held is the first move's row: its bounds are ±b − the offset, so the offset is −their mean
    offset = -(bupper[first] + blower[first]) / 2
    np.testing.assert_allclose(held / mpc.FORCE_UNIT, G[4 * moves : 4 * moves + 2] @ z + offset, rtol=1e-9)
    if push == -1.5:
        power = params[mpc.POWER_F : mpc.POWER_R + 1] / np.abs(predicted[:2])
        assert np.any(np.isclose(np.abs(held), power, rtol=1e-9))


@pytest.mark.slow
def test_a_plan_past_its_iteration_limit_falls_back_to_the_clipped_lqr():
    """With DAQP held to one iteration, the custom road's bumps at 18 t make plans fail; they take the clipped
    sampled LQR, the run goes on within the limits, and the summary counts them."""
    design = _at("ride_quality_half_mpc", iterations=1, rate=200.0)
    result = simulate(RunSpec(controller=design, cargo=18000.0, road="custom", duration=30.0, mode="limited"))
    plans = result.summary["law"]["mpc"]
    assert 0 < plans["qp_failures"] < plans["plans"] == 30.0 / 0.005 + 1
    assert np.abs(result.column("act_force_f")).max() <= 70000.0


@pytest.mark.slow
@pytest.mark.parametrize(
    ("names", "mode"),
    [
        (("ride_quality_half_mpc", "road_holding_half_preview_mpc"), "limited"),
        (("ride_quality_half_levelled_mpc",), "nonlinear"),
    ],
)
def test_the_shipped_mpc_designs_run_alone_and_batched_bit_for_bit(names, mode):
    specs = [RunSpec(controller=name, cargo=cargo, road="custom", mode=mode, duration=3.0) for name in names
             for cargo in (0.0, 18e3)]  # fmt: skip
    batched = simulate_many(specs, progress=False)
    for spec, together in zip(specs, batched):
        alone = simulate(spec, progress=False)
        assert np.array_equal(alone.trace, together.trace), spec.controller
        plans, batched_plans = alone.summary["law"]["mpc"], together.summary["law"]["mpc"]
        timed = ("solve_time_mean", "solve_time_max")  # the solver's clock, not the run's outcome
        assert {k: v for k, v in plans.items() if k not in timed} == {
            k: v for k, v in batched_plans.items() if k not in timed
        }


def test_a_levelled_mpc_design_runs_in_the_complex_model_only():
    with pytest.raises(InputError, match="only the complex model runs"):
        simulate(RunSpec(controller="ride_quality_half_levelled_mpc", road="flat", duration=0.1, mode="limited"))
    spec = dataclasses.replace(RunSpec(controller="ride_quality_half_levelled_mpc", road="flat", duration=0.5))
    summary = simulate(spec, progress=False).summary
    assert summary["law"]["scheduled"] and summary["law"]["mpc"]["plans"] == 501  # 0.5 s at 1 kHz
    assert len(summary["law"]["integral_end"]) == 2
