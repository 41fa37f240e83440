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


# Independent statements of the laws, written from the thesis's equations (not from mjsusp/model/force_laws.py), and
# the compiled functions held to them at many points.


def _rolling_eq_4_7(c1, c2, c3, c4, pressure, normal):
    """Eq 4-7: F_roll = C1 + C2·N + C3·N/P + C4·N²/P, on the road (N > 0) only."""
    return c1 + c2 * normal + c3 * normal / pressure + c4 * normal**2 / pressure if normal > 0.0 else 0.0


def _slip_eqs_4_8_4_9(normal, slip_velocity, ground_speed, mu, saturation, speed_min):
    """Eqs 4-8/4-9 with Appendix N's regularisation: κ = v_slip / max(|v|, v_min) limited to [−1, 1]; below κ_max
    the force rises linearly to μ·N (F = μ·N·κ/κ_max), beyond it holds ±μ·N."""
    kappa = min(1.0, max(-1.0, slip_velocity / max(abs(ground_speed), speed_min)))
    if abs(kappa) >= saturation:
        return mu * normal * (1.0 if kappa > 0 else -1.0), kappa
    return mu * normal * kappa / saturation, kappa


def _bushing_past_travel(deflection, travel):
    """Figure 7.9's bushing: how far the deflection is beyond ±travel, with its sign; 0 inside."""
    return math.copysign(max(abs(deflection) - travel, 0.0), deflection) if abs(deflection) > travel else 0.0


def test_rolling_force_is_eq_4_7_at_many_points():
    tire = VEHICLE.tire
    generator = np.random.default_rng(1)
    normals = np.concatenate([generator.uniform(-2e4, 3e5, 2000), [0.0, -0.0, 1e-9, 5e4, 2e5]])
    constants = [(tire.rolling_c1, tire.rolling_c2, tire.rolling_c3, tire.rolling_c4, tire.pressure)]
    constants += [tuple(generator.uniform(0.0, hi) for hi in (1e4, 0.3, 1e5, 1.0)) + (generator.uniform(5e4, 1.5e6),)
                  for _ in range(20)]  # fmt: skip
    for c in constants:
        for normal in normals:
            expected = _rolling_eq_4_7(*c, float(normal))
            assert force_laws.rolling_force(*c, float(normal)) == pytest.approx(expected, rel=1e-13, abs=1e-12)
    assert driving.rolling_resistance(5e4, VEHICLE) == pytest.approx(_rolling_eq_4_7(*constants[0], 5e4), rel=1e-13)


def test_slip_force_is_eqs_4_8_and_4_9_with_appendix_n_at_many_points():
    tire = VEHICLE.tire
    generator = np.random.default_rng(2)
    laws = [(tire.friction_coefficient, tire.slip_saturation, tire.slip_speed_min), (1.1, 0.05, 0.2), (0.3, 0.9, 3.0)]
    points = np.column_stack(
        [
            generator.uniform(0.0, 1.2e5, 4000),
            generator.choice([1e-3, 0.1, 1.0, 10.0], 4000) * generator.normal(size=4000),  # slip velocity, m/s
            generator.choice([0.0, 0.3, 2.0, 30.0], 4000) * generator.uniform(-1.0, 1.0, 4000),  # ground speed, m/s
        ]
    )
    regions = set()
    for mu, saturation, speed_min in laws:
        for normal, slip, ground in points:
            args = (float(normal), float(slip), float(ground), mu, saturation, speed_min)
            force, kappa, stiffness = force_laws.slip_force(*args)
            expected_force, expected_kappa = _slip_eqs_4_8_4_9(*args)
            assert kappa == pytest.approx(expected_kappa, rel=1e-14, abs=1e-300)
            assert force == pytest.approx(expected_force, rel=1e-13, abs=1e-9)
            # ∂F/∂v_slip by central differences of the independent statement, away from the kinks of |κ| = κ_max, 1
            reference = max(abs(ground), speed_min)
            step = 1e-6 * reference
            if min(abs(abs(expected_kappa) - saturation), abs(abs(slip / reference) - 1.0)) * reference > 10 * step:
                plus = _slip_eqs_4_8_4_9(normal, slip + step, ground, mu, saturation, speed_min)[0]
                minus = _slip_eqs_4_8_4_9(normal, slip - step, ground, mu, saturation, speed_min)[0]
                assert stiffness == pytest.approx((plus - minus) / (2 * step), rel=1e-6, abs=1e-6 * mu * normal)
            regions.add((abs(expected_kappa) < saturation, abs(ground) < speed_min, abs(slip / reference) > 1.0))
    assert len(regions) >= 5  # linear and saturated, above and below v_min, κ clipped at ±1
    assert driving.slip_force is force_laws.slip_force


def test_bushing_excess_is_the_deflection_past_the_travel_at_many_points():
    generator = np.random.default_rng(3)
    for travel in (0.1, 0.05, 0.3):
        deflections = np.concatenate([generator.uniform(-0.5, 0.5, 2000), [travel, -travel, 0.0, 2 * travel]])
        for deflection in deflections:
            expected = _bushing_past_travel(float(deflection), travel)
            assert force_laws.bushing_excess(float(deflection), travel) == pytest.approx(expected, abs=1e-15)
    assert force_laws.bushing_excess(0.12, 0.1) == pytest.approx(0.02, abs=1e-15)
    assert driving.bushing_excess is force_laws.bushing_excess


def test_map_torque_is_the_maps_linear_interpolation_at_many_points():
    engine = VEHICLE.engine
    speeds, torques = np.array(engine.speeds), np.array(engine.torques)
    generator = np.random.default_rng(4)
    rpms = np.concatenate([generator.uniform(0.0, 3500.0, 3000), speeds, speeds + 1e-9, speeds - 1e-9])
    for rpm in rpms:
        if rpm > speeds[-1]:
            expected = 0.0  # past the governor
        elif rpm <= speeds[0]:
            expected = torques[0]  # a torque converter below the map
        else:  # the segment's two points, found by a linear search of their own
            i = max(j for j in range(len(speeds) - 1) if speeds[j] <= rpm)
            share = (rpm - speeds[i]) / (speeds[i + 1] - speeds[i])
            expected = (1.0 - share) * torques[i] + share * torques[i + 1]
        got = force_laws.map_torque(speeds, torques, len(speeds), float(rpm))
        assert got == pytest.approx(expected, rel=1e-12, abs=1e-9), rpm


def test_road_point_is_the_segments_height_and_slope_at_many_points():
    generator = np.random.default_rng(5)
    heights = np.cumsum(generator.normal(scale=0.01, size=401))
    x0, spacing = -3.0, 0.05
    grid = x0 + spacing * np.arange(len(heights))
    xs = np.concatenate([generator.uniform(x0 - 1.0, grid[-1] + 1.0, 4000), grid[:-1] + 1e-9, [grid[-1]]])
    for x in xs:
        z, slope = force_laws.road_point(heights, x0, 1.0 / spacing, len(heights) - 2, float(x))
        if x < x0:
            assert (z, slope) == (heights[0], 0.0)
        elif x >= grid[-1]:
            assert (z, slope) == (heights[-1], 0.0)
        else:
            i = int(np.searchsorted(grid, x, side="right")) - 1  # the segment [grid[i], grid[i + 1]) holding x
            i = min(i, len(heights) - 2)
            assert z == pytest.approx(float(np.interp(x, grid, heights)), abs=1e-12)
            assert slope == pytest.approx((heights[i + 1] - heights[i]) / spacing, rel=1e-9, abs=1e-9)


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
