"""MuJoCo's step called from compiled code: the loops step many trucks without the interpreter between steps.

The engine's loops (:mod:`mjsusp.sim.lockstep`) are compiled with numba and call MuJoCo's C functions
``mj_step1``, ``mj_step2`` and ``mj_forward`` themselves, on the ``mjModel``/``mjData`` that the Python bindings
made (``MjModel._address``, ``MjData._address``), through the library the bindings loaded. They read and write each
truck's ``MjData`` arrays in place through their addresses (:class:`DataFields`). Such a loop holds no Python
object, so it runs without the GIL (``nogil``) and two of them step two sets of trucks on two cores at once.

The functions' addresses are arguments of the compiled code, not constants in it, so that numba can cache it.

MuJoCo's profiling timers (``MjData.timer``) read a clock through ``mjcb_time`` at every stage of a step, and the
bindings (mujoco 4) install a clock there by default, which ``mujoco.set_mjcb_time(None)`` puts back: the steps
run under :func:`timers_off`, which sets the pointer itself to NULL, the C API's "no timers" (on a host whose
clock read costs ~0.3 µs, a plain ``mj_step`` loop of a run's model took 6.4 µs a step with them, 5.3 without).
"""

from __future__ import annotations

import contextlib
import ctypes
import functools
import threading
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
from llvmlite import ir
from numba import carray, njit, types
from numba.extending import intrinsic

from mjsusp.model import numba_cache  # noqa: F401 (the package's cache stamp, before any decorator)

#: the MjData arrays the loops read or write, in the order of :class:`DataFields`' columns
FIELDS = (
    "qpos", "qvel", "qacc", "ctrl", "qfrc_applied", "xfrc_applied", "sensordata", "energy", "M", "actuator_force",
)  # fmt: skip
(F_QPOS, F_QVEL, F_QACC, F_CTRL, F_QFRC, F_XFRC, F_SENSORS, F_ENERGY, F_MASS, F_FORCE) = range(len(FIELDS))


@functools.lru_cache(maxsize=1)
def _library() -> ctypes.CDLL:
    """The MuJoCo library that the bindings loaded (the loader returns the library already loaded)."""
    names = [path for path in Path(mujoco.__file__).parent.glob("libmujoco.so*")]
    names += [path for path in Path(mujoco.__file__).parent.glob("libmujoco*.dylib")]
    names += [path for path in Path(mujoco.__file__).parent.glob("mujoco*.dll")]
    if not names:
        raise RuntimeError(f"no MuJoCo library beside {mujoco.__file__}")
    return ctypes.CDLL(str(names[0]))


@functools.lru_cache(maxsize=1)
def step_functions() -> np.ndarray:
    """The addresses of ``mj_step1``, ``mj_step2`` and ``mj_forward`` in the MuJoCo library that the bindings
    loaded (int64, in that order)."""
    library = _library()
    return np.array(
        [ctypes.cast(getattr(library, name), ctypes.c_void_p).value for name in ("mj_step1", "mj_step2", "mj_forward")],
        dtype=np.int64,
    )


STEP1, STEP2, FORWARD = range(3)


class SharedSetting:
    """A process-wide MuJoCo setting (a callback) that blocks in any thread hold at one value: the first block to
    open sets it, the last to close puts back what the first found. ``get`` reads it, ``put`` writes it."""

    def __init__(self, get: Callable[[], Any], put: Callable[[Any], None]) -> None:
        self._get, self._put = get, put
        self._lock = threading.Lock()
        self._open = 0  # blocks open now
        self._before: Any = None  # what the first of them found

    @contextlib.contextmanager
    def held(self, value: Any) -> Iterator[None]:
        """The setting at ``value`` while the block runs (and while any other block holds it)."""
        with self._lock:
            if not self._open:
                self._before = self._get()
                self._put(value)
            self._open += 1
        try:
            yield
        finally:
            with self._lock:
                self._open -= 1
                if not self._open:
                    self._put(self._before)


@functools.lru_cache(maxsize=1)
def _time_pointer() -> ctypes.c_void_p | None:
    """MuJoCo's ``mjcb_time`` itself (None where the library does not export it)."""
    try:
        return ctypes.c_void_p.in_dll(_library(), "mjcb_time")
    except ValueError:
        return None


def time_callback() -> int | None:
    """The address in MuJoCo's ``mjcb_time`` now (None: no timers)."""
    pointer = _time_pointer()
    return None if pointer is None else pointer.value


def _put_time_callback(address: int | None) -> None:
    _time_pointer().value = address


_TIME_CALLBACK = SharedSetting(time_callback, _put_time_callback)


def timers_off() -> contextlib.AbstractContextManager[None]:
    """MuJoCo's timers off (``mjcb_time`` NULL) while the block runs; the callback there before is back after it.

    Blocks may run at once in several threads: the timers are off while any is open (:class:`SharedSetting`).
    Where the library does not export ``mjcb_time``, the block runs as the timers are."""
    return contextlib.nullcontext() if _time_pointer() is None else _TIME_CALLBACK.held(None)


@intrinsic
def call_mujoco(typingctx, function, model, data):
    """Call the C function at ``function`` (``void f(const mjModel*, mjData*)``) on the addresses ``model``,
    ``data``."""
    signature = types.void(types.int64, types.int64, types.int64)

    def codegen(context, builder, sig, args):
        pointer = ir.IntType(8).as_pointer()
        kind = ir.FunctionType(ir.VoidType(), [pointer, pointer])
        target = builder.inttoptr(args[0], kind.as_pointer())
        builder.call(target, [builder.inttoptr(args[1], pointer), builder.inttoptr(args[2], pointer)])
        return context.get_dummy_value()

    return signature, codegen


@intrinsic
def _doubles(typingctx, address):
    """The address as a pointer to float64."""
    signature = types.CPointer(types.float64)(types.int64)

    def codegen(context, builder, sig, args):
        return builder.inttoptr(args[0], context.get_value_type(types.CPointer(types.float64)))

    return signature, codegen


@njit(nogil=True, cache=True)
def view(address: int, columns: int) -> np.ndarray:
    """The ``columns`` float64 values at ``address`` as a (1, columns) array (a truck's row, in place)."""
    return carray(_doubles(address), (1, columns))


@njit(nogil=True, cache=True)
def view3(address: int, rows: int, columns: int) -> np.ndarray:
    """The values at ``address`` as a (1, rows, columns) array (e.g. ``xfrc_applied``, in place)."""
    return carray(_doubles(address), (1, rows, columns))


class DataFields:
    """Each truck's model and data, and the addresses of its :data:`FIELDS`, as the compiled loops take them.

    Keeps the ``MjData`` objects (and so their memory) alive while it lives.
    """

    def __init__(self, models: Sequence[mujoco.MjModel], datas: Sequence[mujoco.MjData]) -> None:
        self.mj_models, self.mj_datas = list(models), list(datas)
        self.models = np.array([model._address for model in models], dtype=np.int64)
        self.datas = np.array([data._address for data in datas], dtype=np.int64)
        self.fields = np.array([[getattr(data, name).ctypes.data for name in FIELDS] for data in datas], dtype=np.int64)
        #: each field's size (its values; ``xfrc_applied``'s rows, of 6), the same for every truck of one layout
        self.sizes = np.array([getattr(datas[0], name).shape[0] for name in FIELDS], dtype=np.int64)
        for data in datas:
            if [getattr(data, name).shape[0] for name in FIELDS] != list(self.sizes):
                raise ValueError("the trucks' models do not share one layout")
        for name in FIELDS:  # the loops read them as contiguous float64 arrays
            for data in datas:
                array = getattr(data, name)
                if array.dtype != np.float64 or not array.flags.c_contiguous:
                    raise ValueError(f"MjData.{name} is not a contiguous float64 array")

    def staging(self, name: str) -> np.ndarray:
        """A (trucks, ...) array of the field ``name``'s shape, for the loops to copy it in and out."""
        return np.zeros((len(self.mj_datas), *getattr(self.mj_datas[0], name).shape))

    def warnings(self) -> list[int]:
        """Each truck's count of MuJoCo's warnings so far."""
        return [int(data.warning.number.sum()) for data in self.mj_datas]
