"""The engine's compiled loops: a chunk of physics steps of a set of trucks, each on its own ``MjData``.

Every step of a truck is ``mj_step1`` (its position and velocity stages), the mode's compiled forces, ``mj_step2``
(its acceleration stage and integration): the steps of a run alone, in the same order on the same numbers, so
that a truck's record does not depend on the trucks it steps with (bit for bit). The trucks keep step with each
other chunk by chunk; within a chunk the two modes order the work as measured fastest.

Constant speed (:func:`constant_steps`): a step at a time for every truck, the command of
:mod:`mjsusp.sim.constant_kernel` in one call for all of them on (trucks, ...) copies of their sensors (its work a
truck is small, so one call's cost is shared), the readings filed into snapshot rows. The complex model
(:func:`driving_steps`): each truck in turn through the chunk, its data staying in the cache, the forces of
:mod:`mjsusp.sim.kernel` working in place on its ``MjData`` arrays (:func:`mjsusp.sim.native.view`) and its rows
of the fleet's constants (:func:`mjsusp.sim.kernel.truck_constants`), then the implicit slip on the state MuJoCo
reached. :func:`run_in_lockstep` runs the shares of a batch on threads.
"""

from __future__ import annotations

import os
import threading
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor

import numpy as np
from numba import njit

from mjsusp.model import numba_cache  # noqa: F401 (the package's cache stamp, before any decorator)
from mjsusp.sim import kernel
from mjsusp.sim.constant_kernel import record, record_and_command
from mjsusp.sim.native import (
    F_CTRL,
    F_ENERGY,
    F_FORCE,
    F_MASS,
    F_QACC,
    F_QFRC,
    F_QPOS,
    F_QVEL,
    F_SENSORS,
    F_XFRC,
    FORWARD,
    STEP1,
    STEP2,
    DataFields,
    call_mujoco,
    timers_off,
    view,
    view3,
)


@njit(nogil=True, cache=True)
def _stage_all(function: int, models: np.ndarray, datas: np.ndarray) -> None:
    """Call MuJoCo's ``function`` on every truck."""
    for n in range(models.size):
        call_mujoco(function, models[n], datas[n])


@njit(nogil=True, cache=True)
def _load_all(fields: np.ndarray, field: int, size: int, out: np.ndarray) -> None:
    """Every truck's MjData array ``field`` (``size`` values) into its row of ``out`` (trucks, size)."""
    for n in range(out.shape[0]):
        out[n] = view(fields[n, field], size)[0]


@njit(nogil=True, cache=True)
def _step_and_command(step, functions, models, datas, fields, sizes, sens, qacc, ctrl, before, now, damping,
                      acceleration, law):  # fmt: skip
    """``mj_step1`` of every truck, its readings filed and its command set (:func:`record_and_command`)."""
    _stage_all(functions[STEP1], models, datas)
    _load_all(fields, F_SENSORS, sizes[F_SENSORS], sens)
    _load_all(fields, F_QACC, sizes[F_QACC], qacc)
    record_and_command(step, sens, qacc, before, now, acceleration, *law, ctrl, damping)
    for n in range(models.size):
        view(fields[n, F_CTRL], sizes[F_CTRL])[0] = ctrl[n]


@njit(nogil=True, cache=True)
def constant_steps(
    start: int,
    count: int,
    functions: np.ndarray,
    models: np.ndarray,
    datas: np.ndarray,
    fields: np.ndarray,
    sizes: np.ndarray,
    staging: tuple,
    buffer: np.ndarray,
    damping: np.ndarray,
    acceleration: np.ndarray,
    law: tuple,
) -> None:
    """Steps ``start`` … ``start + count`` of constant-speed trucks, into snapshot rows 0 … ``count`` of ``buffer``
    (trucks, count + 1, nsensordata + nv) and ``damping`` (trucks, count + 1, 2); ``staging``: (trucks, ...)
    arrays of sensordata, qacc and ctrl for the command, which takes every truck's step at once; ``acceleration``
    is the mask of the sensor columns of the acceleration stage.

    Row 0 (step ``start``'s start) is filed and its command set already; each step's row gets the readings at its
    start, then its accelerations (``qacc``) at the next step's ``mj_step1``; the last row's come from
    ``mj_forward``, so that the next chunk starts at its ``mj_step2``. ``law``:
    :meth:`mjsusp.sim.constant_kernel.Laws.arguments`.
    """
    sens, qacc, ctrl = staging
    for j in range(count):
        if j:  # at j = 0 the last chunk's end (or the start) has done mj_step1 and set the command
            _step_and_command(start + j, functions, models, datas, fields, sizes, sens, qacc, ctrl,
                              buffer[:, j - 1], buffer[:, j], damping[:, j], acceleration, law)  # fmt: skip
        _stage_all(functions[STEP2], models, datas)
    _step_and_command(start + count, functions, models, datas, fields, sizes, sens, qacc, ctrl,
                      buffer[:, count - 1], buffer[:, count], damping[:, count], acceleration, law)  # fmt: skip
    _stage_all(functions[FORWARD], models, datas)  # the last row's accelerations, with its command
    _load_all(fields, F_SENSORS, sizes[F_SENSORS], sens)
    _load_all(fields, F_QACC, sizes[F_QACC], qacc)
    record(sens, qacc, buffer[:, count], buffer[:, count], acceleration)


@njit(nogil=True, cache=True)
def driving_steps(
    first_step: int,
    first_slot: int,
    count: int,
    dt: float,
    functions: np.ndarray,
    models: np.ndarray,
    datas: np.ndarray,
    fields: np.ndarray,
    sizes: np.ndarray,
    constants: tuple,
    buffer: np.ndarray,
) -> None:
    """Physics steps ``first_step`` … ``first_step + count − 1`` of complex-model trucks (each ``MjData`` forwarded
    at its start), each step's records into row ``first_slot + j`` of ``buffer`` (trucks, rows, ncolumns).
    ``constants``: :meth:`mjsusp.sim.fleet.Fleet.constants` of these trucks."""
    for n in range(models.size):
        model, data, one = models[n], datas[n], kernel.truck_constants(constants, n)
        addresses, state, patches, response = one[7], one[8], one[9], one[10]
        qpos, qvel = view(fields[n, F_QPOS], sizes[F_QPOS]), view(fields[n, F_QVEL], sizes[F_QVEL])
        qacc, sens = view(fields[n, F_QACC], sizes[F_QACC]), view(fields[n, F_SENSORS], sizes[F_SENSORS])
        energy, mass = view(fields[n, F_ENERGY], sizes[F_ENERGY]), view(fields[n, F_MASS], sizes[F_MASS])
        ctrl, qfrc = view(fields[n, F_CTRL], sizes[F_CTRL]), view(fields[n, F_QFRC], sizes[F_QFRC])
        xfrc, actuator_force = view3(fields[n, F_XFRC], sizes[F_XFRC], 6), view(fields[n, F_FORCE], sizes[F_FORCE])
        for j in range(count):
            rows = buffer[n, first_slot + j : first_slot + j + 1]
            call_mujoco(functions[STEP1], model, data)
            kernel.forces(first_step + j, dt, qpos, qvel, sens, energy, mass, *one, ctrl, qfrc, xfrc, rows)
            call_mujoco(functions[STEP2], model, data)
            kernel.finish(dt, qpos, qvel, qacc, actuator_force, patches, response, state, addresses, rows)


# ------------------------------------------------------------------------------------------------ the driver


class Share:
    """Trucks that one thread steps, each on its own ``MjData`` (:class:`mjsusp.sim.native.DataFields`), into two
    sets of chunk buffers by turns, so that one chunk's records are handed on while the next is stepped.

    ``first`` is its first truck's index in the whole batch; ``buffers``, two tuples of (trucks, chunk_steps + 1,
    ...) arrays (a truck's rows contiguous, as it steps them). A subclass implements :meth:`step` (the compiled
    chunk into one tuple) and :meth:`deliver`.
    """

    def __init__(self, first: int, fields: DataFields, buffers: list[tuple[np.ndarray, ...]]) -> None:
        self.first, self.fields, self.buffers = first, fields, buffers
        self.warnings: list[list[int]] = [[], []]  # each truck's MuJoCo warnings after the chunk in each buffer
        self._last: tuple[int, int] | None = None  # the buffers and the row count of the last chunk stepped

    def advance(self, start: int, count: int, slot: int) -> None:
        """Rows ``start`` … ``start + count`` into the buffers ``slot`` (0 or 1), whose row 0 is the last chunk's
        last row, carried over from the other buffers; then each truck's count of MuJoCo's warnings."""
        if self._last is not None:
            for now, then in zip(self.buffers[slot], self.buffers[self._last[0]]):
                now[:, 0] = then[:, self._last[1]]
        self.step(start, count, self.buffers[slot])
        self._last = (slot, count)
        self.warnings[slot] = self.fields.warnings()

    def step(self, start: int, count: int, buffers: tuple[np.ndarray, ...]) -> None:
        raise NotImplementedError

    def deliver(self, start: int, count: int, slot: int, take_chunk: Callable) -> None:
        """Hand each truck's rows 0 … ``count`` of the buffers ``slot`` (and its warnings) to ``take_chunk``."""
        raise NotImplementedError


#: Set, every run in lockstep stops before its next chunk (raising :class:`Stopped`): how work stepping in a thread
#: other than the main one is stopped when the main one stops (``mjsusp reproduce``).
STOP = threading.Event()


class Stopped(Exception):
    """A run stopped before its end because :data:`STOP` was set."""


def shares_of(trucks: int, nthread: int) -> list[slice]:
    """The trucks 0 … trucks − 1 split into contiguous, even shares, one a thread (``nthread`` 0: every CPU)."""
    threads = max(1, min(trucks, nthread or os.cpu_count() or 1))
    bounds = [round(i * trucks / threads) for i in range(threads + 1)]
    return [slice(first, last) for first, last in zip(bounds, bounds[1:])]


def run_in_lockstep(shares: Sequence[Share], nstep: int, chunk_steps: int, take_chunk: Callable) -> None:
    """Step the ``shares`` through rows 0 … ``nstep`` in chunks of at most ``chunk_steps`` steps, each share on a
    thread of its own, while this thread hands the chunk before to ``take_chunk`` through the shares (in order).

    A chunk's records are handed on while the next chunk steps (the recorders' numpy work runs beside MuJoCo's
    steps, on a core the steps leave free, or sharing the cores); a failure in them stops the stepping after the
    chunk in flight. MuJoCo's timers are off meanwhile (:func:`mjsusp.sim.native.timers_off`).
    """
    plan = [(start, min(chunk_steps, nstep - start)) for start in range(0, nstep, chunk_steps)]
    with timers_off(), ThreadPoolExecutor(len(shares)) as pool:

        def launch(index: int) -> list:
            if index == len(plan):
                return []
            start, count = plan[index]
            return [pool.submit(share.advance, start, count, index % 2) for share in shares]

        running = launch(0)
        for index, (start, count) in enumerate(plan):
            for future in running:
                future.result()
            if STOP.is_set():
                raise Stopped(f"stopped at step {start + count} of {plan[-1][0] + plan[-1][1]}")
            running = launch(index + 1)
            for share in shares:
                share.deliver(start, count, index % 2, take_chunk)
