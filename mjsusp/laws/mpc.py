"""Model predictive control within the actuators' limits (``approach = "mpc"``): a plan every 1/``rate`` s, a
quadratic program solved by DAQP's C function called from the compiled law, the force held between plans.

The design
----------
An MPC design file has the keys of a half-car LQR design (its weights, design cargo or schedule, plant, integral
action, the actuators' limits, ``[preview]``) and an ``[mpc]`` table (:class:`mjsusp.design.mpc.MpcSettings`:
``horizon``, ``rate``, ``terminal``, ``travel``, ``penalty``, ``iterations``, ``blocks``, ``climb``). Its plan is
:func:`mjsusp.design.mpc.condensed_plan` on the LQR problem of those weights (the half car; a levelled design's with
its integrators), designed at the cargo the gains are taken at (a scheduled design's: the cargo the truck sensed at
rest).

The law
-------
Every ``hold`` = 1/(rate·dt) physics steps the law plans: it reads the half-car state x₀ from the sensors as the LQR
laws do (velocities centred, the tire deflections against the road under the wheels; a levelled design's vertical
velocities about the road's mean climb and its integrators ξ), the road's velocities over the horizon W (from the
previewed points where the design has ``[preview]``, at the truck's own speed, each move's over its block; else
the road's mean climb, held: the slope under the wheels times the hubs' speed, low-passed with the levelled laws'
time constant, so that a ramp's climb is predicted and a bump's slope is not carried on; a levelled design's,
about that climb, 0), and the bounds: each move's force within its limit and its power limit's P/|v̂_k| (v̂_0
measured, v̂_k the last plan's prediction). Where the QP's unconstrained optimum −H⁻¹f breaks no constraint it is
the QP's solution (a convex QP: most plans on a random road, where the limits hardly bind); else DAQP solves it
(:mod:`mjsusp.laws.qp`), warm-started from the last plan's active set. The law holds u₀ = −K·x₀ + c₀ until the next
plan; every step the exact power limit
|F·v| ≤ P clips the held force on the velocity of that step (:func:`mjsusp.laws.family.power_limited_force`), as
every law's command is clipped. A plan whose QP is not solved to optimality (DAQP's exit flag below 1) takes the
clipped sampled LQR, u₀ = −K·x₀ within the bounds, and is counted: the summary's ``law.mpc`` says how many plans
there were, how many fell back, the QPs' worst constraint residual and their mean iterations. The dampers stay
passive.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import lru_cache
from typing import Any

import numpy as np
from numba import njit

from mjsusp.core.errors import InputError
from mjsusp.design.mpc import FORCE_UNIT, MpcSettings, Plan, condensed_plan, suspension_velocity_rows
from mjsusp.laws.controller import CLIMB_TIME_CONSTANT, STATE_SENSORS, FeedbackLaw
from mjsusp.laws.design_file import FEEDBACK_FILE_KEYS, ControllerDesign, feedback_design, solved_designs
from mjsusp.laws.family import (
    ROAD_HEIGHT_F,
    ROAD_SLOPE_F,
    ROAD_SLOPE_R,
    VELOCITY_EPSILON,
    LawArrays,
    LawFamily,
    centred,
    passive_damper,
    power_limited_force,
    views,
)
from mjsusp.laws.qp import WORK_TIME, limit_iterations, residual, solve, solver_address, work_size
from mjsusp.model import numba_cache  # noqa: F401 (the package's cache stamp, before any decorator)
from mjsusp.model.mjcf import TruckModel, hub_rest_height

#: params' header: the plan's sizes, the physics steps a plan is held, the hubs' rest height (m), the power limits
#: (W, inf: none) and the force limit (N, inf: none), the suspension velocities' and the hubs' horizontal
#: velocities' and the deflections' sensor columns, the passive dampers' coefficients (N·s/m), integral action
#: (1/0) and the climb filter's dt/τ, the previewed points (M; 0: none), their first offset and spacing (m), the
#: solver's address, Ts (s), the wheelbase (m), the travel limit (m), whether the climb is held (1/0), the road's
#: velocities' columns of the F_w, T_w, U_w and V_w blocks (2 a move with preview; else 1, the road's velocity
#: the same under both wheels over the whole horizon: each block's columns summed), then where each matrix starts
(NZ, NX, MOVES, HOLD, REST, POWER_F, POWER_R, FORCE_LIMIT, VELOCITY_F, VELOCITY_R, HUB_VX_F, HUB_VX_R,
 DEFLECTION_F, DEFLECTION_R, DAMPING_F, DAMPING_R, INTEGRAL, CLIMB_FILTER, POINTS, POINT_FIRST, POINT_SPACING,
 ADDRESS, SAMPLE_TIME, WHEELBASE, TRAVEL, CLIMB_HELD, W_COLUMNS) = range(27)  # fmt: skip
#: the blocks after the header, each one's start in the header's entry AT_<block>
MATRICES = (
    "H", "F_x", "F_w", "G", "T_x", "T_w", "U_x", "U_w", "V_x", "V_u", "V_w", "K", "scale", "columns", "velocity",
    "inverse", "blocks",
)  # fmt: skip
(AT_H, AT_FX, AT_FW, AT_G, AT_TX, AT_TW, AT_UX, AT_UW, AT_VX, AT_VU, AT_VW, AT_K, AT_SCALE, AT_COLUMNS, AT_VELOCITY,
 AT_INVERSE, AT_BLOCKS) = range(27, 27 + len(MATRICES))  # fmt: skip
HEADER = 27 + len(MATRICES)
#: state: the plan's phase (steps since it was made), the held forces (N), the integrators (m·s), the steps each
#: integrator held (anti-windup), the road's mean climb (m/s), the plans made, those that fell back, the QPs' worst
#: residual, their iterations and their solve times (DAQP's own clock: sum and largest, s), the plans DAQP solved
#: (the others' unconstrained optimum broke no constraint); then the buffers (``_buffers``)
(PHASE, HELD_F, HELD_R, XI_F, XI_R, HELD_STEPS_F, HELD_STEPS_R, CLIMB, PLANS, FALLBACKS, WORST, ITERATIONS, TIME_SUM,
 TIME_MAX, SOLVED) = range(15)  # fmt: skip
SCALARS = 15
NO_BOUND = 1e30  # DAQP's infinity
#: the half-car state's vertical velocities (ż_uf, ż_cg, ż_ur), which a levelled law takes about the road's climb
VERTICAL_VELOCITIES = (3, 5, 7)
TIRE_DEFLECTIONS = (2, 6)


@dataclass(frozen=True)
class MpcParameters:
    """What an MPC design carries for its family beyond the LQR keys: its ``[mpc]`` settings, and its LQR twin (the
    same keys as a half-car design: the problem the plan is made on)."""

    settings: MpcSettings
    lqr: ControllerDesign


def parse(data: dict[str, Any], name: str, source: str) -> ControllerDesign:
    """An MPC design from its file's contents: the half-car LQR keys (:func:`mjsusp.laws.design_file.feedback_design`)
    and ``[mpc]`` (an InputError naming any bad key or value)."""
    table = data.get("mpc", {})
    if not isinstance(table, dict):
        raise InputError(f"{source}: mpc must be a table [mpc]")
    extra = sorted(
        set(table) - {"horizon", "rate", "terminal", "travel", "penalty", "iterations", "weights", "blocks", "climb"}
    )
    if extra:
        raise InputError(f"{source}: unknown key mpc.{extra[0]}")
    rest = {k: v for k, v in data.items() if k != "mpc"} | {"approach": "half"}
    if "weights" in table:  # the spelling: [mpc] weights = "ride_quality"
        if "weights" in data:
            raise InputError(f"{source}: weights given twice (weights and mpc.weights)")
        rest["weights"] = table["weights"]
    settings_keys = {k: v for k, v in table.items() if k != "weights"}
    try:
        settings = MpcSettings(**settings_keys)
    except (InputError, TypeError) as error:
        raise InputError(f"{source}: {error}") from None
    design = feedback_design(rest, name, source)
    if design.variant != "physical":
        raise InputError(f"{source}: an MPC design plans on the physical half car (variant physical)")
    return replace(design, approach="mpc", parameters=MpcParameters(settings, replace(design, preview=None)))


@lru_cache(maxsize=64)
def _plan(lqr: ControllerDesign, settings: MpcSettings, cargo: float, vehicle) -> Plan:
    (solved,) = solved_designs("half", lqr.weights, cargo, lqr.variant, vehicle, lqr.plant, lqr.integral)
    return condensed_plan(solved, settings, suspension_velocity_rows(solved))


def plan_of(law: FeedbackLaw, truck_model: TruckModel) -> Plan:
    """The plan of ``law``'s MPC design on ``truck_model``: at the cargo its gains are taken at (a scheduled design's
    sensed cargo, else its design cargo)."""
    parameters: MpcParameters = law.parameters
    lqr = parameters.lqr
    cargo = law.known_cargo if law.known_cargo is not None else lqr.design_cargo
    return _plan(replace(lqr, name=""), parameters.settings, float(cargo), truck_model.truck.vehicle)


def _hold(rate: float, dt: float) -> int:
    steps = 1.0 / (rate * dt)
    hold = round(steps)
    if hold < 1 or abs(steps - hold) > 1e-9 * steps:
        raise InputError(
            f"mpc.rate = {rate:g} Hz is not a whole number of physics steps at dt = {dt:g} s (1/(rate·dt) = "
            f"{steps:.6g}); take a rate that divides {1.0 / dt:g} Hz"
        )
    return hold


def arrays(law: FeedbackLaw, truck_model: TruckModel, dt: float) -> LawArrays:
    """The plan's matrices and the law's constants on one compiled truck, and its state at the start."""
    settings = law.parameters.settings
    plan = plan_of(law, truck_model)
    sensors, model = truck_model.sensors, truck_model.model
    header = np.zeros(HEADER)
    n, nz = plan.F_x.shape[1], plan.size
    header[NZ], header[NX], header[MOVES] = nz, n, plan.moves
    header[HOLD] = _hold(settings.rate, dt)
    header[REST] = hub_rest_height(truck_model.truck)
    header[POWER_F : POWER_R + 1] = (math.inf, math.inf) if law.power_limits is None else law.power_limits
    actuator = truck_model.actuator_front
    limited = model.actuator_forcelimited[actuator]
    header[FORCE_LIMIT] = float(model.actuator_forcerange[actuator, 1]) if limited else math.inf
    header[VELOCITY_F : VELOCITY_R + 1] = law.velocity_columns
    header[HUB_VX_F], header[HUB_VX_R] = sensors["wheel_front_linvel"].start, sensors["wheel_rear_linvel"].start
    header[DEFLECTION_F] = sensors["suspension_front_pos"].start
    header[DEFLECTION_R] = sensors["suspension_rear_pos"].start
    header[DAMPING_F] = truck_model.truck.front.suspension_damping
    header[DAMPING_R] = truck_model.truck.rear.suspension_damping
    header[INTEGRAL] = 1.0 if n > 8 else 0.0
    header[CLIMB_FILTER] = min(1.0, dt / CLIMB_TIME_CONSTANT)
    header[SAMPLE_TIME] = plan.sample_time
    header[WHEELBASE] = truck_model.truck.wheelbase
    header[TRAVEL] = plan.travel
    header[CLIMB_HELD] = 1.0 if settings.climb else 0.0
    if law.preview is not None:
        offsets = law.preview.offsets
        header[POINTS], header[POINT_FIRST] = offsets.size, offsets[0]
        header[POINT_SPACING] = offsets[1] - offsets[0]
    header[ADDRESS] = float(solver_address())
    columns = np.array([sensors[name].start + component for name, component in STATE_SENSORS], dtype=float)
    velocity = np.array([1.0 if "vel" in name else 0.0 for name, _ in STATE_SENSORS])
    uniform = law.preview is None  # one road velocity, under both wheels at every move: each W block's row sums
    header[W_COLUMNS] = 1 if uniform else 2 * plan.moves
    blocks = {}
    for name in MATRICES[:13]:
        block = np.asarray(getattr(plan, name), dtype=float)
        if uniform and name in ("F_w", "T_w", "U_w", "V_w"):
            block = block.sum(axis=1)
        blocks[name] = np.ascontiguousarray(block).ravel()
    blocks["columns"], blocks["velocity"] = columns, velocity
    blocks["inverse"] = np.ascontiguousarray(np.linalg.inv(plan.H)).ravel()
    lengths = np.asarray(plan.blocks, dtype=float)
    blocks["blocks"] = np.concatenate([np.cumsum(lengths) - lengths, lengths])  # each move's first step, its steps
    parts, at = [header], HEADER
    for index, name in enumerate(MATRICES):
        header[AT_H + index] = at
        parts.append(blocks[name])
        at += blocks[name].size
    state = np.zeros(_state_size(plan.moves, nz, n))
    limit_iterations(state[-work_size(nz + 6 * plan.moves) :], settings.iterations)
    return LawArrays(np.concatenate(parts), state)


def _work_start(params: np.ndarray) -> int:
    """Where the solver's work begins in the state (:func:`_buffers`' last)."""
    nz, n, nmoves = int(params[NZ]), int(params[NX]), int(params[MOVES])
    return _state_size(nmoves, nz, n) - work_size(nz + 6 * nmoves)


def _state_size(nmoves: int, nz: int, n: int) -> int:
    m = nz + 6 * nmoves
    return SCALARS + n + 2 * nmoves + nz + 3 * m + nz + m + 2 * nmoves + 2 * nmoves + work_size(m)


@njit(cache=True, nogil=True)
def _buffers(params, state):
    """The state's buffers: x₀, W, f, bupper, blower, sense, z, λ, the last plan's moves (its corrections c, N,
    as in force at the next plan's moves' starts), the predicted velocities, the solver's work."""
    nz, n, nmoves = int(params[NZ]), int(params[NX]), int(params[MOVES])
    m = nz + 6 * nmoves
    sizes = (n, 2 * nmoves, nz, m, m, m, nz, m, 2 * nmoves, 2 * nmoves)
    out = []
    at = SCALARS
    for size in sizes:
        out.append(state[at : at + size])
        at += size
    return out[0], out[1], out[2], out[3], out[4], out[5], out[6], out[7], out[8], out[9], state[at:]


@njit(cache=True, nogil=True)
def _block(params, name_at: int, rows: int, cols: int):
    start = int(params[name_at])
    return params[start : start + rows * cols].reshape((rows, cols))


@njit(cache=True, nogil=True)
def _height(road, points: int, first: float, spacing: float, at: float) -> float:
    """The previewed road's height at ``at`` m from the front wheel, linear between the points (the end points'
    beyond them)."""
    position = (at - first) / spacing
    if position <= 0.0:
        return road[1, ROAD_HEIGHT_F]
    if position >= points - 1:
        return road[points, ROAD_HEIGHT_F]
    i = int(position)
    share = position - i
    return (1.0 - share) * road[1 + i, ROAD_HEIGHT_F] + share * road[2 + i, ROAD_HEIGHT_F]


@njit(cache=True, nogil=True)
def _plan_step(sensors, before, road, params, state, velocity_f, velocity_r, nz, n, nmoves, integral):
    """One plan: x₀, W, the QP's vectors and bounds, DAQP, the move held (or the clipped LQR's)."""
    x0, W, f, bupper, blower, sense, z, lam, moves, predicted, work = _buffers(params, state)
    columns, velocity = _block(params, AT_COLUMNS, 1, 8)[0], _block(params, AT_VELOCITY, 1, 8)[0]
    for i in range(8):
        c = int(columns[i])
        x0[i] = centred(sensors[c], before[c]) if velocity[i] != 0.0 else sensors[c]
    x0[2] -= road[0, 0] + params[REST]
    x0[6] -= road[0, 1] + params[REST]
    if integral:
        for i in VERTICAL_VELOCITIES:
            x0[i] -= state[CLIMB]
        x0[8], x0[9] = state[XI_F], state[XI_R]
    points = int(params[POINTS])
    if points == 0:  # the road's mean climb held (the docstring), under both wheels: one column (W_COLUMNS)
        W[0] = state[CLIMB] if params[CLIMB_HELD] != 0.0 and not integral else 0.0
    else:
        speed = max(0.5 * (sensors[int(params[HUB_VX_F])] + sensors[int(params[HUB_VX_R])]), 0.0)
        Ts, first, spacing = params[SAMPLE_TIME], params[POINT_FIRST], params[POINT_SPACING]
        ahead, wheelbase = speed * Ts, params[WHEELBASE]
        blocks = _block(params, AT_BLOCKS, 2, nmoves)  # each move's first step and its steps
        for k in range(nmoves):
            for side in range(2):
                start = blocks[0, k] * ahead - side * wheelbase
                rise = _height(road, points, first, spacing, start + blocks[1, k] * ahead) - _height(
                    road, points, first, spacing, start
                )
                W[2 * k + side] = rise / (blocks[1, k] * Ts) - (state[CLIMB] if integral else 0.0)
    wcols = int(params[W_COLUMNS])
    F_x, F_w = _block(params, AT_FX, nz, n), _block(params, AT_FW, nz, wcols)
    for i in range(nz):
        total = 0.0
        for j in range(n):
            total += F_x[i, j] * x0[j]
        for j in range(wcols):
            total += F_w[i, j] * W[j]
        f[i] = total
    travel_rows = 4 * nmoves
    rows = 6 * nmoves  # the travel's, then the forces'
    T_x, T_w = _block(params, AT_TX, travel_rows, n), _block(params, AT_TW, travel_rows, wcols)
    travel = params[TRAVEL]
    for r in range(travel_rows):
        total = travel
        for j in range(n):
            total += T_x[r, j] * x0[j]
        for j in range(wcols):
            total += T_w[r, j] * W[j]
        bupper[nz + r] = total
        blower[nz + r] = -NO_BOUND
    # the power limit's bounds: v̂_0 measured, v̂_k the last plan's prediction (its moves shifted by a plan)
    V_x, V_u, V_w = (_block(params, AT_VX, 2 * nmoves, n), _block(params, AT_VU, 2 * nmoves, 2 * nmoves),
                     _block(params, AT_VW, 2 * nmoves, wcols))  # fmt: skip
    for r in range(2 * nmoves):
        total = 0.0
        for j in range(n):
            total += V_x[r, j] * x0[j]
        for j in range(2 * nmoves):
            total += V_u[r, j] * moves[j]
        for j in range(wcols):
            total += V_w[r, j] * W[j]
        predicted[r] = total
    predicted[0], predicted[1] = velocity_f, velocity_r
    # each move's force u = U_x·x₀ + U_c·C + U_w·W within ±b: the rows' bounds ±b − U_x·x₀ − U_w·W (in 10 kN)
    U_x, U_w = _block(params, AT_UX, 2 * nmoves, n), _block(params, AT_UW, 2 * nmoves, wcols)
    force = params[FORCE_LIMIT]
    first_f = first_r = 0.0  # the first move's bounds (N)
    for r in range(2 * nmoves):
        speed = abs(predicted[r])
        bound = min(force, params[POWER_F + r % 2] / (VELOCITY_EPSILON if speed < VELOCITY_EPSILON else speed))
        if r == 0:
            first_f = bound
        elif r == 1:
            first_r = bound
        offset = 0.0
        for j in range(n):
            offset += U_x[r, j] * x0[j]
        for j in range(wcols):
            offset += U_w[r, j] * W[j]
        bound, offset = min(bound / FORCE_UNIT, NO_BOUND), offset / FORCE_UNIT
        bupper[nz + travel_rows + r], blower[nz + travel_rows + r] = bound - offset, -bound - offset
    for i in range(2 * nmoves):  # the moves themselves are free, the slacks ≥ 0
        bupper[i], blower[i] = NO_BOUND, -NO_BOUND
    for side in range(2):
        bupper[2 * nmoves + side], blower[2 * nmoves + side] = NO_BOUND, 0.0
    H, G = _block(params, AT_H, nz, nz), _block(params, AT_G, rows, nz)
    inverse = _block(params, AT_INVERSE, nz, nz)
    for i in range(nz):  # the unconstrained optimum −H⁻¹f: where it breaks no constraint, it is the QP's
        total = 0.0
        for j in range(nz):
            total -= inverse[i, j] * f[j]
        z[i] = total
    if residual(H, f, G, bupper, blower, nz, z) <= 0.0:
        flag, iterations = 1, 0
        work[WORK_TIME] = 0.0
        for j in range(sense.size):
            sense[j] = 0.0
            lam[j] = 0.0
    else:
        flag, iterations = solve(params[ADDRESS], H, f, G, bupper, blower, nz, sense, z, lam, work)
        state[SOLVED] += 1.0
    state[PLANS] += 1.0
    state[ITERATIONS] += iterations
    seconds = work[WORK_TIME]
    state[TIME_SUM] += seconds
    state[TIME_MAX] = max(state[TIME_MAX], seconds)
    scale = _block(params, AT_SCALE, 1, nz)[0]
    if flag >= 1:
        state[WORST] = max(state[WORST], residual(H, f, G, bupper, blower, nz, z))
        for side in range(2):  # u₀ = −K·x₀ + c₀
            u = z[side] * scale[side]
            for j in range(n):
                u += U_x[side, j] * x0[j]
            state[HELD_F + side] = u
        # the moves in force at the next plan's moves' starts (a plan later; past the horizon the last move), for
        # its predicted velocities
        blocks = _block(params, AT_BLOCKS, 2, nmoves)
        last = blocks[0, nmoves - 1] + blocks[1, nmoves - 1]
        i = 0
        for k in range(nmoves):
            at = min(blocks[0, k] + 1.0, last - 1.0)
            while blocks[0, i] + blocks[1, i] <= at:
                i += 1
            for side in range(2):
                moves[2 * k + side] = z[2 * i + side] * scale[2 * i + side]
    else:  # the clipped LQR of the sampled cost
        state[FALLBACKS] += 1.0
        K = _block(params, AT_K, 2, n)
        for side in range(2):
            u = 0.0
            for j in range(n):
                u -= K[side, j] * x0[j]
            bound = first_f if side == 0 else first_r
            state[HELD_F + side] = min(max(u, -bound), bound)
        for j in range(2 * nmoves):
            moves[j] = 0.0
        for j in range(sense.size):
            sense[j] = 0.0  # a cold start next time


@njit(cache=True, nogil=True)
def step(step, dt, sensors, before, road, params, state, out):  # noqa: ARG001 (the seam's signature)
    """The plan (every ``HOLD`` steps), the held force within the power limit, the passive dampers and the
    integrators (the module's docstring)."""
    nz, n, nmoves = int(params[NZ]), int(params[NX]), int(params[MOVES])
    integral = params[INTEGRAL] != 0.0
    velocity_f = centred(sensors[int(params[VELOCITY_F])], before[int(params[VELOCITY_F])])
    velocity_r = centred(sensors[int(params[VELOCITY_R])], before[int(params[VELOCITY_R])])
    climb = 0.5 * (road[0, ROAD_SLOPE_F] * sensors[int(params[HUB_VX_F])]
                   + road[0, ROAD_SLOPE_R] * sensors[int(params[HUB_VX_R])])  # fmt: skip
    state[CLIMB] += (climb - state[CLIMB]) * params[CLIMB_FILTER]
    if int(state[PHASE]) == 0:
        _plan_step(sensors, before, road, params, state, velocity_f, velocity_r, nz, n, nmoves, integral)
    state[PHASE] = (state[PHASE] + 1.0) % params[HOLD]
    out[0] = power_limited_force(state[HELD_F], sensors[int(params[VELOCITY_F])], params[POWER_F])
    out[1] = power_limited_force(state[HELD_R], sensors[int(params[VELOCITY_R])], params[POWER_R])
    b_f, b_r = params[DAMPING_F], params[DAMPING_R]
    out[2] = passive_damper(-1.5 * b_f, 0.5 * b_f, sensors[int(params[VELOCITY_F])], before[int(params[VELOCITY_F])])
    out[3] = passive_damper(-1.5 * b_r, 0.5 * b_r, sensors[int(params[VELOCITY_R])], before[int(params[VELOCITY_R])])
    out[4], out[5] = b_f, b_r
    if integral:
        K = _block(params, AT_K, 2, n)
        for j in range(2):
            deflection = sensors[int(params[DEFLECTION_F + j])]
            held, applied = state[HELD_F + j], out[j]
            sign = 0.0
            if applied != held:
                sign = math.copysign(1.0, held)
            elif abs(applied) >= params[FORCE_LIMIT]:
                sign = math.copysign(1.0, applied)
            if sign * (-K[j, 8 + j] * dt * deflection) > 0.0:  # ξ's increment would push into the limit
                state[HELD_STEPS_F + j] += 1.0
            else:
                state[XI_F + j] += dt * deflection


def entry(step_, dt, sensors, before, road, sizes, params, state, out):
    """:func:`step`'s C entry point, compiled the first time a run takes the family (:mod:`mjsusp.laws.family`)."""
    step(step_, dt, *views(sensors, before, road, sizes, params, state, out))


def end_summary(law_arrays: LawArrays, state: np.ndarray, dt: float) -> dict[str, Any]:
    """The plans at the run's end (the summary's ``law.mpc``): how many, how many DAQP solved (the others' unconstrained
    optimum was feasible), how many fell back to the clipped LQR (their
    QP not solved to optimality), the QPs' worst constraint residual (in the plan's units: 10 kN, cm and m), their
    mean DAQP iterations and their solve times (s, DAQP's own clock: mean and largest); a levelled law's
    integrators too."""
    plans = int(state[PLANS])
    record: dict[str, Any] = {
        "mpc": {
            "plans": plans,
            "qp_solved": int(state[SOLVED]),
            "qp_failures": int(state[FALLBACKS]),
            "qp_worst_residual": float(state[WORST]),
            "qp_iterations_mean": float(state[ITERATIONS] / plans) if plans else 0.0,
            "solve_time_mean": float(state[TIME_SUM] / plans) if plans else 0.0,
            "solve_time_max": float(state[TIME_MAX]),
        }
    }
    if law_arrays.params[INTEGRAL] != 0.0:
        record["integral_end"] = [float(state[XI_F]), float(state[XI_R])]
        record["integral_held_time"] = [float(state[HELD_STEPS_F] * dt), float(state[HELD_STEPS_R] * dt)]
    return record


def start(law_arrays: LawArrays, speed: float, road: np.ndarray) -> None:
    """At a driving run's start: no plan yet, ξ = 0, the climb under the truck (a levelled design's); the solver's
    settings kept."""
    state = law_arrays.state
    state[: _work_start(law_arrays.params)] = 0.0
    state[CLIMB] = 0.5 * speed * (road[ROAD_SLOPE_F] + road[ROAD_SLOPE_R])


FAMILY = LawFamily(
    name="mpc",
    approaches=("mpc",),
    step=step,
    entry=entry,
    arrays=arrays,
    parse=parse,
    keys=(*FEEDBACK_FILE_KEYS, "mpc"),
    start=start,
    end_summary=end_summary,
)
