"""State feedback from the linear model (``approach`` ``quarter`` or ``half``): u = −G·x on the half-car state read
from the sensors, with integral action and levelling (LQI), gains scheduled on the cargo, and the design's power
limit; the suspension dampers stay passive.

The law
-------
The design's gains become matrices on the truck's sensors (:func:`mjsusp.laws.controller.feedback_law`): every
step k each suspension actuator's command is

    u_k = K·s_k + K_before·s_{k−1} + G_road·(z_r + rest)                                   (the proportional part)

on the sensors at the step's start and the last step (velocities centred, docs/design.md section 8), the road
heights under the wheels entering through the tire deflections x3, x7. A law with integral action adds
−G_i·ξ_k + G_v·w_k, ξ the integrated front and rear deflections and w the road's mean climb; then the power limit
|F·v| ≤ P clips each command (:func:`mjsusp.laws.family.power_limited_force`), and ξ integrates, with
anti-windup. The force limit is MuJoCo's ``forcerange`` on the actuators.

Integral action (levelling)
---------------------------
ξ_{k+1} = ξ_k + dt·x_k with x_k the deflections at the step's start, as the linearisation's loop has it
(:meth:`mjsusp.sim.linearise.Linearisation.closed_loop`). *Anti-windup* (conditional integration): while an
actuator saturates, at the power limit (its command clipped) or at the force limit (its command beyond MuJoCo's
``forcerange``, ``FORCE_LIMIT``), that actuator's integrator holds its value for the step if its increment would
push the command further into the limit, σ·(−G_i[j, j]·dt·x_j) > 0 with σ the sign of the saturated command
(``HELD_*`` counts those steps).

*The road's climb*: the law's vertical velocities (ż_cg, ż_uf, ż_ur, states x6, x4, x8) are absolute. On a steady
grade the whole truck climbs at v·grade (1.4 m/s up the custom road's 7 % ramp at 20 m/s), and the velocity gains
turn that into a steady force of the law's own making, −G_v·v·grade with G_v the sum of each row's three velocity
gains: −45 kN at the rear for the ride-quality designs, +119 kN for heavily road holding. It saturates the actuators
before an integrator can take it out, and a spring-cancelling design then latches on its bushing
(ride_quality_half_levelled at 18 t, measured without this term and with the default integral weights: front
−101 mm, rear −46 mm over the ramp, the rear at −70 kN throughout). So a levelled law takes its vertical velocities
from the road's mean climb w, the road's rate under the hubs (the mean of v_hub·slope front and rear) low-passed
with the time constant :data:`mjsusp.laws.controller.CLIMB_TIME_CONSTANT` (``CLIMB_FILTER`` = dt/τ): u gains
+G_v·w. A bump's rise and fall mostly cancel in w; a grade stays in it. w is an exogenous input: it moves no
closed-loop pole, and on a level road it is 0.

Preview
-------
A design with ``[preview]`` adds F·h to the proportional part: h the road's heights its sensor reports at the
register's points, rows 1 … M of ``road`` (:mod:`mjsusp.laws.batch` fills them at the truck's own position) and F
the feedforward of :mod:`mjsusp.design.preview`. A levelled law takes the road's shape about its mean climb:
F·h − (F·d)·w/v, d the points' offsets and v the hubs' mean speed (at least ``MIN_GRADE_SPEED``), so that a steady
grade, which the feedback too leaves to the integrators, draws no steady force from the feedforward either
(28 kN at the rear up the custom road's 7 % ramp otherwise, ride_quality_half_levelled_preview at 9 t).

ξ starts at 0: the truck starts at static equilibrium, where the actuators' force is 0 = −G_i·ξ_0; w starts at the
climb rate under the truck at its start (:func:`start`). The gains are fixed for the run (a scheduled design's are
taken at the cargo sensed at rest, before the truck drives off). A law without integral action takes none of these
steps: its numbers are those of the law without them, bit for bit. Integral action runs in the complex model only
(:meth:`mjsusp.laws.design_file.ControllerDesign.check_mode`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from mjsusp.laws.controller import CLIMB_TIME_CONSTANT, FeedbackLaw
from mjsusp.laws.design_file import FEEDBACK_FILE_KEYS, feedback_design
from mjsusp.laws.family import (
    ROAD_HEIGHT_F,
    ROAD_HEIGHT_R,
    ROAD_SLOPE_F,
    ROAD_SLOPE_R,
    LawArrays,
    LawFamily,
    power_limited_force,
    views,
)
from mjsusp.model import numba_cache  # noqa: F401 (the package's cache stamp, before any decorator)
from mjsusp.model.mjcf import TruckModel, hub_rest_height

#: params, a header and then the matrices: the number of sensor columns the law reads, the hubs' rest height (m),
#: the power limits (W, inf: none), the sensordata columns of the suspension velocities, the dampers'
#: coefficients (N s/m), whether the law integrates (1) and its force limit (N, inf: none), the climb filter's
#: dt/τ, the columns of the hubs' horizontal velocities and of the suspension deflections, G_road (front row,
#: rear row: on z_rf + rest, z_rr + rest) and the levelling gains (each row: G_i[j, 0], G_i[j, 1], G_v[j])
(NCOLUMNS, REST, POWER_F, POWER_R, VELOCITY_F, VELOCITY_R, DAMPING_F, DAMPING_R, INTEGRAL, FORCE_LIMIT, CLIMB_FILTER,
 HUB_VX_F, HUB_VX_R, DEFLECTION_F, DEFLECTION_R, PREVIEW, GRADE_F, GRADE_R) = range(18)  # fmt: skip
ROAD_GAIN = 18  # 4 entries
LEVELLING = 22  # 6 entries
HEADER = 28
#: after the matrices, a law with preview (``PREVIEW`` = M points) has F (2 × M) on the road's rows 1 … M;
#: ``GRADE_*`` is F·d (N per unit slope, d the points' offsets), the feedforward's answer to a steady grade
#: m/s: the speed below which a levelled preview law takes the grade from its climb at this speed (at rest)
MIN_GRADE_SPEED = 1.0
#: the matrices' rows: the front and rear actuators, the front and rear dampers
ROWS = 4
#: state: the integrated deflections (m s), the steps each integrator held (anti-windup), the road's mean climb (m/s)
XI_F, XI_R, HELD_F, HELD_R, CLIMB = range(5)
NSTATE = 5


@njit(cache=True, nogil=True)
def _saturation(command: float, applied: float, force_limit: float) -> float:
    """The sign of an actuator's saturation (+1 at its upper limit, −1 at its lower, 0 within): the power limit
    clipped ``command`` to ``applied``, or ``applied`` lies beyond MuJoCo's force range."""
    if applied != command:
        return math.copysign(1.0, command)
    if abs(applied) > force_limit:
        return math.copysign(1.0, applied)
    return 0.0


@njit(cache=True, nogil=True)
def step(step, dt, sensors, before, road, params, state, out):  # noqa: ARG001 (the seam's signature)
    """The law's command, its power limit and its integrators' step (the module's docstring)."""
    ncolumns = int(params[NCOLUMNS])
    columns = HEADER
    now = columns + ncolumns
    earlier = now + ROWS * ncolumns
    for row in range(ROWS):
        total = 0.0
        for c in range(ncolumns):
            total += params[now + row * ncolumns + c] * sensors[int(params[columns + c])]
        term = 0.0
        for c in range(ncolumns):
            term += params[earlier + row * ncolumns + c] * before[int(params[columns + c])]
        out[row] = total + term
    zf, zr = road[0, ROAD_HEIGHT_F] + params[REST], road[0, ROAD_HEIGHT_R] + params[REST]
    out[0] += params[ROAD_GAIN] * zf + params[ROAD_GAIN + 1] * zr
    out[1] += params[ROAD_GAIN + 2] * zf + params[ROAD_GAIN + 3] * zr
    points = int(params[PREVIEW])
    if points > 0:
        ahead = earlier + ROWS * ncolumns
        front, rear = 0.0, 0.0
        for j in range(points):
            height = road[1 + j, ROAD_HEIGHT_F]
            front += params[ahead + j] * height
            rear += params[ahead + points + j] * height
        if params[INTEGRAL] != 0.0:  # levelled: the feedforward on the road's shape about its mean climb
            speed = max(0.5 * (sensors[int(params[HUB_VX_F])] + sensors[int(params[HUB_VX_R])]), MIN_GRADE_SPEED)
            front -= params[GRADE_F] * state[CLIMB] / speed
            rear -= params[GRADE_R] * state[CLIMB] / speed
        out[0] += front
        out[1] += rear
    integral = params[INTEGRAL] != 0.0
    if integral:
        climb = 0.5 * (road[0, ROAD_SLOPE_F] * sensors[int(params[HUB_VX_F])]
                       + road[0, ROAD_SLOPE_R] * sensors[int(params[HUB_VX_R])])  # fmt: skip
        state[CLIMB] += (climb - state[CLIMB]) * params[CLIMB_FILTER]
        for side in range(2):
            gain = LEVELLING + 3 * side
            out[side] += params[gain + 2] * state[CLIMB] - params[gain] * state[XI_F] - params[gain + 1] * state[XI_R]
    command_f, command_r = out[0], out[1]
    for side in range(2):
        out[side] = power_limited_force(out[side], sensors[int(params[VELOCITY_F + side])], params[POWER_F + side])
    if integral:
        for j in range(2):
            deflection = sensors[int(params[DEFLECTION_F + j])]
            sign = _saturation(command_f if j == 0 else command_r, out[j], params[FORCE_LIMIT])
            increment = dt * deflection
            if sign * (-params[LEVELLING + 3 * j + j] * increment) > 0.0:  # −G_i[j, j]·dt·x_j pushes into the limit
                state[HELD_F + j] += 1.0
            else:
                state[XI_F + j] += increment
    out[4] = params[DAMPING_F]
    out[5] = params[DAMPING_R]


def entry(step_, dt, sensors, before, road, sizes, params, state, out):
    """:func:`step`'s C entry point, compiled the first time a run takes the family (:mod:`mjsusp.laws.family`)."""
    step(step_, dt, *views(sensors, before, road, sizes, params, state, out))


def arrays(law: FeedbackLaw, truck_model: TruckModel, dt: float) -> LawArrays:
    """The law's params on one compiled truck: the rows of K and K_before of its actuators and dampers on the sensor
    columns they read, its road gains, limits and levelling; its state at the start (ξ = 0)."""
    rows = [truck_model.actuator_front, truck_model.actuator_rear, truck_model.damper_front, truck_model.damper_rear]
    used = (law.K[rows] != 0.0).any(axis=0) | (law.K_previous[rows] != 0.0).any(axis=0)
    columns = np.flatnonzero(used)
    header = np.zeros(HEADER)
    header[NCOLUMNS] = columns.size
    header[REST] = hub_rest_height(truck_model.truck)
    header[POWER_F : POWER_F + 2] = (math.inf, math.inf) if law.power_limits is None else law.power_limits
    header[VELOCITY_F : VELOCITY_F + 2] = law.velocity_columns
    header[DAMPING_F] = truck_model.truck.front.suspension_damping
    header[DAMPING_R] = truck_model.truck.rear.suspension_damping
    sensors = truck_model.sensors
    header[HUB_VX_F], header[HUB_VX_R] = sensors["wheel_front_linvel"].start, sensors["wheel_rear_linvel"].start
    header[DEFLECTION_F] = sensors["suspension_front_pos"].start
    header[DEFLECTION_R] = sensors["suspension_rear_pos"].start
    header[ROAD_GAIN : ROAD_GAIN + 4] = law.gain[:, [2, 6]].ravel()
    if law.integral_gain is not None:
        header[INTEGRAL] = 1.0
        model, actuator = truck_model.model, truck_model.actuator_front
        limited = model.actuator_forcelimited[actuator]
        header[FORCE_LIMIT] = float(model.actuator_forcerange[actuator, 1]) if limited else math.inf
        header[CLIMB_FILTER] = min(1.0, dt / CLIMB_TIME_CONSTANT)
        levelling = np.zeros((2, 3))
        levelling[:, :2] = law.integral_gain
        levelling[:, 2] = law.gain[:, 3] + law.gain[:, 5] + law.gain[:, 7]
        header[LEVELLING : LEVELLING + 6] = levelling.ravel()
    else:
        header[FORCE_LIMIT] = math.inf
    matrices = [law.K[np.ix_(rows, columns)].ravel(), law.K_previous[np.ix_(rows, columns)].ravel()]
    if law.preview is not None:
        header[PREVIEW] = law.preview.offsets.size
        header[GRADE_F : GRADE_R + 1] = law.preview.feedforward @ law.preview.offsets
        matrices.append(law.preview.feedforward.ravel())
    return LawArrays(np.concatenate([header, columns.astype(float), *matrices]), np.zeros(NSTATE))


def start(law_arrays: LawArrays, speed: float, road: np.ndarray) -> None:
    """At a driving run's start: ξ = 0, and a law with integral action takes the road's climb under the truck
    (``road``: its row under the wheels, ``ROAD_*``) at ``speed`` m/s."""
    state = law_arrays.state
    state[:] = 0.0
    if law_arrays.params[INTEGRAL] != 0.0:
        state[CLIMB] = 0.5 * speed * (road[ROAD_SLOPE_F] + road[ROAD_SLOPE_R])


def end_summary(law_arrays: LawArrays, state: np.ndarray, dt: float) -> dict[str, list[float]] | None:
    """The integrators at the run's end: ξ (m s, front and rear) and the time each held at a limit (s,
    anti-windup); None without integral action."""
    if law_arrays.params[INTEGRAL] == 0.0:
        return None
    return {
        "integral_end": [float(state[XI_F]), float(state[XI_R])],
        "integral_held_time": [float(state[HELD_F] * dt), float(state[HELD_R] * dt)],
    }


FAMILY = LawFamily(
    name="lqr",
    approaches=("quarter", "half"),
    step=step,
    entry=entry,
    arrays=arrays,
    parse=feedback_design,
    keys=FEEDBACK_FILE_KEYS,
    start=start,
    end_summary=end_summary,
)
