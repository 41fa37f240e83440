"""The complex model's force laws stated once (mjsusp/model/force_laws.py) and the power limit
(mjsusp.laws.controller), against
independent statements."""

from __future__ import annotations

import bisect
import math

import numpy as np
import pytest

from mjsusp.model import driving, force_laws
from mjsusp.model.vehicle import Vehicle

VEHICLE = Vehicle()


@pytest.mark.parametrize("rpm", [0.0, 600.0, 700.0, 1199.9, 1200.0, 1350.0, 2099.0, 2500.0, 2500.1, 9000.0, math.nan])
def test_map_torque_interpolates_the_map_and_holds_its_ends(rpm):
    engine = VEHICLE.engine
    speeds, torques = np.array(engine.speeds), np.array(engine.torques)
    got = force_laws.map_torque(speeds, torques, len(speeds), rpm)
    if math.isnan(rpm):  # no number in, none out
        assert math.isnan(got)
        return
    expected = 0.0 if rpm > speeds[-1] else float(np.interp(rpm, speeds, torques))  # np.interp holds the ends
    assert got == pytest.approx(expected, rel=1e-14, abs=1e-12)
    i = min(max(bisect.bisect_right(engine.speeds, rpm) - 1, 0), len(speeds) - 2)
    assert min(torques[i], torques[i + 1]) - 1e-9 <= got <= max(torques[i], torques[i + 1]) + 1e-9 or got == 0.0
    assert driving.full_load_torque(engine, rpm) == got  # the vehicle-object form is this one


def test_a_map_padded_past_its_points_reads_only_its_points():
    speeds, torques = np.array([1000.0, 2000.0, 0.0, 0.0]), np.array([500.0, 300.0, 0.0, 0.0])
    assert force_laws.map_torque(speeds, torques, 2, 1500.0) == 400.0
    assert (
        force_laws.map_torque(speeds, torques, 2, 2000.0) == 300.0
        and force_laws.map_torque(speeds, torques, 2, 2001.0) == 0.0
    )


def test_engine_rpm_is_the_wheels_speed_through_the_gearbox():
    assert force_laws.engine_rpm(2.0, 4.0, math.pi) == pytest.approx(2.0 * 4.0 * 30.0)  # π rad/s = 30 rpm
    line = VEHICLE.driveline
    assert driving.engine_speed(VEHICLE, 5, 40.0) == force_laws.engine_rpm(line.gear_ratios[5], line.final_drive, 40.0)


def test_shifting_up_down_kick_down_and_light_load():
    line, engine = VEHICLE.driveline, VEHICLE.engine
    ratios = np.array(line.gear_ratios)

    def shift(gear, rpm, demand):
        wheel = rpm / (ratios[gear] * line.final_drive * force_laws.RPM)
        speeds, torques = np.array(engine.speeds), np.array(engine.torques)
        return force_laws.shifted_gear_on(
            ratios, len(ratios), line.final_drive, line.upshift_speed, line.downshift_speed, line.light_load_share,
            speeds, torques, len(speeds), gear, wheel, demand,
        )  # fmt: skip

    assert shift(2, line.upshift_speed + 10.0, 0.0) == 3  # over the upshift speed
    assert shift(2, line.downshift_speed - 10.0, 0.0) == 1  # under the downshift speed
    assert shift(len(ratios) - 1, line.upshift_speed + 10.0, 0.0) == len(ratios) - 1  # no gear above the top
    assert shift(0, line.downshift_speed - 10.0, 0.0) == 0
    mid = 0.5 * (line.upshift_speed + line.downshift_speed)
    assert shift(2, mid, 1e6) == 1  # kick-down: more torque asked than the map gives, the lower gear in range
    assert shift(2, mid, 10.0) in (2, 3)
    for gear, rpm, demand in [(2, mid, 1e6), (3, mid, 10.0), (1, 1500.0, 400.0)]:
        wheel = rpm / (ratios[gear] * line.final_drive * force_laws.RPM)
        assert driving.shifted_gear(VEHICLE, gear, wheel, demand) == shift(gear, rpm, demand)


def test_road_point_interpolates_the_segment_and_holds_the_ends():
    heights = np.array([0.0, 0.1, 0.3, 0.2])
    x0, spacing = 10.0, 0.5
    for x in np.linspace(10.0, 11.49, 37):
        z, slope = force_laws.road_point(heights, x0, 1.0 / spacing, len(heights) - 2, x)
        assert z == pytest.approx(float(np.interp(x, x0 + spacing * np.arange(4), heights)), abs=1e-15)
        i = int((x - x0) / spacing)
        assert slope == pytest.approx((heights[i + 1] - heights[i]) / spacing)
    assert force_laws.road_point(heights, x0, 2.0, 2, 9.0) == (0.0, 0.0)
    assert force_laws.road_point(heights, x0, 2.0, 2, 12.0) == (0.2, 0.0)


def test_rolling_force_is_eq_4_7_and_zero_off_the_road():
    tire = VEHICLE.tire
    normal = 50_000.0
    expected = tire.rolling_c1 + tire.rolling_c2 * normal + tire.rolling_c3 * normal / tire.pressure
    expected += tire.rolling_c4 * normal**2 / tire.pressure
    assert driving.rolling_resistance(normal, VEHICLE) == pytest.approx(expected, rel=1e-14)
    assert force_laws.rolling_force(1.0, 2.0, 3.0, 4.0, 5.0, 0.0) == 0.0
    assert force_laws.rolling_force(1.0, 2.0, 3.0, 4.0, 5.0, -1.0) == 0.0


def test_the_compiled_laws_are_their_python_statements():
    args = (40_000.0, 0.3, 19.0, 0.8, 0.15, 1.0)
    assert force_laws.slip_force(*args) == force_laws.slip_force.py_func(*args)
    assert force_laws.bushing_excess(0.12, 0.1) == force_laws.bushing_excess.py_func(0.12, 0.1) == pytest.approx(0.02)
    assert driving.slip_force is force_laws.slip_force and driving.bushing_excess is force_laws.bushing_excess


def test_the_power_limit_is_numpys_clip_of_the_force_to_p_over_v():
    from mjsusp.laws.controller import VELOCITY_EPSILON, power_limited_force

    generator = np.random.default_rng(11)
    forces = np.concatenate([generator.normal(scale=5e4, size=400), [1e5, -1e5, 0.0, math.nan, 3.0]])
    speeds = np.concatenate([generator.normal(scale=0.5, size=400), [0.0, 1e-12, math.nan, 0.2, -0.1]])
    limit = 29_828.0
    bound = limit / np.maximum(np.abs(speeds), VELOCITY_EPSILON)  # an independent statement: numpy's clip
    expected = np.clip(forces, -bound, bound)
    got = np.array([power_limited_force(float(f), float(v), limit) for f, v in zip(forces, speeds)])
    np.testing.assert_array_equal(got, expected)  # NaN where numpy's is NaN
    assert all(abs(f * v) <= limit * (1 + 1e-12) for f, v in zip(got, speeds) if math.isfinite(f * v))
