"""The timestep refusal (laws/controller.check_timestep) names the real cause: the step only where a tenth of it
holds the loop and the continuous loop is stable; a design that does not hold the truck, a truck the model does not
take, a road too high for MuJoCo's controls, or cargo beyond the tires, each by name."""

import dataclasses

import numpy as np
import pytest

from mjsusp.core.errors import InputError
from mjsusp.laws.controller import check_timestep, feedback_law
from mjsusp.laws.designs import load_design
from mjsusp.model.mjcf import TruckModel
from mjsusp.model.road import Road, flat_road
from mjsusp.model.vehicle import Vehicle
from mjsusp.rollout import RunSpec, prepare, simulate
from mjsusp.sim.checks import mujoco_warnings_collected
from mjsusp.sim.prepare import check_tire_controls

NO_ROAD = (np.zeros(1), np.zeros(1))


def refusal(design: str, vehicle: Vehicle, cargo: float, road: Road, dt: float = 0.001) -> str:
    """check_timestep's message for ``design`` on ``vehicle`` with ``cargo`` over ``road`` (built without the run's
    checks, so that a truck they refuse can be looked at), or '' where it takes the step."""
    truck_model = TruckModel.build(vehicle.loaded(cargo), road, timestep=dt, damping="control", rollout_sensors=True)
    z = truck_model.road_height(truck_model.wheel_x(0.0)[0])
    law = feedback_law(truck_model, load_design(design), (np.full(1, z), np.full(1, z)), NO_ROAD, False)
    try:
        with mujoco_warnings_collected():  # MuJoCo would print its own warning (a control beyond its bound)
            check_timestep(load_design(design), truck_model, law, dt)
    except InputError as error:
        return str(error)
    return ""


def test_a_step_too_large_is_named_with_a_smaller_dt():
    spec = RunSpec(controller="heavily_road_holding_half", cargo=9000.0, road="flat", duration=0.1, mode="linear")
    with pytest.raises(InputError) as info:
        prepare(dataclasses.replace(spec, dt=0.002))
    assert str(info.value) == (
        "dt 0.002 s is too large for heavily_road_holding_half: the sampled closed loop is unstable (spectral radius "
        "1.66; fastest closed-loop pole 713 rad/s); use a smaller --dt"
    )
    prepare(spec)  # 1 ms holds it


def test_a_design_that_does_not_hold_the_truck_is_not_blamed_on_the_step():
    # ride_quality_half's gains on a truck with 500 kN s/m front dampers (the vehicle file's highest): unstable in
    # continuous time (its linear half car's pole at +36 1/s); the passive truck and skyhook take it (skyhook at 1 ms,
    # passive only at 0.25 ms: its dampers' explicit step needs it, c/m = 1800 1/s on the front axle)
    vehicle = vehicle_with(front={"suspension_damping": 5e5})
    spec = RunSpec(
        controller="ride_quality_half", cargo=0.0, road="flat", duration=0.1, mode="limited", vehicle=vehicle
    )
    with pytest.raises(InputError) as info:
        prepare(spec)
    message = str(info.value)
    assert message.startswith(
        "ride_quality_half does not hold this truck with 0 kg of cargo (sprung mass 7257.4 kg): its closed loop is "
        "unstable in continuous time too (the linear half car's pole +3"
    ), message
    assert "whatever the timestep" in message and "smaller --dt" not in message
    prepare(dataclasses.replace(spec, controller="skyhook"))
    with pytest.raises(InputError, match=r"^dt 0\.001 s is too large for passive: .*; use a smaller --dt$"):
        prepare(dataclasses.replace(spec, controller="passive"))
    prepare(dataclasses.replace(spec, controller="passive", dt=0.00025))


def vehicle_with(**sections) -> Vehicle:
    vehicle = Vehicle()
    for section, keys in sections.items():
        vehicle = dataclasses.replace(vehicle, **{section: dataclasses.replace(getattr(vehicle, section), **keys)})
    return vehicle


def test_an_absurd_cargo_is_not_blamed_on_the_step():
    # 18 000 t (a vehicle whose max_mass allowed it: now out of range): MuJoCo's truck under ride_quality_half
    # grows in a slow mode, +0.017 1/s at 1 ms and at 0.1 ms alike, while its linear half car is stable
    huge = vehicle_with(cargo={"max_mass": 1.8e7})
    message = refusal("ride_quality_half", huge, 1.8e7, flat_road(50.0))
    assert message.startswith(
        "the MuJoCo truck under ride_quality_half is unstable whatever the timestep, with 1.8e+07 kg of cargo (sprung "
        "mass 1.80073e+07 kg) on a road at z = 0 m: a slow mode grows at 0.017 1/s"
    ), message
    assert "smaller --dt" not in message
    assert refusal("ride_quality_half", huge, 18000.0, flat_road(50.0)) == ""
    with pytest.raises(InputError, match=r"cargo\.max_mass = 1\.8e\+07 is out of range \(0, 100000\] kg"):
        RunSpec(vehicle=huge, cargo=1.8e7, road="flat", duration=1.0).check()


def test_a_road_too_high_for_mujoco_s_controls_is_named():
    # a tire's control is kt·z_road + bt·ż_road + its load: at 10 km 1.68e10 N, beyond MuJoCo's 1e10, which it zeroed
    # (the truck then fell through its tires: the sampled loop's radius was 1, and the step was blamed)
    high = Road("high", np.full(2001, 10_000.0), 0.05)
    message = refusal("passive", Vehicle(), 0.0, high)
    assert message == (
        "the road's height 10000 m is beyond what the tire_front actuator's control can take: 1.68e+10 N at rest, "
        "beyond MuJoCo's bound 1e+10 (it would zero it); shift the road's heights toward 0"
    )
    for mode in ("linear", "limited"):
        with pytest.raises(InputError) as info:
            prepare(RunSpec(controller="passive", road=high, duration=1.0, mode=mode))
        assert str(info.value) == (
            "road high is too high for the front tire of a constant-speed run: at z = 10000 m (t = 0 s) its control "
            "kt·z + bt·dz/dt + load would be 1.68e+10 N, beyond MuJoCo's bound 1e+10 (it would zero it); this "
            "truck's linear and limited modes take roads within ±2976 m (shift the road's heights toward 0, or use "
            "--mode nonlinear)"
        )
    result = simulate(RunSpec(controller="passive", road=high, duration=1.0, mode="nonlinear"))
    assert abs(result.summary["energy"]["balance_residual"]) < 1e-3  # the complex model applies its tire forces


def test_the_tire_control_bound_is_exact():
    spec = RunSpec(controller="passive", road="flat", duration=0.01, mode="linear")
    tm = prepare(spec).truck_model
    kt, load = tm.tire_stiffness[1], tm.tire_preload[1]
    top = (1e10 - load) / kt  # the rear tire's highest road, m
    heights = np.array([[0.0, top], [0.0, top]])
    check_tire_controls(tm, heights, np.zeros((2, 2)), 0.001)
    heights[1, 1] = np.nextafter(top, np.inf) + 1e-6  # a control past 1e10 (its rounding at 1e10 is 2e-6 N)
    with pytest.raises(InputError, match=r"at z = 2976\.\d+ m \(t = 0\.001 s\) .* would be 1e\+10 N"):
        check_tire_controls(tm, heights, np.zeros((2, 2)), 0.001)


def test_cargo_beyond_what_the_tires_carry_is_named(cli, tmp_path):
    path = tmp_path / "soft.toml"
    path.write_text("[cargo]\nmax_mass = 100000\n[rear]\ntire_stiffness = 2e5\n")
    args = ("simulate", "--controller", "passive", "--road", "flat", "--duration", "1", "--vehicle", str(path))
    result = cli(*args, "--cargo", "100000", "--mode", "linear", "--out", str(tmp_path / "run"))
    assert result.returncode == 2 and len(result.stderr.strip().splitlines()) == 1
    assert (
        "cargo 100000 kg is more than this truck's tires carry: at rest its rear tire (rear.tire_stiffness 200000 "
        "N/m, 945.3 kN) would be compressed 4.73 m, beyond its wheel's radius 0.413 m" in result.stderr
    ), result.stderr
    assert "--dt" not in result.stderr
    result = cli(*args, "--cargo", "0", "--mode", "linear", "--out", str(tmp_path / "run"))  # 0.24 m: it carries that
    assert result.returncode == 0, result.stderr
    result = cli(*args[:7], "--cargo", "18000000", "--out", str(tmp_path / "run"))
    assert result.returncode == 2 and "cargo mass 1.8e+07 kg is outside 0..18000 kg (cargo.max_mass)" in result.stderr
