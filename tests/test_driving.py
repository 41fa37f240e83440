"""The complex model of chapter 4 (mode="nonlinear"): its force laws, its energy ledger and how the truck drives."""

import dataclasses
import math

import numpy as np
import pytest
from conftest import assert_quoted

from mjsusp.design.pitch_stability import pitch_stability
from mjsusp.laws.designs import load_design
from mjsusp.model import driving
from mjsusp.model.mjcf import hub_rest_height
from mjsusp.model.road import Road, make_road
from mjsusp.model.road_profiles import CustomLayout, custom_events
from mjsusp.model.vehicle import GRAVITY, HORSEPOWER, Vehicle
from mjsusp.rollout import RunSpec, prepare, run_recorded, simulate

VEHICLE = Vehicle()


def assert_slip_is_a_loss(result):
    """The slip losses of a driving run are dissipations: at least 0 on each axle."""
    energy = result.summary["energy"]
    assert energy["slip_f"] >= 0.0 and energy["slip_r"] >= 0.0, (energy["slip_f"], energy["slip_r"])


class _Rows:
    """Every physics step's row of a driving run (``driving.COLUMNS``)."""

    def __init__(self):
        self.parts = []

    def record(self, run, chunk):
        first = 0 if chunk.start == 0 else 1  # a later chunk's first row was the previous chunk's last
        self.parts.append(chunk.sensordata[first:].copy())

    def column(self, name):
        return np.concatenate([part[:, driving.INDEX[name]] for part in self.parts])


def driving_rows(spec):
    """The prepared run of ``spec`` and its rows at every physics step."""
    run = prepare(spec)
    rows = _Rows()
    run_recorded(run, [rows])
    return run, rows


# ------------------------------------------------------------------------------------------------ force laws


def test_engine_map_has_the_dt_530_peaks():
    engine = VEHICLE.engine
    assert engine.peak_torque == 1288.0
    assert engine.peak_power / HORSEPOWER == pytest.approx(310.0, abs=0.5)
    assert driving.full_load_torque(engine, 1300.0) == 1288.0
    assert driving.full_load_torque(engine, 100.0) == engine.torques[0]  # a torque converter below the map
    assert driving.full_load_torque(engine, 2600.0) == 0.0  # past the governor
    assert driving.full_load_torque(engine, 1900.0) == pytest.approx(0.5 * (1190.0 + 1100.0))


def test_slip_force_follows_eqs_4_8_and_4_9():
    mu, kmax, vmin = 0.7, 0.3, 1.0
    normal = 40_000.0
    # linear region: F = μ·N·κ/κmax with κ = v_slip/v
    force, kappa, slope = driving.slip_force(normal, 0.2, 20.0, mu, kmax, vmin)
    assert kappa == pytest.approx(0.01) and force == pytest.approx(mu * normal * 0.01 / kmax)
    assert slope == pytest.approx(mu * normal / (kmax * 20.0))
    # saturation at ±μ·N beyond κmax, no slope there
    force, kappa, slope = driving.slip_force(normal, -8.0, 20.0, mu, kmax, vmin)
    assert (force, kappa, slope) == (-mu * normal, -0.4, 0.0)
    # Appendix N's regularisation: below vmin the ratio divides by vmin, and |κ| ≤ 1
    assert driving.slip_force(normal, 0.1, 0.01, mu, kmax, vmin)[1] == pytest.approx(0.1)
    assert driving.slip_force(normal, 50.0, 0.0, mu, kmax, vmin)[1] == 1.0
    # no normal force, no traction
    assert driving.slip_force(0.0, 0.5, 20.0, mu, kmax, vmin)[0] == 0.0
    # reversing: the force follows the slip velocity's sign, whichever way the truck rolls
    assert driving.slip_force(normal, -0.2, -20.0, mu, kmax, vmin)[0] < 0


def test_rolling_resistance_eq_4_7_and_none_off_the_road():
    tire = VEHICLE.tire
    normal = 50_000.0
    expected = (
        tire.rolling_c1
        + tire.rolling_c2 * normal
        + tire.rolling_c3 * normal / tire.pressure
        + (tire.rolling_c4 * normal**2 / tire.pressure)
    )
    assert driving.rolling_resistance(normal, VEHICLE) == pytest.approx(expected)
    assert 0.005 < expected / normal < 0.01  # a truck tire's coefficient
    assert driving.rolling_resistance(0.0, VEHICLE) == 0.0


def test_drag_eq_4_5_and_bushing_excess():
    aero = VEHICLE.aero
    assert driving.drag_force(VEHICLE, 20.0) == pytest.approx(0.5 * 0.8 * 5.2 * aero.air_density * 400.0)
    assert driving.drag_force(VEHICLE, -20.0) == -driving.drag_force(VEHICLE, 20.0)
    assert driving.bushing_excess(0.05, 0.1) == 0.0
    assert driving.bushing_excess(0.13, 0.1) == pytest.approx(0.03)
    assert driving.bushing_excess(-0.12, 0.1) == pytest.approx(-0.02)


def test_gearbox_shifts_on_engine_speed_and_load():
    wheel = 20.0 / VEHICLE.rear.wheel_radius
    top = len(VEHICLE.driveline.gear_ratios) - 1
    assert driving.starting_gear(VEHICLE, wheel) == top
    assert driving.engine_speed(VEHICLE, top, wheel) == pytest.approx(1301.5, abs=0.1)
    assert driving.starting_gear(VEHICLE, 1.0 / VEHICLE.rear.wheel_radius) == 0
    assert driving.shifted_gear(VEHICLE, 3, wheel, demand=200.0) == 4  # light load: up
    assert driving.shifted_gear(VEHICLE, top, wheel, demand=5000.0) == top - 1  # kick-down
    assert driving.shifted_gear(VEHICLE, top, wheel, demand=900.0) == top  # can give it: stays
    slow = 8.0 / VEHICLE.rear.wheel_radius
    assert driving.shifted_gear(VEHICLE, top, slow, demand=0.0) == top - 1  # below the downshift speed


def test_pitch_stability_of_spring_cancelling_designs():
    # The weight of a CG 0.6 m above the hubs overturns the truck in pitch at h·Ms·g N m/rad; passive springs
    # hold it, the quarter-car ride-quality gains (about 31 kN m/rad left) do not, the half-car ones hold up
    # to 9 t and fail at 18 t; with the CG at the hubs' height nothing overturns.
    for cargo in (0.0, 9000.0, 18000.0):
        truck = VEHICLE.loaded(cargo)
        passive = pitch_stability(truck, load_design("passive").feedback_gain(truck))
        assert passive["stable"] and passive["pitch_stiffness"] > 20 * passive["overturning_stiffness"]
        assert passive["overturning_stiffness"] == pytest.approx(0.6 * truck.sprung_mass * GRAVITY)
        quarter = pitch_stability(truck, load_design("ride_quality_quarter").feedback_gain(truck))
        assert not quarter["stable"] and quarter["pitch_stiffness"] < quarter["overturning_stiffness"]
    half = load_design("ride_quality_half")
    assert pitch_stability(VEHICLE.loaded(9000.0), half.feedback_gain(VEHICLE.loaded(9000.0)))["stable"]
    assert not pitch_stability(VEHICLE.loaded(18000.0), half.feedback_gain(VEHICLE.loaded(18000.0)))["stable"]
    low = dataclasses.replace(VEHICLE, body=dataclasses.replace(VEHICLE.body, cg_above_hubs=0.0)).loaded(18000.0)
    assert pitch_stability(low, load_design("ride_quality_quarter").feedback_gain(low))["stable"]
    # README, the complex model: 100 kN·m/rad (half car) and 31 kN·m/rad (quarter car) of static pitch stiffness
    # left, against h·Ms·g = 43 kN·m/rad empty and 149 kN·m/rad at 18 t
    for cargo in (0.0, 9000.0, 18000.0):
        truck = VEHICLE.loaded(cargo)
        for design, quoted in (("ride_quality_half", "100"), ("ride_quality_quarter", "31")):
            stiffness = pitch_stability(truck, load_design(design).feedback_gain(truck))["pitch_stiffness"]
            assert_quoted((stiffness / 1e3, quoted, f"{design}'s static pitch stiffness (kN·m/rad) at {cargo:g} kg"))
    for cargo, quoted in ((0.0, "43"), (18000.0, "149")):
        truck = VEHICLE.loaded(cargo)
        overturning = pitch_stability(truck, load_design("passive").feedback_gain(truck))["overturning_stiffness"]
        assert_quoted((overturning / 1e3, quoted, f"h·Ms·g (kN·m/rad) at {cargo:g} kg"))


def test_the_complex_models_constants_are_the_ones_readme_quotes():
    """README, the complex model: μ = 0.7, κmax = 0.3, v_min 1 m/s; 1288 N·m and 310 hp; 3.49…0.65, final drive
    4.33; C_D 0.8, A 5.2 m², ρ 1.204 kg/m³; bushings beyond ±0.1 m, ten times the spring's stiffness; ±70 kN,
    40/75 hp; the CG 0.6 m above the hubs."""
    tire, line, aero, bushings = VEHICLE.tire, VEHICLE.driveline, VEHICLE.aero, VEHICLE.bushings
    assert (tire.friction_coefficient, tire.slip_saturation, tire.slip_speed_min) == (0.7, 0.3, 1.0)
    assert VEHICLE.engine.peak_torque == 1288.0
    assert_quoted((VEHICLE.engine.peak_power / HORSEPOWER, "310", "the engine's peak power (hp)"))
    assert (line.gear_ratios[0], line.gear_ratios[-1], len(line.gear_ratios), line.final_drive) == (3.49, 0.65, 6, 4.33)
    assert (aero.drag_coefficient, aero.frontal_area, aero.air_density) == (0.8, 5.2, 1.204)
    assert bushings.travel_front == bushings.travel_rear == 0.1
    for stiffness, axle in ((bushings.stiffness_front, VEHICLE.front), (bushings.stiffness_rear, VEHICLE.rear)):
        assert_quoted((stiffness / axle.suspension_stiffness, "10", "the bushing's stiffness over the spring's"))
    for name in ("ride_quality_half", "ride_quality_quarter", "road_holding_half", "heavily_road_holding_half"):
        design = load_design(name)
        assert design.force_limit == 70e3
        for limit, quoted in zip(design.power_limits, ("40", "75")):
            assert_quoted((limit / HORSEPOWER, quoted, f"{name}'s power limit (hp)"))
    assert VEHICLE.body.cg_above_hubs == 0.6


# ------------------------------------------------------------------------------------------- driving runs


@pytest.fixture(scope="module")
def custom_runs():
    """The custom road at 20 m/s past the end of its rough section, 125 s (README's and ``mjsusp validate``'s runs):
    passive empty, ride_quality_half at 18 t."""
    return {
        (controller, cargo): simulate(
            RunSpec(controller=controller, cargo=cargo, road="custom", speed=20.0, duration=125.0, mode="nonlinear")
        )
        for controller, cargo in (("passive", 0.0), ("ride_quality_half", 18000.0))
    }


@pytest.mark.slow
def test_energy_ledger_of_the_whole_truck_closes_on_the_custom_road(custom_runs):
    for result in custom_runs.values():
        energy = result.summary["energy"]
        assert abs(energy["balance_residual"]) < 0.005
        assert_slip_is_a_loss(result)
        for name in (
            "engine",
            "drag",
            "rolling_f",
            "rolling_r",
            "slip_r",
            "damper_f",
            "damper_r",
            "tire_damper_f",
            "tire_damper_r",
        ):
            assert energy[name] > 0, name
        # the ramp lifts the truck 38.5 m: the potential energy it gains is the engine's to pay
        truck = VEHICLE.loaded(result.spec.cargo)
        mass = truck.sprung_mass + truck.front.unsprung_mass + truck.rear.unsprung_mass
        rise = energy["potential_end"] - energy["potential_start"]
        assert rise == pytest.approx(mass * GRAVITY * 38.5, rel=0.01)
        assert energy["engine"] > rise + energy["drag"]
    active = custom_runs[("ride_quality_half", 18000.0)].summary["energy"]
    assert active["actuator_f"] != 0 and active["actuator_r"] != 0


@pytest.mark.slow
def test_the_ledger_closes_as_readme_quotes_over_the_custom_road(custom_runs):
    """README, the complex model: the ledger closes to 1e-4 of the energy dissipated over the 2.4 km custom road,
    passive empty (−4e-5) and ride_quality_half at 18 t (−2e-5), 125 s each (``balance_residual``, as
    ``mjsusp validate`` reports it)."""
    for key, result in custom_runs.items():
        energy = result.summary["energy"]
        gap = energy["stored_change"] - (energy["supplied"] - energy["dissipated"])
        assert abs(gap) < 1e-4 * energy["dissipated"], key
        assert energy["balance_residual"] == pytest.approx(gap / energy["energy_scale"], rel=1e-9)
    assert_quoted(
        *(
            (custom_runs[key].summary["energy"]["balance_residual"], quoted, f"the ledger's residual of {key}")
            for key, quoted in ((("passive", 0.0), "-4e-5"), (("ride_quality_half", 18000.0), "-2e-5"))
        )
    )


@pytest.mark.slow
def test_the_ledgers_residual_falls_with_the_step_as_readme_quotes():
    """README, the complex model: ride_quality_half, empty, custom road (125 s): the residual −1.5e-4 at 2 ms,
    −2.8e-5 at 1 ms, −5.5e-6 at 0.5 ms; the engine's work over the road 7.220 MJ at each step."""
    runs = {
        dt: simulate(
            RunSpec(controller="ride_quality_half", cargo=0.0, road="custom", duration=125.0, mode="nonlinear", dt=dt)
        ).summary["energy"]
        for dt in (0.002, 0.001, 0.0005)
    }
    residuals = [abs(energy["balance_residual"]) for energy in runs.values()]
    assert residuals[0] > residuals[1] > residuals[2]  # it falls with the step
    figures = []
    for (dt, energy), residual, work in zip(
        runs.items(), ("-1.5e-4", "-2.8e-5", "-5.5e-6"), ("7.220", "7.220", "7.220")
    ):
        figures.append((energy["balance_residual"], residual, f"the residual at {dt * 1e3:g} ms"))
        figures.append((energy["engine"] / 1e6, work, f"the engine's work (MJ) at {dt * 1e3:g} ms"))
    assert_quoted(*figures)


def test_drag_and_rolling_losses_match_their_laws_at_steady_speed():
    result = simulate(
        RunSpec(controller="passive", cargo=0.0, road="flat", speed=20.0, duration=10.0, mode="nonlinear")
    )
    energy, drive = result.summary["energy"], result.summary["driving"]
    speed = result.column("speed")[200:]
    assert energy["drag"] == pytest.approx(
        driving.drag_force(VEHICLE, float(np.mean(speed))) * drive["distance"], rel=0.01
    )
    front, rear = VEHICLE.loaded(0.0).static_axle_loads
    rolling = (driving.rolling_resistance(front, VEHICLE) + driving.rolling_resistance(rear, VEHICLE)) * drive[
        "distance"
    ]
    assert energy["rolling_f"] + energy["rolling_r"] == pytest.approx(rolling, rel=0.01)
    assert abs(energy["balance_residual"]) < 1e-3
    assert_slip_is_a_loss(result)


@pytest.mark.slow
@pytest.mark.parametrize("cargo", [0.0, 18000.0])
def test_cruise_control_holds_20_m_s_on_a_flat_road(cargo):
    result = simulate(
        RunSpec(controller="passive", cargo=cargo, road="flat", speed=20.0, duration=30.0, mode="nonlinear")
    )
    t, speed = result.column("t"), result.column("speed")
    assert np.all(np.abs(speed[t > 5.0] - 20.0) < 0.1)
    assert result.summary["driving"]["gears_used"] == [6]
    assert_slip_is_a_loss(result)
    steady = speed[t > 20.0]
    assert np.ptp(steady) < 1e-6  # settled: the PD's steady error
    if cargo == 0.0:  # README: "a PD's steady error: 0.043 m/s at 0 kg"
        assert_quoted((20.0 - float(np.mean(steady)), "0.043", "cruise control's steady error at 0 kg (m/s)"))


def test_wheels_leave_the_road_over_the_bumps_and_never_pull(custom_runs):
    """Every physics step over all six bumps of the custom road (single, double, triple: ``custom_events``), to
    20 m past the last with the rear wheel: each wheel leaves the road over each bump, and with the hub beyond the
    free tire's reach (its distance from the road along the road's normal) there is no tire force at all, damper
    included; the tire force is never negative. README: the empty truck's wheels leave the road front 0.9 s, rear
    2.5 s in all."""
    layout, events = CustomLayout(), custom_events()
    starts = [
        events[name][0] + i * layout.bump_pitch
        for name, count in (("single_bump", 1), ("double_bump", 2), ("triple_bump", 3))
        for i in range(count)
    ]
    assert len(starts) == 6 and starts[-1] + layout.bump_length == events["triple_bump"][1]
    past = events["triple_bump"][1] + 20.0  # the rear wheel starts over the road's first sample, x = 0
    spec = RunSpec(controller="passive", cargo=0.0, road="custom", speed=20.0, duration=past / 20.0, mode="nonlinear")
    run, rows = driving_rows(spec)
    tm = run.truck_model
    rest = hub_rest_height(tm.truck)
    for axle, suffix in enumerate("fr"):
        normal, hub = rows.column(f"normal_{suffix}"), rows.column(f"hub_x_{suffix}")
        assert normal.min() >= 0.0
        assert hub.min() < starts[0] and hub.max() > events["triple_bump"][1] + 10.0
        free = rest + tm.tire_preload[axle] / tm.tire_stiffness[axle]
        airborne = rows.column(f"distance_{suffix}") > free + 1e-9
        for start in starts:  # the wheel over this bump, until the next one's start
            over = (hub >= start) & (hub < start + layout.bump_pitch)
            assert (airborne & over).sum() > 50, (suffix, start)  # steps: 0.05 s or more off the road
        assert np.all(normal[airborne] == 0.0) and np.all(rows.column(f"spring_{suffix}")[airborne] == 0.0)
        assert normal[~airborne].max() > 0.0
    liftoff = simulate(spec).summary["liftoff_time"]
    for suffix, side, quoted in (("f", "front", "0.9"), ("r", "rear", "2.5")):
        # the summary's lift-off time is the steps without tire force, and the whole road's is the bumps'
        assert liftoff[side] == pytest.approx((rows.column(f"normal_{suffix}") <= 0.0).sum() * spec.dt, abs=2 * spec.dt)
        whole = custom_runs[("passive", 0.0)].summary["liftoff_time"][side]
        assert whole >= liftoff[side]
        assert_quoted((whole, quoted, f"the empty truck's {side} wheel's time off the road over the custom road (s)"))


def test_limited_mode_tires_push_nothing_off_the_road():
    # the limited mode's tire actuator: force exactly 0 at every step where the hub is beyond the free tire's
    # reach (before, its damper pushed a wheel coming down across the gap: up to 1.2 kN front, 2.9 kN rear)
    result = simulate(
        RunSpec(
            controller="passive", cargo=0.0, road="custom", speed=20.0, duration=21.5, mode="limited", log_rate=1000.0
        )
    )
    truck = VEHICLE.loaded(0.0)
    for suffix, axle, load in (
        ("f", truck.front, truck.static_axle_loads[0]),
        ("r", truck.rear, truck.static_axle_loads[1]),
    ):
        force = result.column(f"tire_force_{suffix}")
        airborne = result.column(f"tire_defl_{suffix}") > load / axle.tire_stiffness + 1e-9
        assert airborne.sum() > 10
        assert force.min() >= 0.0 and np.all(force[airborne] == 0.0)
    assert abs(result.summary["energy"]["balance_residual"]) < 1e-3


def test_force_and_power_limits_hold_at_every_step(custom_runs):
    result = custom_runs[("ride_quality_half", 18000.0)]
    design = load_design("ride_quality_half")
    peak = result.summary["peak"]  # over every physics step
    for axle, suffix in enumerate("fr"):
        assert peak[f"act_force_{suffix}"] <= design.force_limit * (1 + 1e-9)
        assert peak[f"act_power_{suffix}"] <= design.power_limits[axle] * (1 + 1e-9)
    assert max(peak["act_force_f"], peak["act_force_r"]) == pytest.approx(design.force_limit)  # it binds


def test_the_truck_climbs_the_ramp_losing_speed_and_recovers(custom_runs):
    result = custom_runs[("ride_quality_half", 18000.0)]
    x, speed, gear = result.column("x"), result.column("speed"), result.column("gear")
    on_ramp = (x > 800.0) & (x < 1300.0)
    assert speed[on_ramp].min() < 15.0  # 310 hp cannot hold 20 m/s up 7 % with 25 t
    assert gear[on_ramp].min() <= 4  # it shifts down
    assert speed[x > 1800.0].min() > 19.0 and gear[-1] == 6  # and back up on the level road
    # README, the complex model: the 7 % ramp slows the empty truck to 19.8 m/s in sixth and the 18 t truck to
    # 12.3 m/s in third, both back to 20 m/s on the level (within the cruise control's 0.1 m/s at the end)
    start, end = custom_events()["ramp"]
    figures = []
    for key, quoted, top in ((("passive", 0.0), "19.8", 6), (("ride_quality_half", 18000.0), "12.3", 3)):
        run = custom_runs[key]
        x, speed, gear = run.column("x"), run.column("speed"), run.column("gear")
        ramp = (x > start) & (x < end + CustomLayout().gap)  # the ramp and the level after it
        slowest = int(np.argmin(np.where(ramp, speed, np.inf)))
        assert gear[slowest] == gear[ramp].min() == top, key
        assert abs(speed[-1] - 20.0) < 0.1 and gear[-1] == 6, key
        figures.append((speed[slowest], quoted, f"the slowest speed up the ramp of {key} (m/s)"))
    assert_quoted(*figures)


def _ramp_road() -> Road:
    """20 m level, a 30 m vertical curve, then 7 % up (150 m), on the 5 cm grid."""
    x = 0.05 * np.arange(4001)
    grade, start, curve = 0.07, 20.0, 30.0
    z = np.where(
        x < start,
        0.0,
        np.where(x < start + curve, grade * (x - start) ** 2 / (2 * curve), grade * (x - start - 0.5 * curve)),
    )
    return Road("ramp", z, 0.05, 0.0, None, "7 % ramp")


@pytest.mark.slow
@pytest.mark.parametrize("cargo", [0.0, 18000.0])
def test_engine_off_the_truck_stops_on_the_ramp_and_rolls_back(cargo):
    result = simulate(
        RunSpec(
            controller="passive",
            cargo=cargo,
            road=_ramp_road(),
            speed=12.0,
            duration=30.0,
            mode="nonlinear",
            engine_off_at=0.0,
        )
    )
    t, x, speed = result.column("t"), result.column("x"), result.column("speed")
    assert result.summary["energy"]["engine"] == 0.0
    assert speed[-1] < -2.0 and x[-1] < x.max() - 10.0  # it has stopped and rolls back down
    # up the grade it slows by about g·sin(atan 0.07) (drag and rolling add a little), down it speeds up by less
    rolling_up = (x > 60.0) & (speed > 2.0)
    slope_up = -np.polyfit(t[rolling_up], speed[rolling_up], 1)[0]
    assert slope_up == pytest.approx(GRAVITY * math.sin(math.atan(0.07)), rel=0.15)
    rolling_down = (x > 60.0) & (speed < -1.0)
    slope_down = -np.polyfit(t[rolling_down], speed[rolling_down], 1)[0]
    assert 0.5 * slope_up < slope_down < slope_up
    assert abs(result.summary["energy"]["balance_residual"]) < 0.005
    assert_slip_is_a_loss(result)


def _vehicle_with_cg_height(height: float) -> Vehicle:
    return dataclasses.replace(VEHICLE, body=dataclasses.replace(VEHICLE.body, cg_above_hubs=height))


@pytest.mark.parametrize(
    "controller, vehicle, quoted",
    [
        ("passive", VEHICLE, "5.5"),
        ("road_holding_half", VEHICLE, "4.2"),
        ("heavily_road_holding_half", VEHICLE, "1.8"),
        ("ride_quality_half", _vehicle_with_cg_height(0.0), "2.3"),
    ],
)
@pytest.mark.slow
def test_on_a_gentle_road_the_complex_model_stays_near_the_linear_one(controller, vehicle, quoted):
    """Compared at the same distance along the road (the driving truck runs 0.3 % slower), every step logged, on
    ``mjsusp validate``'s road and runs: heave-acceleration NRMSE within validate's 10 %, and README's figure (the
    complex model: 5.5 % passive, 4.2 % road_holding_half, 1.8 % heavily_road_holding_half on ISO B at 9 t; with
    ``cg_above_hubs = 0`` ride_quality_half within 2.3 %) to its quoted precision."""
    road = make_road("iso-B", 600.0, 0)
    runs = {
        mode: simulate(
            RunSpec(
                controller=controller,
                cargo=9000.0,
                road=road,
                speed=20.0,
                duration=20.0,
                mode=mode,
                vehicle=vehicle,
                log_rate=1000.0,
            )
        )
        for mode in ("linear", "nonlinear")
    }
    x_linear, linear = runs["linear"].column("x"), runs["linear"].column("zddot_cg")
    x_driving, driving_heave = runs["nonlinear"].column("x"), runs["nonlinear"].column("zddot_cg")
    keep = (x_linear > 20.0) & (x_linear < x_driving[-1])
    error = np.interp(x_linear[keep], x_driving, driving_heave) - linear[keep]
    nrmse = math.sqrt(np.mean(error**2) / np.mean(linear[keep] ** 2))
    assert nrmse < 0.10
    assert_slip_is_a_loss(runs["nonlinear"])
    assert_quoted((100.0 * nrmse, quoted, f"the heave-acceleration NRMSE (%) of {controller} against the linear mode"))


def test_driving_options_are_checked():
    with pytest.raises(ValueError, match="engine-torque needs mode nonlinear"):
        RunSpec(mode="limited", engine_torque=300.0).check()
    with pytest.raises(ValueError, match="engine-off-at"):
        RunSpec(mode="nonlinear", engine_off_at=float("nan")).check()
    with pytest.raises(ValueError, match="initial state"):
        RunSpec(mode="nonlinear", initial_state=(0.0,) * 8).check()


def test_the_truck_leaving_the_road_is_reported():
    from mjsusp.core.errors import SimulationDiverged

    short = Road("short", np.zeros(1001))  # 50 m: the truck needs 200
    with pytest.raises(SimulationDiverged, match="end of road short"):
        simulate(RunSpec(controller="passive", road=short, speed=20.0, duration=10.0, mode="nonlinear"))


def test_a_held_throttle_accelerates_the_truck_in_its_gears():
    # full throttle (2000 N m asked, the map gives at most 1288) from 5 m/s: it accelerates and shifts up
    result = simulate(
        RunSpec(
            controller="passive",
            road=make_road("flat", 800.0),
            speed=5.0,
            duration=30.0,
            mode="nonlinear",
            engine_torque=2000.0,
        )
    )
    drive = result.summary["driving"]
    assert drive["speed_end"] > 20.0 and drive["gears_used"][0] == 1 and len(drive["gears_used"]) >= 4
    assert np.all(result.column("engine_torque") <= VEHICLE.engine.peak_torque)
    rpm, gear = result.column("engine_speed"), result.column("gear")
    top = len(VEHICLE.driveline.gear_ratios)
    assert np.all(rpm[gear < top] <= VEHICLE.driveline.upshift_speed + 100.0)  # within a step's shift
    assert np.all(rpm <= VEHICLE.engine.speeds[-1])  # in top gear the governor holds it
    assert abs(result.summary["energy"]["balance_residual"]) < 1e-3
    assert_slip_is_a_loss(result)


def test_the_shift_logic_starts_from_the_first_demand():
    # 1000 N m held from 10 m/s: the low-passed demand starts at 1000, not at 0 (a light load, which shifted up
    # after 14 ms); the truck stays in its starting gear until the engine reaches the upshift speed (2.4 s)
    result = simulate(
        RunSpec(
            controller="passive",
            road=make_road("flat", 200.0),
            speed=10.0,
            duration=3.0,
            mode="nonlinear",
            engine_torque=1000.0,
            log_rate=1000.0,
        )
    )
    gear, rpm, t = result.column("gear"), result.column("engine_speed"), result.column("t")
    first_shift = int(np.argmax(gear != gear[0]))
    assert gear[0] == driving.starting_gear(VEHICLE, 10.0 / VEHICLE.rear.wheel_radius) + 1
    assert first_shift > 0 and t[first_shift] > 2.0 and gear[first_shift] == gear[0] + 1
    assert rpm[first_shift - 1] >= VEHICLE.driveline.upshift_speed - 50.0
    assert_slip_is_a_loss(result)


def test_with_18_t_on_the_rough_road_the_slip_loss_is_a_loss():
    # the rear slip is stiff at cruising speed with 18 t (k·dt/m = 0.22): with its implicit part a moment on
    # the wheel without the force on the hub this run booked slip_r = −2677 J
    result = simulate(
        RunSpec(controller="ride_quality_half", cargo=18000.0, road="rough", duration=10.0, mode="nonlinear")
    )
    energy = result.summary["energy"]
    assert_slip_is_a_loss(result)
    assert energy["slip_r"] > 100.0
    assert abs(energy["balance_residual"]) < 1e-3


def test_a_coast_down_s_resistance_is_the_sum_of_its_forces():
    # 18 t, engine off from 20 m/s on a flat road. The chassis, axles and wheels lose momentum at the rate of
    # drag + rolling resistance, (m·dv/dt + Σ J·dω/dt / r) = −(D + Σ F_roll), when the slip force on the hub is
    # the one whose moment turns the wheel: with the slip's implicit part on the wheel only, 2.8 N (0.1 %) of
    # resistance went missing over these 8 s.
    run, rows = driving_rows(
        RunSpec(
            controller="passive",
            cargo=18000.0,
            road="flat",
            speed=20.0,
            duration=10.0,
            mode="nonlinear",
            engine_off_at=0.0,
        )
    )
    dt = run.spec.dt
    model = run.truck_model.model
    mass = float(model.body_subtreemass[model.body("chassis").id])
    first, last = 2000, len(rows.column("x")) - 1  # from 2 s, past the start's settling
    span = (last - first) * dt
    window = slice(first, last)
    wheels, rolling = 0.0, 0.0
    for suffix, axle in (("f", run.truck_model.truck.front), ("r", run.truck_model.truck.rear)):
        spin = rows.column(f"spin_{suffix}") - rows.column("thetadot")  # the wheel's angular velocity
        radius, inertia = axle.wheel_radius, axle.wheel_inertia
        moments = np.sum(
            -radius * rows.column(f"traction_{suffix}")[window] + rows.column(f"rolling_torque_{suffix}")[window]
        )
        # the wheel turns under the slip force's moment and the rolling resistance's, to rounding
        assert inertia * (spin[last] - spin[first]) == pytest.approx(moments * dt, rel=1e-9)
        wheels += inertia * (spin[last] - spin[first]) / radius
        rolling += -np.mean(rows.column(f"rolling_torque_{suffix}")[window]) / radius
    speed = rows.column("speed")
    resistance = -(mass * (speed[last] - speed[first]) + wheels) / span
    forces = np.mean(rows.column("drag_force")[window]) + rolling
    assert resistance == pytest.approx(forces, rel=2e-5)
    assert 2000.0 < forces < 4000.0
