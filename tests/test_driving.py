"""The complex model of chapter 4 (mode="nonlinear"): its force laws, its energy ledger and how the truck drives."""

import dataclasses
import math

import numpy as np
import pytest

from mjsusp.design.pitch_stability import pitch_stability
from mjsusp.laws.designs import load_design
from mjsusp.model import driving
from mjsusp.model.mjcf import hub_rest_height
from mjsusp.model.road import Road, make_road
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


# ------------------------------------------------------------------------------------------- driving runs


@pytest.fixture(scope="module")
def custom_runs():
    """The custom road at 20 m/s until the end of its rough section: passive empty, ride_quality_half at 18 t."""
    return {
        (controller, cargo): simulate(
            RunSpec(controller=controller, cargo=cargo, road="custom", speed=20.0, duration=duration, mode="nonlinear")
        )
        for controller, cargo, duration in (("passive", 0.0, 120.0), ("ride_quality_half", 18000.0, 125.0))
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


def test_wheels_leave_the_road_over_the_bumps_and_never_pull(custom_runs):
    # every physics step to just past the single bump at 20 s: with the hub beyond the free tire's reach (its
    # distance from the road along the road's normal) there is no tire force at all, damper included
    run, rows = driving_rows(
        RunSpec(controller="passive", cargo=0.0, road="custom", speed=20.0, duration=21.5, mode="nonlinear")
    )
    tm = run.truck_model
    rest = hub_rest_height(tm.truck)
    for axle, suffix in enumerate("fr"):
        normal = rows.column(f"normal_{suffix}")
        assert normal.min() >= 0.0
        free = rest + tm.tire_preload[axle] / tm.tire_stiffness[axle]
        airborne = rows.column(f"distance_{suffix}") > free + 1e-9
        assert airborne.sum() > 10  # steps
        assert np.all(normal[airborne] == 0.0) and np.all(rows.column(f"spring_{suffix}")[airborne] == 0.0)
        assert normal[~airborne].max() > 0.0
    liftoff = custom_runs[("passive", 0.0)].summary["liftoff_time"]
    assert liftoff["front"] > 0 and liftoff["rear"] > 0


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
    empty = custom_runs[("passive", 0.0)]
    assert empty.column("speed")[(empty.column("x") > 800.0) & (empty.column("x") < 1300.0)].min() > 19.5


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
    "controller, vehicle",
    [("passive", VEHICLE), ("road_holding_half", VEHICLE), ("ride_quality_half", _vehicle_with_cg_height(0.0))],
)
@pytest.mark.slow
def test_on_a_gentle_road_the_complex_model_stays_near_the_linear_one(controller, vehicle):
    # compared at the same distance along the road (the driving truck runs 0.3 % slower), every step logged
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
