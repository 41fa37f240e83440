"""The complex model's force laws stated once, on floats and arrays: the compiled kernel (:mod:`mjsusp.sim.kernel`),
the package's one statement of the model, calls them, and so do the vehicle-object functions of
:mod:`mjsusp.model.driving` (which the tests' scalar oracle of the model, tests/scalar_truck.py, calls), so that the
two cannot drift apart. Each is compiled with numba (on first call, cached), so that the compiled ones can call one
another.

Units: forces N, torques N m, speeds m/s, engine speeds rpm, wheel speeds rad/s, heights m.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from mjsusp.model import numba_cache  # noqa: F401 (the package's cache stamp, before any decorator)

RPM = 30.0 / math.pi  # rpm per rad/s


@njit(cache=True)
def map_torque(speeds: np.ndarray, torques: np.ndarray, count: int, rpm: float) -> float:
    """The full-load map's torque at ``rpm`` on its first ``count`` points (linear between points; the first
    point's torque below the map, 0 above it), N m."""
    if rpm <= speeds[0]:
        return torques[0]
    if rpm >= speeds[count - 1]:
        return 0.0 if rpm > speeds[count - 1] else torques[count - 1]
    i = 0
    while speeds[i + 1] <= rpm:  # the segment that holds rpm: bisect_right − 1
        i += 1
    share = (rpm - speeds[i]) / (speeds[i + 1] - speeds[i])
    return torques[i] + share * (torques[i + 1] - torques[i])


@njit(cache=True)
def engine_rpm(ratio: float, final_drive: float, wheel_speed: float) -> float:
    """Engine speed through a gear of ``ratio`` and the final drive at ``wheel_speed`` of the driven wheels, rpm."""
    return wheel_speed * ratio * final_drive * RPM


@njit(cache=True)
def shifted_gear_on(
    ratios: np.ndarray,
    gears: int,
    final_drive: float,
    upshift: float,
    downshift: float,
    light_share: float,
    speeds: np.ndarray,
    torques: np.ndarray,
    points: int,
    gear: int,
    wheel_speed: float,
    demand: float,
) -> int:
    """The gear (0-based, of ``gears``) after one shift decision, ``demand`` the engine torque asked (unclipped).

    Up: above the ``upshift`` speed, or when the next gear keeps the engine above the ``downshift`` speed and can
    give the wheel torque asked with ``light_share`` of its full-load torque (the map of ``points`` points).
    Down: below the downshift speed, or (kick-down) when the torque asked exceeds the full-load torque and the
    lower gear stays below the upshift speed.
    """
    top = gears - 1
    rpm = engine_rpm(ratios[gear], final_drive, wheel_speed)
    if rpm > upshift and gear < top:
        return gear + 1
    if rpm < downshift and gear > 0:
        return gear - 1
    if gear < top:
        rpm_up = engine_rpm(ratios[gear + 1], final_drive, wheel_speed)
        demand_up = demand * ratios[gear] / ratios[gear + 1]
        if rpm_up >= downshift and demand_up <= light_share * map_torque(speeds, torques, points, rpm_up):
            return gear + 1
    if gear > 0 and demand > map_torque(speeds, torques, points, rpm):
        if engine_rpm(ratios[gear - 1], final_drive, wheel_speed) < upshift:
            return gear - 1
    return gear


@njit(cache=True)
def road_point(heights: np.ndarray, x0: float, inverse_spacing: float, last: int, x: float) -> tuple[float, float]:
    """Height (m) and slope of the road's segment at ``x``: the heights sampled from ``x0`` every
    1/``inverse_spacing`` m, ``last`` the last segment's index; the end heights hold beyond the road."""
    position = (x - x0) * inverse_spacing
    i = int(position)
    if position < 0.0:
        return heights[0], 0.0
    if i > last:
        return heights[last + 1], 0.0
    z0, z1 = heights[i], heights[i + 1]
    return z0 + (z1 - z0) * (position - i), (z1 - z0) * inverse_spacing


@njit(cache=True)
def road_contact(
    heights: np.ndarray, x0: float, inverse_spacing: float, last: int, hub_x: float, hub_z: float, reach: float
) -> tuple[float, float, float]:
    """The tire's contact with the road as :func:`road_point` samples it: the distance (m) from the hub to the
    nearest point of the road's polyline within ``reach`` m of it (the free tire's radius), and the unit normal
    (−s, c) from that point to the hub, as (distance, c, s).

    The tire spring's energy ½·kt·(free radius − distance)² is then a function of the hub's position alone, and
    the normal force kt·(free radius − distance) along the normal is its gradient: the contact is conservative
    where the road has kinks, where the distance along the normal of the segment under the hub (what a point
    contact takes) jumps by about r·Δcos α without the hub moving (:mod:`mjsusp.model.road_envelope`). On a
    straight segment under the hub the two are the same. A hub at or below the road under it (beyond any valid
    state) takes that segment's normal, its distance negative."""
    spacing = 1.0 / inverse_spacing
    under, slope = road_point(heights, x0, inverse_spacing, last, hub_x)
    if hub_z <= under:
        c = 1.0 / math.sqrt(1.0 + slope * slope)
        return (hub_z - under) * c, c, slope * c
    # the segments within reach (-1: the level before the road's start, last + 1: after its end), at least one
    first = min(max(int(math.floor((hub_x - reach - x0) * inverse_spacing)), -1), last + 1)
    final = max(min(int(math.floor((hub_x + reach - x0) * inverse_spacing)), last + 1), first)
    best, near_x, near_z = math.inf, hub_x, under
    for i in range(first, final + 1):
        if i < 0:  # the level beyond the road's start
            px, pz = min(hub_x, x0), heights[0]
        elif i > last:  # beyond its end
            px, pz = max(hub_x, x0 + (last + 1) * spacing), heights[last + 1]
        else:
            ax, az = x0 + i * spacing, heights[i]
            rise = heights[i + 1] - az
            share = ((hub_x - ax) * spacing + (hub_z - az) * rise) / (spacing * spacing + rise * rise)
            share = min(max(share, 0.0), 1.0)
            px, pz = ax + share * spacing, az + share * rise
        squared = (hub_x - px) ** 2 + (hub_z - pz) ** 2
        if squared < best:
            best, near_x, near_z = squared, px, pz
    distance = math.sqrt(best)
    return distance, (hub_z - near_z) / distance, -(hub_x - near_x) / distance


@njit(cache=True)
def rolling_force(c1: float, c2: float, c3: float, c4: float, pressure: float, normal: float) -> float:
    """Eq 4-7's magnitude C1 + C2·N + C3·N/P + C4·N²/P for a tire on the road (N > 0), else 0, N."""
    if normal <= 0.0:
        return 0.0
    return c1 + c2 * normal + (c3 + c4 * normal) * normal / pressure


@njit(cache=True)
def slip_force(
    normal: float, slip_velocity: float, ground_speed: float, mu: float, saturation: float, speed_min: float
) -> tuple[float, float, float]:
    """Eqs 4-8/4-9 as Appendix N codes them: (force N, slip ratio κ, ∂force/∂slip velocity N s/m).

    κ = slip_velocity / max(|ground_speed|, speed_min), clipped to ±1; the force is μ·N·κ/κ_max up to the
    saturation |κ| = κ_max and ±μ·N beyond it. ``normal`` is the tire's normal force (≥ 0).
    """
    reference = max(abs(ground_speed), speed_min)
    kappa = slip_velocity / reference
    if kappa > 1.0:
        kappa = 1.0
    elif kappa < -1.0:
        kappa = -1.0
    if abs(kappa) < saturation:
        stiffness = mu * normal / saturation
        return stiffness * kappa, kappa, stiffness / reference
    return math.copysign(mu * normal, kappa), kappa, 0.0


@njit(cache=True)
def bushing_excess(deflection: float, travel: float) -> float:
    """How far ``deflection`` is past ±``travel`` (signed; 0 within), m."""
    if deflection > travel:
        return deflection - travel
    if deflection < -travel:
        return deflection + travel
    return 0.0
