"""The seam between a control law and the engine: what a law family gives, and the one compiled call the engine
makes of it every physics step (docs/design.md, "Adding a control law").

A law family (:class:`LawFamily`, one module of :mod:`mjsusp.laws` each: :mod:`~mjsusp.laws.passive`,
:mod:`~mjsusp.laws.lqr`, :mod:`~mjsusp.laws.skyhook`) owns

* the approaches of the design file it takes and how its keys are read (``parse``);
* how a design, applied to a compiled truck, becomes the flat arrays the engine carries for it (``arrays``:
  :class:`LawArrays`, its constants and its state at the run's start), and what its state is at the start of a
  driving run (``start``);
* one compiled function of the signature :data:`LAW_STEP`, which every loop calls at every physics step of every
  truck that runs the family (the constant-speed command of :mod:`mjsusp.sim.constant_kernel` and the complex
  model's forces of :mod:`mjsusp.sim.kernel` alike):

      step(step, dt, sensors, before, road, params, state, out)

  ``sensors`` are the truck's sensor readings at the step's start (after ``mj_step1``), ``before`` the last step's;
  ``road`` the road ahead of the wheels, a row a point (row 0: under the wheels now; columns ``ROAD_*``);
  ``params`` the law's constants and ``state`` its own state, carried from step to step (both from ``arrays``).
  It writes ``out`` (``OUT_*``): the suspension actuators' force commands (N; MuJoCo's force range then clips
  them), the suspension dampers' ctrl (N) and their coefficients over the step (N·s/m);
* the trace columns it adds (``columns``: its dampers' coefficients where they vary) and how its energy is booked
  (``variable_damping``: the ledger books the dampers' work on those coefficients, not on the vehicle's);
* what the run's summary says of its state at the end (``end_summary``).

The engine knows no family by name. Each family's step has a C entry point (``entry``: three lines of the
signature :data:`LAW_ENTRY`, :func:`views` giving the step its arrays, which :attr:`LawFamily.compiled_entry`
compiles as a numba ``cfunc`` the first time a run takes the family, so that a run loads only its own family's
code), and the loops call each truck's family through the entry's address (:func:`apply_law`;
:func:`mjsusp.laws.registry.entries` lists them), as they call MuJoCo's step (:mod:`mjsusp.sim.native`): the
addresses are data, not code, so that a new family needs no change to either loop and no new compilation of them,
and the loops stay cached.
"""

from __future__ import annotations

import os
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from llvmlite import ir
from numba import carray, cfunc, njit, types
from numba.core.caching import FunctionCache
from numba.extending import intrinsic

from mjsusp.core.progress import log
from mjsusp.model import numba_cache  # noqa: F401 (the package's cache stamp, before any decorator)

#: The compiled law's signature: step (int), dt (s), sensors, before (the sensor readings now and at the last
#: step), road (points × ``ROAD_WIDTH``), params, state, out (``OUT_WIDTH``). Every array C-contiguous.
LAW_STEP = types.void(
    types.int64,
    types.float64,
    types.float64[::1],
    types.float64[::1],
    types.float64[:, ::1],
    types.float64[::1],
    types.float64[::1],
    types.float64[::1],
)

_DOUBLES, _INTEGERS = types.CPointer(types.float64), types.CPointer(types.int64)
#: A family's C entry point: step, dt, then the data of sensors, before, road, sizes (int64: the sensors', the road's
#: points, the params' and the state's counts), params, state, out.
LAW_ENTRY = types.void(
    types.int64, types.float64, _DOUBLES, _DOUBLES, _DOUBLES, _INTEGERS, _DOUBLES, _DOUBLES, _DOUBLES
)
SIZE_SENSORS, SIZE_ROAD, SIZE_PARAMS, SIZE_STATE = range(4)

#: ``out``: the front and rear suspension actuators' force (N), the front and rear dampers' ctrl (N), their
#: coefficients over the step (N·s/m)
OUT_FORCE_F, OUT_FORCE_R, OUT_DAMPER_F, OUT_DAMPER_R, OUT_DAMPING_F, OUT_DAMPING_R = range(6)
OUT_WIDTH = 6
#: ``road``'s columns at each point: the road's height under the front and the rear wheel (m) and its slope there
#: (dz/dx; at constant speed the mean over the step, the road's rate over the step ÷ the speed)
ROAD_HEIGHT_F, ROAD_HEIGHT_R, ROAD_SLOPE_F, ROAD_SLOPE_R = range(4)
ROAD_WIDTH = 4
#: The trace columns of a family whose dampers' coefficients vary (``OUT_DAMPING_*`` at each row), N·s/m.
DAMPING_COLUMNS = ("damping_f", "damping_r")

VELOCITY_EPSILON = 1e-9  # m/s, below which the power limit does not bind


@njit(cache=True, nogil=True)
def views(sensors, before, road, sizes, params, state, out) -> tuple:
    """The arrays of a family's step (:data:`LAW_STEP`) on the data its entry point gets (:data:`LAW_ENTRY`)."""
    count = sizes[SIZE_SENSORS]
    return (
        carray(sensors, count),
        carray(before, count),
        carray(road, (sizes[SIZE_ROAD], ROAD_WIDTH)),
        carray(params, sizes[SIZE_PARAMS]),
        carray(state, sizes[SIZE_STATE]),
        carray(out, OUT_WIDTH),
    )


@intrinsic
def _call_entry(typingctx, address, step, dt, sensors, before, road, sizes, params, state, out):
    """Call the family's entry point at ``address`` on the arrays' data (C-contiguous arrays)."""
    signature = types.void(address, step, dt, sensors, before, road, sizes, params, state, out)

    def codegen(context, builder, sig, args):
        data = [context.make_array(kind)(context, builder, value).data for kind, value in zip(sig.args[3:], args[3:])]
        kind = ir.FunctionType(ir.VoidType(), [args[1].type, args[2].type, *(d.type for d in data)])
        builder.call(builder.inttoptr(args[0], kind.as_pointer()), [args[1], args[2], *data])
        return context.get_dummy_value()

    return signature, codegen


@njit(cache=True, nogil=True)
def apply_law(address, step, dt, sensors, before, road, params, state, out, sizes) -> None:
    """One truck's law at one step: its family's entry point at ``address`` (:func:`mjsusp.laws.registry.entries`)
    on its arrays (:data:`LAW_STEP`'s, C-contiguous); ``sizes`` (4 int64) is scratch for their counts."""
    sizes[SIZE_SENSORS] = sensors.size
    sizes[SIZE_ROAD] = road.shape[0]
    sizes[SIZE_PARAMS] = params.size
    sizes[SIZE_STATE] = state.size
    _call_entry(address, step, dt, sensors, before, road, sizes, params, state, out)


@njit(cache=True, nogil=True)
def power_limited_force(force: float, velocity: float, limit: float) -> float:
    """Clip |F| to P/|v| so that |F·v| ≤ P (force N, velocity m/s, limit W; |v| taken as at least
    ``VELOCITY_EPSILON``): the one statement of the rule. numpy.clip's definition, min(max(F, −bound), bound), each
    NaN-propagating as numpy's."""
    speed = abs(velocity)
    bound = limit / (VELOCITY_EPSILON if speed < VELOCITY_EPSILON else speed)  # NaN speed: NaN, as numpy's
    low = -bound
    if not (force > low or force != force):
        force = low
    return force if force < bound or force != force else bound


@njit(cache=True, nogil=True)
def centred(now: float, before: float) -> float:
    """The velocity at the step's instant from the readings at this step and the last, 1.5·now − 0.5·before (m/s):
    MuJoCo's semi-implicit step leaves velocities half a step behind positions (docs/design.md, section 8)."""
    return 1.5 * now - 0.5 * before


@njit(cache=True, nogil=True)
def passive_damper(k_now: float, k_before: float, velocity: float, velocity_before: float) -> float:
    """A damper of fixed coefficient b on the centred suspension velocity: −b·(1.5·v_k − 0.5·v_{k−1}) as
    k_now·v_k + k_before·v_{k−1} (k_now = −1.5·b, k_before = 0.5·b: the law's matrices,
    :func:`mjsusp.laws.controller.feedback_law`), N."""
    return k_now * velocity + k_before * velocity_before


@dataclass(frozen=True, eq=False)
class LawArrays:
    """What the engine carries for one truck's law: its constants and its state at the start (1-D float arrays;
    the family's module lays them out)."""

    params: np.ndarray
    state: np.ndarray


@dataclass(frozen=True, eq=False)
class LawFamily:
    """A family of control laws, as the engine and the design files see it (the module's docstring).

    Attributes
    ----------
    name : str
        The family's name (``passive``, ``lqr``, ``skyhook``, …).
    approaches : tuple of str
        The design files' ``approach`` values it takes.
    step : numba dispatcher
        The compiled law, of the signature :data:`LAW_STEP`.
    entry : function or numba cfunc
        Its C entry point, of the signature :data:`LAW_ENTRY`: ``step(step, dt, *views(...))``; a plain function is
        compiled as a ``cfunc`` (numba's cache kept) the first time :attr:`address` is read.
    arrays : callable
        ``arrays(law, truck_model, dt) -> LawArrays``: the design's law on one compiled truck
        (:class:`mjsusp.laws.controller.FeedbackLaw`), as the step reads it.
    parse : callable
        ``parse(data, name, source) -> ControllerDesign``: the design file's contents, checked (a ValueError
        naming any bad key or value).
    keys : tuple of str
        The design-file keys the family reads beside ``approach`` and ``description``.
    start : callable, optional
        ``start(arrays, speed, road)``: the law's state at the start of a driving run, ``road`` the road under the
        wheels then (``ROAD_*``), the truck at ``speed`` m/s; by default the state ``arrays`` gives.
    end_summary : callable, optional
        ``end_summary(arrays, state, dt) -> dict or None``: what the run's summary (``law``) says of the law's state
        at the run's end.
    columns : tuple of str
        The trace columns the family adds after the fixed ones: its dampers' coefficients (``OUT_DAMPING_*``) at
        every row, where they vary.
    variable_damping : bool
        Whether its dampers' coefficient changes from step to step: the ledger then books the dampers' work on the
        coefficients ``out`` gives (``OUT_DAMPING_*``) rather than on the vehicle's.
    """

    name: str
    approaches: tuple[str, ...]
    step: Any
    entry: Any
    arrays: Callable
    parse: Callable
    keys: tuple[str, ...] = ()
    start: Callable | None = None
    end_summary: Callable | None = None
    columns: tuple[str, ...] = ()
    variable_damping: bool = False

    @property
    def compiled_entry(self) -> Any:
        """The family's entry point as a numba ``cfunc`` (compiled, or loaded from numba's cache, on first use, once
        whichever thread asks; a compilation, once after an install, says so and how long it took). Kept with the
        family (``_compiled_entry``): its code lives as long as the cfunc."""
        with _COMPILING:
            compiled = vars(self).get("_compiled_entry")
            if compiled is None:
                compiled = self.entry if hasattr(self.entry, "address") else self._compile()
                object.__setattr__(self, "_compiled_entry", compiled)  # frozen: set once, here
        return compiled

    def _compile(self) -> Any:
        fresh = uncached(FunctionCache(self.entry))
        if fresh:
            log(f"compiling the {self.name} law for this machine (once after an install; numba keeps it in its cache)")
        started = time.perf_counter()
        compiled = cfunc(LAW_ENTRY, cache=True)(self.entry)
        if fresh:
            log(f"compiled the {self.name} law in {time.perf_counter() - started:.1f} s")
        return compiled

    @property
    def address(self) -> int:
        """The address of :attr:`compiled_entry`, what the loops call."""
        return int(self.compiled_entry.address)

    def __getstate__(self) -> dict[str, Any]:
        """The family without its compiled entry point, which is this process's alone (another compiles its own)."""
        return {name: value for name, value in vars(self).items() if name != "_compiled_entry"}


_COMPILING = threading.RLock()  # one compilation of a family's entry point at a time


def uncached(cache: Any) -> bool:
    """Whether numba's ``cache`` (a dispatcher's ``_cache`` or a :class:`numba.core.caching.FunctionCache`) has no
    index file on disk: the function's first use compiles it."""
    index = getattr(getattr(cache, "_cache_file", None), "_index_path", None)
    return index is None or not os.path.exists(index)


def stacked(arrays: list[LawArrays]) -> tuple[np.ndarray, np.ndarray]:
    """The params and states of a batch's laws as (trucks, width) arrays, each row a truck's, padded with zeros to
    the widest (at least 1 column, so that every row is an array)."""
    rows = []
    for name in ("params", "state"):
        values = [np.asarray(getattr(a, name), dtype=float) for a in arrays]
        table = np.zeros((len(values), max(1, *(v.size for v in values))))
        for row, value in zip(table, values):
            row[: value.size] = value
        rows.append(table)
    return rows[0], rows[1]
