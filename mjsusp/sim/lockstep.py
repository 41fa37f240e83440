"""The engine's compiled loops: a chunk of physics steps of a set of trucks, each on its own ``MjData``.

Every step, each truck's position and velocity stages (``mj_step1``), then one call of the mode's compiled forces
for all the trucks at once, then each truck's acceleration stage and integration (``mj_step2``): the steps of a
run alone, in the same order on the same numbers, so that a truck's record does not depend on the trucks it
steps with (bit for bit). The trucks' ``MjData`` arrays are copied in and out of (trucks, ...) staging arrays
around the forces (:mod:`mjsusp.sim.native`), the layout the force kernels take.

Constant speed (:func:`constant_steps`): the command of :mod:`mjsusp.sim.constant_kernel`, the readings filed
into snapshot rows. The complex model (:func:`driving_steps`): the forces of :mod:`mjsusp.sim.kernel`, then its
implicit slip on the state MuJoCo reached.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor

import numpy as np
from numba import njit

from mjsusp.sim import kernel
from mjsusp.sim.constant_kernel import record, record_and_command
from mjsusp.sim.native import (
    F_ACTUATOR_FORCE,
    F_CTRL,
    F_ENERGY,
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
    load,
    store,
)


@njit(nogil=True, cache=True)
def _stage_all(function: int, models: np.ndarray, datas: np.ndarray) -> None:
    """Call MuJoCo's ``function`` on every truck."""
    for n in range(models.size):
        call_mujoco(function, models[n], datas[n])


@njit(nogil=True, cache=True)
def _load_all(fields: np.ndarray, field: int, out: np.ndarray) -> None:
    """Every truck's MjData array ``field`` into its row of ``out`` (trucks, ...)."""
    for n in range(out.shape[0]):
        load(fields[n, field], out[n].reshape(out[n].size))


@njit(nogil=True, cache=True)
def _store_all(values: np.ndarray, fields: np.ndarray, field: int) -> None:
    """Every truck's row of ``values`` (trucks, ...) into its MjData array ``field``."""
    for n in range(values.shape[0]):
        store(values[n].reshape(values[n].size), fields[n, field])


@njit(nogil=True, cache=True)
def _step_and_command(step, functions, models, datas, fields, sens, qacc, ctrl, before, now, damping, acceleration,
                      law):  # fmt: skip
    """``mj_step1`` of every truck, its readings filed and its command set (:func:`record_and_command`)."""
    _stage_all(functions[STEP1], models, datas)
    _load_all(fields, F_SENSORS, sens)
    _load_all(fields, F_QACC, qacc)
    record_and_command(step, sens, qacc, before, now, acceleration, *law, ctrl, damping)
    _store_all(ctrl, fields, F_CTRL)


@njit(nogil=True, cache=True)
def constant_steps(
    start: int,
    count: int,
    functions: np.ndarray,
    models: np.ndarray,
    datas: np.ndarray,
    fields: np.ndarray,
    sens: np.ndarray,
    qacc: np.ndarray,
    ctrl: np.ndarray,
    buffer: np.ndarray,
    damping: np.ndarray,
    acceleration: np.ndarray,
    law: tuple,
) -> None:
    """Steps ``start`` … ``start + count`` of constant-speed trucks, into snapshot rows 0 … ``count`` of ``buffer``
    (count + 1, trucks, nsensordata + nv) and ``damping`` (count + 1, trucks, 2); ``sens``, ``qacc`` and ``ctrl``
    are staging arrays (trucks, ...), ``acceleration`` the mask of the sensor columns of the acceleration stage.

    Row 0 (step ``start``'s start) is filed and its command set already; each step's row gets the readings at its
    start, then its accelerations (``qacc``) at the next step's ``mj_step1``; the last row's come from
    ``mj_forward``, so that the next chunk starts at its ``mj_step2``. ``law``:
    :meth:`mjsusp.sim.constant_kernel.Laws.arguments`.
    """
    for j in range(count):
        if j:  # at j = 0 the last chunk's end (or the start) has done mj_step1 and set the command
            _step_and_command(start + j, functions, models, datas, fields, sens, qacc, ctrl, buffer[j - 1],
                              buffer[j], damping[j], acceleration, law)  # fmt: skip
        _stage_all(functions[STEP2], models, datas)
    _step_and_command(start + count, functions, models, datas, fields, sens, qacc, ctrl, buffer[count - 1],
                      buffer[count], damping[count], acceleration, law)  # fmt: skip
    _stage_all(functions[FORWARD], models, datas)  # the last row's accelerations, with its command
    _load_all(fields, F_SENSORS, sens)
    _load_all(fields, F_QACC, qacc)
    record(sens, qacc, buffer[count], buffer[count], acceleration)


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
    staging: tuple,
    constants: tuple,
    buffer: np.ndarray,
) -> None:
    """Physics steps ``first_step`` … ``first_step + count − 1`` of complex-model trucks (each ``MjData`` forwarded
    at its start), each step's records into ``buffer[first_slot + j]`` (trucks, ncolumns).

    ``staging``: the (trucks, ...) arrays of qpos, qvel, qacc, sensordata, energy, M, ctrl, qfrc_applied,
    xfrc_applied and actuator_force; ``constants``: :meth:`mjsusp.sim.fleet.Fleet.constants` of these trucks.
    """
    qpos, qvel, qacc, sens, energy, mass, ctrl, qfrc, xfrc, actuator_force = staging
    addresses, state, patches, response = constants[9], constants[10], constants[11], constants[12]
    for j in range(count):
        rows = buffer[first_slot + j]
        _stage_all(functions[STEP1], models, datas)
        _load_all(fields, F_QPOS, qpos)
        _load_all(fields, F_QVEL, qvel)
        _load_all(fields, F_SENSORS, sens)
        _load_all(fields, F_ENERGY, energy)
        _load_all(fields, F_MASS, mass)
        kernel.forces(first_step + j, dt, qpos, qvel, sens, energy, mass, *constants, ctrl, qfrc, xfrc, rows)
        _store_all(ctrl, fields, F_CTRL)
        _store_all(qfrc, fields, F_QFRC)
        _store_all(xfrc, fields, F_XFRC)
        _stage_all(functions[STEP2], models, datas)
        _load_all(fields, F_QPOS, qpos)
        _load_all(fields, F_QVEL, qvel)
        _load_all(fields, F_QACC, qacc)
        _load_all(fields, F_ACTUATOR_FORCE, actuator_force)
        kernel.finish(dt, qpos, qvel, qacc, actuator_force, patches, response, state, addresses, rows)
        _store_all(qpos, fields, F_QPOS)
        _store_all(qvel, fields, F_QVEL)


# ------------------------------------------------------------------------------------------------ the driver


class Share:
    """Trucks that one thread steps, each on its own ``MjData`` (:class:`mjsusp.sim.native.DataFields`), into two
    sets of chunk buffers by turns, so that one chunk's records are handed on while the next is stepped.

    ``first`` is its first truck's index in the whole batch; ``buffers``, two tuples of (chunk_steps + 1, trucks,
    ...) arrays. A subclass implements :meth:`step` (the compiled chunk into one tuple) and :meth:`deliver`.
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
                now[0] = then[self._last[1]]
        self.step(start, count, self.buffers[slot])
        self._last = (slot, count)
        self.warnings[slot] = self.fields.warnings()

    def step(self, start: int, count: int, buffers: tuple[np.ndarray, ...]) -> None:
        raise NotImplementedError

    def deliver(self, start: int, count: int, slot: int, take_chunk: Callable) -> None:
        """Hand each truck's rows 0 … ``count`` of the buffers ``slot`` (and its warnings) to ``take_chunk``."""
        raise NotImplementedError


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
    chunk in flight.
    """
    plan = [(start, min(chunk_steps, nstep - start)) for start in range(0, nstep, chunk_steps)]
    with ThreadPoolExecutor(len(shares)) as pool:

        def launch(index: int) -> list:
            if index == len(plan):
                return []
            start, count = plan[index]
            return [pool.submit(share.advance, start, count, index % 2) for share in shares]

        running = launch(0)
        for index, (start, count) in enumerate(plan):
            for future in running:
                future.result()
            running = launch(index + 1)
            for share in shares:
                share.deliver(start, count, index % 2, take_chunk)
