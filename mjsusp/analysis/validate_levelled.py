"""``mjsusp validate``'s check of the levelled designs: the complex model against the driving plant's linear response.

The levelled designs (``controllers/*_levelled.toml``) are designed on the driving plant
(:func:`mjsusp.design.linear.driving_half_car_matrices`) with integral action. This check drives the complex model
(``nonlinear`` mode) at steady cruise over a gentle road (ISO B, 20 m/s) and compares its heave acceleration with
the linear response of the driving plant under the same law, at the same distance along the road (the complex
truck's own speed taken out, as :func:`mjsusp.analysis.validate.driving_agreement` does). The linear law is the loop's:
u = −G·(x − w·e_v) − G_i·ξ with ξ̇ = (x1, x5) and the road's mean climb ẇ = (ż_r,mean − w)/τ
(:mod:`mjsusp.sim.kernel`), integrated exactly for road velocities held over each step; G and G_i are those the
run applied (the schedule's at the cargo the truck sensed).

The complex model runs without the design's force and power limits: the linear plant has none, and on ISO B the
empty truck's ride-quality designs clip at their 40 hp front power limit (measured with the limits: heave NRMSE
6.4 % for ride_quality_half_levelled and 27 % for ride_quality_quarter_levelled at 0 kg, against 3.1 % and 2.9 %
without). Rows start after ``START_DISTANCE`` m, once the drive's onset has been levelled (taking the same
design's flat-road run off the complex model's heave changes the error by less than 0.01 %: the onset is gone).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import scipy.linalg
import scipy.signal

from mjsusp.analysis.agreement import Check, nrmse
from mjsusp.design.linear import half_car
from mjsusp.laws.controller import CLIMB_TIME_CONSTANT
from mjsusp.laws.designs import load_design
from mjsusp.model.road import make_road
from mjsusp.sim.rollout import RunResult, RunSpec, prepare, simulate

LEVELLED = (
    "ride_quality_quarter_levelled",
    "road_holding_quarter_levelled",
    "heavily_road_holding_quarter_levelled",
    "ride_quality_half_levelled",
    "ride_quality_pitch_half_levelled",
    "road_holding_half_levelled",
    "heavily_road_holding_half_levelled",
)
LEVELLED_NRMSE_BOUND = 0.05  # heave acceleration, complex model against the driving plant's linear response
START_DISTANCE = 60.0  # m: the drive's onset levelled (3 s at 20 m/s)
VELOCITY_STATES = (3, 5, 7)  # ż_uf, ż_cg, ż_ur: the law takes them from the road's mean climb


def driving_plant_response(result: RunResult, road_rate: np.ndarray) -> dict[str, np.ndarray]:
    """The driving plant's closed-loop response under the run's levelled law to ``road_rate`` (one row a physics
    step: the road's velocity under the front and rear wheel at the plant's constant speed), at every step.

    Returns ``x`` (m along the road), ``zddot_cg`` (m/s²) and ``states`` (the half-car state, ξ and w).
    """
    run = prepare(result.spec)
    truck, dt, speed = run.truck_model.truck, result.spec.dt, result.spec.speed
    gain, integral = run.law.gain, run.law.integral_gain
    model = half_car(truck, plant="driving", speed=speed)
    a_matrix, b_matrix = model.A, model.B
    n = 8
    velocities = np.zeros(n)
    velocities[list(VELOCITY_STATES)] = 1.0
    climb = gain @ velocities  # u = −G·x − G_i·ξ + G_v·w
    # the state [x, ξ_f, ξ_r, w]
    closed = np.zeros((n + 3, n + 3))
    closed[:n, :n] = a_matrix - b_matrix @ gain
    closed[:n, n : n + 2] = -b_matrix @ integral
    closed[:n, n + 2] = b_matrix @ climb
    closed[n, 0] = closed[n + 1, 4] = 1.0
    closed[n + 2, n + 2] = -1.0 / CLIMB_TIME_CONSTANT
    inputs = np.zeros((n + 3, 2))
    inputs[:n] = model.L
    inputs[n + 2] = 0.5 / CLIMB_TIME_CONSTANT  # the mean of the two wheels' road rates
    size = n + 3
    block = np.zeros((size + 2, size + 2))
    block[:size, :size], block[:size, size:] = closed, inputs
    transition = scipy.linalg.expm(block * dt)
    discrete = (transition[:size, :size], transition[:size, size:], np.eye(size), np.zeros((size, 2)), dt)
    _, _, states = scipy.signal.dlsim(discrete, road_rate, x0=np.zeros(size))
    force = -states[:, :n] @ gain.T - states[:, n : n + 2] @ integral.T + np.outer(states[:, n + 2], climb)
    heave = states[:, :n] @ a_matrix[5] + force @ b_matrix[5]
    return {"x": speed * dt * np.arange(heave.size), "zddot_cg": heave, "states": states}


def levelled_agreement(controller: str, cargo: float, duration: float = 20.0) -> list:
    """Heave acceleration NRMSE of the complex model (limits off) against the driving plant's linear response."""

    design = load_design(controller)
    unlimited = dataclasses.replace(design, force_limit=None, power_limits=None)
    road = make_road("iso-B", 20.0 * duration * 1.5, 0)
    spec = RunSpec(controller=unlimited, cargo=cargo, road=road, duration=duration, log_rate=1000.0)
    result = simulate(spec, progress=False)
    # the road's velocity under both wheels at the plant's constant speed: a constant-speed run's precomputed inputs
    rates = prepare(dataclasses.replace(spec, controller="passive", mode="linear")).road_rate[: spec.nstep + 1]
    linear = driving_plant_response(result, rates)
    x_driving, heave = result.column("x"), result.column("zddot_cg")
    keep = (linear["x"] > START_DISTANCE) & (linear["x"] < x_driving[-1])
    error = nrmse(np.interp(linear["x"][keep], x_driving, heave), linear["zddot_cg"][keep])
    case = f"{controller} {cargo:g} kg iso-B, against the driving plant (limits off)"
    return [Check("driving", case, "zddot_cg NRMSE", error, LEVELLED_NRMSE_BOUND)]
