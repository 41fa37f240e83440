"""The levelled designs (controllers/*_levelled.toml) in the complex model: integral action with anti-windup in the
loop (mjsusp.sim.kernel), the gains scheduled on the cargo the truck senses at rest (mjsusp.sim.prepare), and what
the issue asks them to show on the custom road (the slow tests)."""

from __future__ import annotations

import dataclasses
import importlib

import mujoco
import numpy as np
import pytest

from mjsusp.core.errors import InputError
from mjsusp.design.lqr import SCHEDULE_CARGOS, default_integral_weights
from mjsusp.design.pitch_stability import pitch_stability
from mjsusp.laws import lqr as lqr_law
from mjsusp.laws.designs import design_from_dict, load_design
from mjsusp.model import driving
from mjsusp.model.driving import DriveCommand as Command
from mjsusp.model.road import custom_events
from mjsusp.model.vehicle import HORSEPOWER, Vehicle
from mjsusp.rollout import RunSpec, prepare, simulate, simulate_many
from mjsusp.sim.fleet import Fleet, step_fleet
from mjsusp.sim.linearise import linearise

THESIS = (
    "ride_quality_quarter",
    "road_holding_quarter",
    "heavily_road_holding_quarter",
    "ride_quality_half",
    "ride_quality_pitch_half",
    "road_holding_half",
    "heavily_road_holding_half",
)
LEVELLED = tuple(f"{name}_levelled" for name in THESIS)
CARGOS = (0.0, 9000.0, 18000.0)
VEHICLE = Vehicle()
preparing = importlib.import_module("mjsusp.sim.prepare")  # the module (mjsusp.sim's "prepare" is its function)
INTEGRAL_SCALE = 25.0  # the shipped integral weights: each deflection's state weight × (5 rad/s)²


# ----------------------------------------------------------------------------------------------- the designs


@pytest.mark.parametrize("name", LEVELLED)
def test_shipped_levelled_designs(name):
    design = load_design(name)
    thesis = load_design(name.removesuffix("_levelled"))
    assert (design.approach, design.weights, design.variant) == (thesis.approach, thesis.weights, "physical")
    assert design.plant == "driving" and design.schedule == SCHEDULE_CARGOS
    assert design.integral == pytest.approx(tuple(INTEGRAL_SCALE * w for w in default_integral_weights(design.weights)))
    assert design.force_limit == 70000.0
    assert design.power_limits == pytest.approx((40 * HORSEPOWER, 75 * HORSEPOWER), rel=1e-6)
    assert thesis.plant == "standard" and thesis.integral is None and not thesis.scheduled  # the thesis's as they were


def test_schedule_keys_of_a_design_file():
    base = {"approach": "half", "weights": "ride_quality"}
    assert design_from_dict({**base, "schedule": True}, "s").schedule == SCHEDULE_CARGOS
    assert design_from_dict({**base, "schedule": True, "schedule_cargos": [0, 9000]}, "s").schedule == (0.0, 9000.0)
    assert design_from_dict(base, "s").schedule is None
    for extra, message in (
        ({"schedule": "yes"}, "true or false"),
        ({"schedule_cargos": [0, 9000]}, "needs schedule = true"),
        ({"schedule": True, "schedule_cargos": [9000, 0]}, "increase"),
        ({"schedule": True, "schedule_cargos": [0]}, "at least two"),
        ({"schedule": True, "schedule_cargos": [-1, 0]}, "≥ 0"),
    ):
        with pytest.raises(InputError, match=message):
            design_from_dict({**base, **extra}, "bad")
    with pytest.raises(InputError, match="active design"):
        design_from_dict({"approach": "passive", "schedule": True}, "bad")


@pytest.mark.parametrize("mode", ["linear", "limited"])
def test_integral_action_is_refused_at_constant_speed(mode):
    with pytest.raises(InputError, match=f"ride_quality_half_levelled has integral action.*not {mode}"):
        prepare(RunSpec(controller="ride_quality_half_levelled", cargo=0.0, road="flat", duration=1.0, mode=mode))
    scheduled_only = dataclasses.replace(load_design("ride_quality_half_levelled"), integral=None, plant="standard")
    run = prepare(RunSpec(controller=scheduled_only, cargo=9000.0, road="flat", duration=1.0, mode=mode))
    assert run.law.integral_gain is None and run.law.known_cargo == pytest.approx(9000.0)  # scheduling runs there


def test_levelled_designs_are_stable_on_the_complex_model_at_every_cargo():
    """The scheduled gains, integrators appended, closed on the complex model's own linearisation about levelled
    cruise at 20 m/s, every 1.5 t from 0 to 18 t; and the summary's check agrees at 0, 9 and 18 t."""
    designs = [load_design(name) for name in LEVELLED]
    for cargo in np.arange(0.0, 18000.1, 1500.0):
        lin = linearise(VEHICLE.loaded(cargo), level=True)
        for design in designs:
            gain, integral = design.law_gains(lin.truck)
            slowest = lin.eigenvalues(gain, integral).real.max()
            assert slowest < -0.4, f"{design.name} at {cargo:g} kg: {slowest:.3f} 1/s"
            if cargo in CARGOS:
                stability = pitch_stability(lin.truck, gain, integral)
                assert stability["stable"] and stability["max_real_part"] < -0.4  # (the complex model's slowest
                # may be the cruise's speed mode, −1.0…−2.3 1/s, which the driving plant does not hold)


def test_the_thesis_designs_pitch_stability_is_judged_as_before():
    truck = VEHICLE.loaded(18000.0)
    gain = load_design("ride_quality_half").feedback_gain(truck)
    assert pitch_stability(truck, gain) == pitch_stability(truck, gain, None)
    assert not pitch_stability(truck, gain)["stable"]


# --------------------------------------------------------------------------------------- the integrators


def test_the_integrators_level_a_steady_load():
    """At 18 t on a flat road the drive's own forces (drag, traction) push the suspensions: the driving-plant gains
    without integral action leave 48 and −17 mm; with it the truck rides at its static height."""
    design = load_design("ride_quality_half_levelled")
    plain = dataclasses.replace(design, integral=None, name="not levelled")
    specs = [RunSpec(controller=d, cargo=18000.0, road="flat", duration=10.0) for d in (design, plain)]
    levelled, unlevelled = simulate_many(specs, nthread=2)
    last = levelled.column("t") > 8.0
    for column in ("susp_defl_f", "susp_defl_r"):
        assert abs(levelled.column(column)[last].mean()) < 1e-4
        assert abs(unlevelled.column(column)[last].mean()) > 0.01
    law = levelled.summary["law"]
    assert law["integral"] and law["integral_held_time"] == [0.0, 0.0]
    # the integrators carry the steady force: −G_i·ξ is the actuators' force at the end
    holding = -np.array(law["integral_gain"]) @ np.array(law["integral_end"])
    forces = [levelled.column(f"act_force_{s}")[last].mean() for s in "fr"]
    np.testing.assert_allclose(holding, forces, rtol=0.05)
    assert unlevelled.summary["law"]["integral"] is False


def _one_truck(design, cargo=9000.0):
    run = prepare(RunSpec(controller=design, cargo=cargo, road="flat", duration=1.0))
    fleet = Fleet([run.truck_model], [run.law], [Command(20.0)], run.spec.dt)
    data = mujoco.MjData(run.truck_model.model)
    fleet.start(0, data)
    return run, fleet, data


def _step_forces(run, fleet, data):
    mujoco.mj_step1(run.truck_model.model, data)
    rows = np.zeros((1, len(driving.COLUMNS)))
    fleet.forces(0, data.qpos[None], data.qvel[None], data.sensordata[None], data.energy[None], data.M[None],
                 data.ctrl[None], data.qfrc_applied[None], data.xfrc_applied[None], rows, slice(0, 1))  # fmt: skip


@pytest.mark.parametrize("limit", ["force", "power"])
def test_anti_windup_holds_an_integrator_whose_actuator_is_at_its_limit(limit):
    """Conditional integration: ξ_f holds while the front command is clipped (by MuJoCo's force range, or by the
    power limit) and its increment would push the command further into the limit; otherwise ξ_f += dt·x1."""
    design = load_design("ride_quality_half_levelled")
    if limit == "force":
        design = dataclasses.replace(design, force_limit=100.0, name="100 N")
    run, fleet, data = _one_truck(design)
    tm, st, dt = run.truck_model, fleet.law_batch.state[0], run.spec.dt
    gain = run.law.integral_gain
    assert gain[0, 0] > 0  # a sagging body (x1 < 0) makes ξ fall and −G_i·ξ lift it
    for deflection, deeper in ((-0.001, True), (0.001, False)):
        fleet.start(0, data)
        st[lqr_law.XI_F] = -2.0  # −G_i·ξ pushes the front up: beyond 100 N, or beyond P/|v|
        data.qpos[tm.suspension_front.qpos] = deflection
        if limit == "power":
            data.qvel[tm.suspension_front.qvel] = 5.0  # P/|v| ≈ 6 kN
        _step_forces(run, fleet, data)
        front = data.ctrl[tm.actuator_front]
        if limit == "force":
            assert front > 100.0  # commanded beyond the force range, which MuJoCo applies
        else:
            assert front == pytest.approx(
                design.power_limits[0] / abs(data.sensordata[int(fleet.law_batch.params[0, lqr_law.VELOCITY_F])])
            )
        if deeper:  # x1 < 0: dt·x1 lowers ξ_f, −G_i·ξ_f rises: further into the upper limit
            assert st[lqr_law.XI_F] == -2.0 and st[lqr_law.HELD_F] == 1.0
        else:
            assert st[lqr_law.XI_F] == pytest.approx(-2.0 + dt * deflection, abs=1e-15)
            assert st[lqr_law.HELD_F] == 0.0
        assert st[lqr_law.XI_R] == pytest.approx(dt * float(data.qpos[tm.suspension_rear.qpos]), abs=1e-15)


def test_anti_windup_in_a_run_keeps_the_integrators_from_winding_up():
    """With a 100 N force range the actuators cannot carry the drive's steady load: the integrators hold at the
    limit for a while, and end where the unlimited truck's do instead of running away."""
    design = load_design("ride_quality_half_levelled")
    limited = dataclasses.replace(design, force_limit=100.0, name="100 N")
    specs = [RunSpec(controller=d, cargo=18000.0, road="flat", duration=10.0) for d in (design, limited)]
    free, held = (r.summary["law"] for r in simulate_many(specs, nthread=2))
    assert held["integral_held_time"][0] > 0.5 and free["integral_held_time"] == [0.0, 0.0]
    np.testing.assert_allclose(held["integral_end"], free["integral_end"], rtol=0.1)


def test_a_law_without_integral_action_leaves_the_integrators_alone():
    run, fleet, data = _one_truck("ride_quality_half", 0.0)
    data.qpos[run.truck_model.suspension_front.qpos] = 0.01
    _step_forces(run, fleet, data)
    assert fleet.law_batch.params[0, lqr_law.INTEGRAL] == 0.0 and fleet.integrators(0) is None
    assert not fleet.law_batch.state[
        0, [lqr_law.XI_F, lqr_law.XI_R, lqr_law.HELD_F, lqr_law.HELD_R, lqr_law.CLIMB]
    ].any()


def _collect(chunks, start, rows):
    chunks.append(rows.copy() if start == 0 else rows[1:].copy())


def test_a_batch_with_levelled_trucks_gives_each_its_run_alone_bit_for_bit():
    cases = [("ride_quality_half_levelled", 18000.0, "custom"), ("ride_quality_half", 18000.0, "custom"),
             ("road_holding_quarter_levelled", 4000.0, "iso-C")]  # fmt: skip
    specs = [RunSpec(controller=c, cargo=m, road=r, duration=1.5, seed=2) for c, m, r in cases]
    runs = [prepare(spec) for spec in specs]
    alone = []
    for run in runs:
        fleet = Fleet([run.truck_model], [run.law], [Command(20.0)], 0.001)
        chunks: list[np.ndarray] = []
        step_fleet(
            fleet, fleet.started(), run.spec.nstep, 700, 1, lambda _, start, rows, w, c=chunks: _collect(c, start, rows)
        )
        alone.append((np.vstack(chunks), fleet.integrators(0)))
    fleet = Fleet([r.truck_model for r in runs], [r.law for r in runs], [Command(20.0)] * 3, 0.001)
    together: list[list[np.ndarray]] = [[] for _ in runs]
    step_fleet(
        fleet, fleet.started(), runs[0].spec.nstep, 700, 2, lambda i, start, rows, _: _collect(together[i], start, rows)
    )
    for i, (rows, integrators) in enumerate(alone):
        np.testing.assert_array_equal(np.vstack(together[i]), rows)
        assert fleet.integrators(i) == integrators
    assert alone[1][1] is None and alone[0][1]["integral_end"] != [0.0, 0.0]


# -------------------------------------------------------------------------------------------- the schedule


@pytest.mark.parametrize("cargo", SCHEDULE_CARGOS + (6750.0, 13333.0))
def test_load_sensing_finds_the_cargo_within_2_percent(cargo):
    run = prepare(RunSpec(controller="passive", cargo=cargo, road="flat", duration=1.0, mode="linear"))
    assert preparing.sensed_cargo(run.truck_model) == pytest.approx(cargo, abs=0.02 * max(cargo, 1000.0))


def test_the_schedule_takes_the_cargo_the_truck_senses_not_the_spec_s(monkeypatch):
    """The law's gains are the schedule's at the cargo the static deflections give: here the sensors are made to
    read a 6 t truck's deflections while the truck carries 12 t."""
    design = load_design("road_holding_half_levelled")
    light = prepare(RunSpec(controller="passive", cargo=6000.0, road="flat", duration=1.0, mode="linear"))
    reading = preparing.static_deflections(light.truck_model)
    monkeypatch.setattr(preparing, "static_deflections", lambda truck_model: reading)
    preparing.clear_caches()  # what an earlier run of a 12 t truck sensed is kept
    run = prepare(RunSpec(controller=design, cargo=12000.0, road="flat", duration=1.0))
    assert run.law.known_cargo == pytest.approx(6000.0, rel=0.02)
    gain, integral = design.law_gains(run.truck_model.truck, run.law.known_cargo)
    np.testing.assert_array_equal(run.law.gain, gain)
    np.testing.assert_array_equal(run.law.integral_gain, integral)
    assert not np.allclose(run.law.gain, design.law_gains(run.truck_model.truck, 12000.0)[0])


def test_a_truck_senses_its_cargo_once_for_all_its_runs(monkeypatch):
    preparing.clear_caches()
    calls = []
    measure = preparing.static_deflections
    monkeypatch.setattr(preparing, "static_deflections", lambda truck_model: calls.append(1) or measure(truck_model))
    specs = [RunSpec(controller="ride_quality_quarter_levelled", cargo=9000.0, road=road, duration=1.0, seed=seed)
             for road, seed in (("flat", 0), ("iso-C", 1), ("iso-C", 2))]  # fmt: skip
    known = {prepare(spec).law.known_cargo for spec in specs}
    assert len(calls) == 1 and len(known) == 1
    assert known.pop() == pytest.approx(9000.0, rel=0.02)


def test_the_summary_says_which_cargo_the_law_used():
    result = simulate(RunSpec(controller="ride_quality_quarter_levelled", cargo=13500.0, road="flat", duration=1.0))
    law = result.summary["law"]
    assert law["scheduled"] and law["integral"] and law["design_cargo"] is None
    assert law["cargo_estimated"] == pytest.approx(13500.0, rel=0.02) and law["cargo_used"] == law["cargo_estimated"]
    assert law["schedule_cargos"] == list(SCHEDULE_CARGOS) and len(law["integral_end"]) == 2
    assert result.summary["design_cargo"] is None
    thesis = simulate(RunSpec(controller="ride_quality_half", cargo=0.0, road="flat", duration=1.0, mode="linear"))
    assert thesis.summary["law"] == {
        "scheduled": False,
        "cargo_estimated": None,
        "design_cargo": 18000.0,
        "cargo_used": 18000.0,
        "schedule_cargos": None,
        "integral": False,
        "integral_gain": None,
    }


@pytest.mark.parametrize("name", LEVELLED)
def test_the_applied_gains_follow_the_cargo(name):
    empty, full = (prepare(RunSpec(controller=name, cargo=m, road="flat", duration=1.0)).law for m in (0.0, 18000.0))
    assert not np.allclose(empty.gain, full.gain, rtol=0.01)
    assert not np.allclose(empty.integral_gain, full.integral_gain, rtol=0.01)


# ------------------------------------------------------------------------- on the custom road (the bounds)

DURATION = 125.0  # s: the custom road up to its rough section at 20 m/s, the ramp's steady part at every cargo
FLAT, RAMP = (100.0, 380.0), (850.0, 1250.0)  # m of road under the CG: the lead-in, the ramp's constant grade
FLAT_BOUND, RAMP_BOUND = 0.005, 0.020  # m, mean deflection from static
RIDE_QUALITY = ("ride_quality_quarter", "ride_quality_half", "ride_quality_pitch_half")
#: measured: road_holding_quarter's weights (Table 5.1) raise the front tire deflection above passive's on the
#: custom road's rough section, its thesis design at constant speed too (limited, rough road, 40 s: 7.7 against
#: 4.3 mm at every cargo); over this run 5.41 against 4.47 mm at 9 t and 5.14 against 4.03 mm at 18 t.
TIRE_SHORTFALL = {("road_holding_quarter_levelled", 9000.0), ("road_holding_quarter_levelled", 18000.0)}


@pytest.fixture(scope="module")
def custom_runs():
    """Every levelled design and passive at 0, 9 and 18 t, cruise at 20 m/s on the custom road, one batch."""
    names = (*LEVELLED, "passive")
    specs = [RunSpec(controller=n, cargo=m, road="custom", duration=DURATION) for n in names for m in CARGOS]
    return {(s.controller, s.cargo): r for s, r in zip(specs, simulate_many(specs))}


def _cg_position(result):
    return VEHICLE.loaded(result.spec.cargo).cg_to_rear + result.column("x")


def _mean_deflections(result, window):
    position = _cg_position(result)
    keep = (position >= window[0]) & (position <= window[1])
    assert keep.sum() > 100, window
    return [float(result.column(f"susp_defl_{s}")[keep].mean()) for s in "fr"]


@pytest.mark.slow
@pytest.mark.parametrize("cargo", CARGOS)
@pytest.mark.parametrize("name", LEVELLED)
def test_levelled_designs_ride_at_their_static_height(custom_runs, name, cargo):
    result = custom_runs[(name, cargo)]
    assert result.summary["driving"]["pitch_stability"]["stable"]
    flat, ramp = _mean_deflections(result, FLAT), _mean_deflections(result, RAMP)
    assert max(map(abs, flat)) <= FLAT_BOUND, f"lead-in {np.round(np.multiply(flat, 1e3), 1)} mm"
    assert max(map(abs, ramp)) <= RAMP_BOUND, f"ramp {np.round(np.multiply(ramp, 1e3), 1)} mm"
    lead_in = _cg_position(result) + VEHICLE.loaded(cargo).cg_to_front < custom_events()["single_bump"][0]
    for side in "fr":
        assert not result.column(f"bushing_force_{side}")[lead_in].any(), f"on the {side} bushing on the lead-in"


def _beats_passive(custom_runs, name, cargo):
    result, passive = custom_runs[(name, cargo)], custom_runs[("passive", cargo)]
    if name.removesuffix("_levelled") in RIDE_QUALITY:
        return result.summary["rms"]["zddot_cg"] < passive.summary["rms"]["zddot_cg"]
    return all(result.summary["rms"][f"tire_defl_{s}"] < passive.summary["rms"][f"tire_defl_{s}"] for s in "fr")


@pytest.mark.slow
@pytest.mark.parametrize(
    "name, cargo",
    [
        pytest.param(n, m, marks=pytest.mark.xfail(strict=True, reason="front tire deflection above passive's"))
        if (n, m) in TIRE_SHORTFALL
        else (n, m)
        for n in LEVELLED
        for m in CARGOS
    ],
)
def test_levelled_designs_do_what_their_weights_ask_better_than_passive(custom_runs, name, cargo):
    """Ride-quality designs below passive RMS heave acceleration, road-holding ones below passive RMS tire
    deflection (front and rear), over the same run."""
    assert _beats_passive(custom_runs, name, cargo)


@pytest.mark.slow
@pytest.mark.parametrize("name", LEVELLED)
def test_the_gains_applied_differ_between_the_empty_and_the_full_truck(custom_runs, name):
    empty, full = (custom_runs[(name, m)].summary for m in (0.0, 18000.0))
    assert not np.allclose(empty["gain"], full["gain"], rtol=0.01)
    assert empty["law"]["cargo_estimated"] == pytest.approx(0.0, abs=50.0)
    assert full["law"]["cargo_estimated"] == pytest.approx(18000.0, rel=0.02)
