"""The semi-active suspension (``approach = "skyhook"``): a damper whose coefficient is set every physics step.

The device
----------
A semi-active design keeps the force actuators at 0 and makes the suspension damper itself controllable: the
``damper_*`` motor of the rollout's model (``mjcf.build_spec(damping="control")``), whose ctrl the passive law sets to
−b·v̂, is set to −c_k·v̂_k instead, with a coefficient c_k the rule below chooses at every physics step k within the
design's [b_min, b_max] (N·s/m, each axle its own, the design file's ``[skyhook]``). v̂_k is the suspension's
velocity (positive in extension, docs/design.md section 5) at the step's instant t_k, centred as the law centres
every velocity it reads: v̂_k = 1.5·v_k − 0.5·v_{k−1} (:mod:`mjsusp.laws.controller`, docs/design.md section 8). The
force
F_k = −c_k·v̂_k (positive pushing the body up) has the power F_k·v̂_k = −c_k·v̂_k² ≤ 0 on that velocity: the device
can only dissipate, at every step, in every mode, whatever the rule asks. It draws nothing from the actuators'
supply (``energy.actuator_drawn`` = 0: the valve's own power, a few watts, is neglected), and what it dissipates is
the ledger's ``damper_f``/``damper_r``, which a regenerative damper could give back in part
(``energy.damper_recoverable``).

The ledger counts the damper's work over the step on the velocity at the step's middle computed after the step,
(v_k + v_{k+1})/2, which equals v̂_k to O(dt²). Where the velocity crosses zero within a step the two can differ in
sign, and the ledger's step work of the damper, passive or semi-active alike, comes out positive by a sliver
(docs/design.md, section 10.14, gives the measured size).

The rule: Karnopp's continuous skyhook
-------------------------------------
The skyhook damper hangs the body from the sky: the ideal force on the body is F* = −c_sky·ż_b, ż_b the body's
absolute vertical velocity over the axle (ż_cg + a·θ̇ at the front, ż_cg − b·θ̇ at the rear, a and b of the truck as
loaded, as the quarter-car designs read their mounts: docs/design.md section 10.7). The damper gives the nearest
force it can: F* itself where F* opposes the suspension's motion (ż_b·v̂ > 0), its coefficient clipped into
[b_min, b_max]; b_min where F* would push along the motion, which no damper can:

    c = clip(c_sky·ż_b/v̂, b_min, b_max)   where ż_b·v̂ > 0,      c = b_min   otherwise.

Every velocity the rule reads is centred like v̂ (ż_cg and θ̇ from the law's sensors at steps k and k−1): the rule
is causal and the same in every mode. v̂ = 0 gives b_min (ż_b·v̂ = 0); a v̂ so small that c_sky·ż_b/v̂ overflows
gives b_max. A groundhook share (ideal force +c_ground·ż_u, the hybrid) was measured and left out: docs/design.md,
section 10.14, says why.

:func:`damping` states the rule on floats, compiled; :func:`step` is the family's law (:mod:`mjsusp.laws.family`),
which every loop calls at every step, in every mode, one truck as many. The family reads a design file's
``[skyhook]`` table (:func:`parse`) and adds the dampers' coefficients to the trace (``damping_f``,
``damping_r``); the ledger books the dampers' work on them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import njit

from mjsusp.core.errors import InputError, shown
from mjsusp.laws.design_file import FEEDBACK_KEYS, MAX_DAMPING, ControllerDesign, check_entry
from mjsusp.laws.family import DAMPING_COLUMNS, LawArrays, LawFamily, centred, views
from mjsusp.model import numba_cache  # noqa: F401 (the package's cache stamp, before any decorator)

#: The keys of a design file's ``[skyhook]`` table: each a list [front, rear], N·s/m.
SKYHOOK_KEYS = ("c_sky", "b_min", "b_max")


@dataclass(frozen=True)
class SkyhookParameters:
    """A semi-active design's rule, each a (front, rear) pair in N·s/m: ``c_sky`` (the skyhook damping), ``b_min``
    and ``b_max`` (the damper's range)."""

    c_sky: tuple[float, float]
    b_min: tuple[float, float]
    b_max: tuple[float, float]

    def as_dict(self) -> dict:
        """The summary's ``law.semi_active``: the rule, c_sky and the damper's range, [front, rear] in N·s/m."""
        return {"rule": "skyhook", "c_sky": list(self.c_sky), "b_min": list(self.b_min), "b_max": list(self.b_max)}


@njit(cache=True, nogil=True)
def damping(sky: float, low: float, high: float, body: float, relative: float) -> float:
    """The damper's coefficient c (N·s/m) for the body's absolute vertical velocity over the axle ``body`` and the
    suspension's velocity ``relative`` (m/s, positive in extension), on floats (the module's docstring:
    c = clip(sky·body/relative, low, high) where body·relative > 0, else ``low``)."""
    demand = sky * body  # −F*: the force the damper should resist the motion with
    if demand * relative > 0.0:
        c = demand / relative
        if c < low:
            return low
        return high if c > high else c
    return low


@dataclass(frozen=True, eq=False)
class SemiActiveLaw:
    """The semi-active part of a law (:class:`mjsusp.laws.controller.FeedbackLaw`): the rule's parameters per axle and
    where the velocities it reads are in the sensor data.

    Attributes
    ----------
    parameters : SkyhookParameters
        The design's rule.
    sky, low, high : numpy.ndarray
        (2,) c_sky, b_min and b_max, front and rear, N·s/m.
    lever : numpy.ndarray
        (2,) +a and −b (m): the body's velocity over each axle is ż_cg + lever·θ̇.
    dampers : numpy.ndarray
        (2,) the actuator ids of the front and rear ``damper_*`` motors.
    heave, pitch : int
        The sensordata columns of ż_cg and θ̇.
    suspension : numpy.ndarray
        (2,) the sensordata columns of the suspensions' velocities.
    """

    parameters: SkyhookParameters
    sky: np.ndarray
    low: np.ndarray
    high: np.ndarray
    lever: np.ndarray
    dampers: np.ndarray
    heave: int
    pitch: int
    suspension: np.ndarray


#: params: c_sky, b_min, b_max (N s/m) and the lever arm (+a, −b; m) of each axle, front then rear; the sensordata
#: columns of ż_cg and θ̇ and of each suspension's velocity
(SKY_F, SKY_R, LOW_F, LOW_R, HIGH_F, HIGH_R, LEVER_F, LEVER_R, HEAVE, PITCH, VELOCITY_F, VELOCITY_R) = range(12)
NPARAMS = 12


@njit(cache=True, nogil=True)
def step(step, dt, sensors, before, road, params, state, out):  # noqa: ARG001 (the seam's signature)
    """No actuator force; each damper −c·v̂ with c from the rule (:func:`damping`) on the centred velocities."""
    out[0] = 0.0
    out[1] = 0.0
    heave = centred(sensors[int(params[HEAVE])], before[int(params[HEAVE])])
    pitch = centred(sensors[int(params[PITCH])], before[int(params[PITCH])])
    for side in range(2):
        column = int(params[VELOCITY_F + side])
        relative = centred(sensors[column], before[column])
        body = heave + params[LEVER_F + side] * pitch
        c = damping(params[SKY_F + side], params[LOW_F + side], params[HIGH_F + side], body, relative)
        out[2 + side] = -(c * relative)
        out[4 + side] = c


def entry(step_, dt, sensors, before, road, sizes, params, state, out):
    """:func:`step`'s C entry point, compiled the first time a run takes the family (:mod:`mjsusp.laws.family`)."""
    step(step_, dt, *views(sensors, before, road, sizes, params, state, out))


def arrays(law: Any, truck_model: Any, dt: float) -> LawArrays:  # noqa: ARG001
    """The rule's params on one compiled truck (:class:`SemiActiveLaw`, ``law.semi_active``); no state."""
    semi = law.semi_active
    params = np.zeros(NPARAMS)
    params[SKY_F : SKY_F + 2], params[LOW_F : LOW_F + 2], params[HIGH_F : HIGH_F + 2] = semi.sky, semi.low, semi.high
    params[LEVER_F : LEVER_F + 2] = semi.lever
    params[HEAVE], params[PITCH] = semi.heave, semi.pitch
    params[VELOCITY_F : VELOCITY_F + 2] = semi.suspension
    return LawArrays(params, np.zeros(0))


def parse(data: dict[str, Any], name: str, source: str) -> ControllerDesign:
    """A semi-active design (``approach = "skyhook"``): its ``[skyhook]`` table, and none of the keys it has no use
    for (the LQR's, the actuators' limits: its actuators give no force)."""
    for key in (*FEEDBACK_KEYS, "force_limit", "power_limit"):
        if key in data:
            raise InputError(
                f"{source}: {key} does not apply to a skyhook design (semi-active dampers: no LQR gains, no actuator "
                "force)"
            )
    table = data.get("skyhook")
    if not isinstance(table, dict):
        raise InputError(f"{source}: a skyhook design needs a [skyhook] table (c_sky, b_min, b_max: [front, rear])")
    for key in table:
        if key not in SKYHOOK_KEYS:
            raise InputError(f"{source}: unknown key skyhook.{key}")
    values = {}
    for key in SKYHOOK_KEYS:
        if key not in table:
            raise InputError(f"{source}: skyhook.{key} is missing ([front, rear] in N s/m)")
        pair = table[key]
        if not isinstance(pair, list) or len(pair) != 2:
            raise InputError(f"{source}: skyhook.{key} must be [front, rear] in N s/m, got {pair!r}")
        for index, value in enumerate(pair):
            check_entry(value, f"{source}: skyhook.{key}[{index}]", MAX_DAMPING, "N s/m")
        values[key] = (float(pair[0]), float(pair[1]))
    for index, axle in enumerate(("front", "rear")):
        low, high = values["b_min"][index], values["b_max"][index]
        if low > high:
            raise InputError(
                f"{source}: skyhook.b_min[{index}] = {shown(low)} is above skyhook.b_max[{index}] = {shown(high)} "
                f"({axle})"
            )
        if high <= 0:
            raise InputError(f"{source}: skyhook.b_max[{index}] must be above 0 N s/m ({axle}), got {shown(high)}")
    parameters = SkyhookParameters(values["c_sky"], values["b_min"], values["b_max"])
    return ControllerDesign(name=name, approach="skyhook", force_limit=None, power_limits=None, skyhook=parameters)


FAMILY = LawFamily(
    name="skyhook",
    approaches=("skyhook",),
    step=step,
    entry=entry,
    arrays=arrays,
    parse=parse,
    keys=("skyhook",),
    columns=DAMPING_COLUMNS,
    variable_damping=True,
)
