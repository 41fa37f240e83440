"""The passive truck (``approach = "passive"``): no actuator force, the suspension dampers at the vehicle's
coefficients (Table 1.2), on the centred suspension velocity (docs/design.md, section 8)."""

from __future__ import annotations

import numpy as np
from numba import njit

from mjsusp.laws.controller import FeedbackLaw
from mjsusp.laws.design_file import FEEDBACK_FILE_KEYS, feedback_design
from mjsusp.laws.family import LawArrays, LawFamily, passive_damper, views
from mjsusp.model import numba_cache  # noqa: F401 (the package's cache stamp, before any decorator)
from mjsusp.model.mjcf import TruckModel

#: params: each damper's k_now, k_before (N s/m: −1.5·b, 0.5·b), the sensordata column of its suspension's
#: velocity, its coefficient b (N s/m); front then rear
K_NOW_F, K_BEFORE_F, VELOCITY_F, DAMPING_F, K_NOW_R, K_BEFORE_R, VELOCITY_R, DAMPING_R = range(8)
DAMPER_STRIDE = 4
NPARAMS = 8


@njit(cache=True, nogil=True)
def step(step, dt, sensors, before, road, params, state, out):  # noqa: ARG001 (the seam's signature)
    """No actuator force; each damper −b·v̂ (:func:`mjsusp.laws.family.passive_damper`)."""
    out[0] = 0.0
    out[1] = 0.0
    for side in range(2):
        base = DAMPER_STRIDE * side
        column = int(params[base + VELOCITY_F])
        out[2 + side] = passive_damper(params[base + K_NOW_F], params[base + K_BEFORE_F], sensors[column],
                                       before[column])  # fmt: skip
        out[4 + side] = params[base + DAMPING_F]


def entry(step_, dt, sensors, before, road, sizes, params, state, out):
    """:func:`step`'s C entry point, compiled the first time a run takes the family (:mod:`mjsusp.laws.family`)."""
    step(step_, dt, *views(sensors, before, road, sizes, params, state, out))


def damper_params(law: FeedbackLaw, truck_model: TruckModel) -> np.ndarray:
    """The dampers' part of a law's params (:data:`NPARAMS`), from its matrices (the damper rows of K, K_previous)
    and the vehicle's coefficients."""
    params = np.zeros(NPARAMS)
    truck = truck_model.truck
    dampers = (truck_model.damper_front, truck_model.damper_rear)
    for side, name in enumerate(("front", "rear")):
        column = truck_model.sensors[f"suspension_{name}_vel"].start
        base = DAMPER_STRIDE * side
        params[base + K_NOW_F] = law.K[dampers[side], column]
        params[base + K_BEFORE_F] = law.K_previous[dampers[side], column]
        params[base + VELOCITY_F] = column
        params[base + DAMPING_F] = (truck.front if side == 0 else truck.rear).suspension_damping
    return params


def arrays(law: FeedbackLaw, truck_model: TruckModel, dt: float) -> LawArrays:  # noqa: ARG001
    """The passive law's params (its dampers) and its state (none)."""
    return LawArrays(damper_params(law, truck_model), np.zeros(0))


FAMILY = LawFamily(
    name="passive",
    approaches=("passive",),
    step=step,
    entry=entry,
    arrays=arrays,
    parse=feedback_design,
    keys=FEEDBACK_FILE_KEYS,
)
