"""A dense quadratic program solved from a compiled law, by DAQP's C function ``daqp_quadprog`` called through its
address (as :mod:`mjsusp.sim.native` calls MuJoCo's step), without the interpreter:

    minimize 0.5·z'Hz + f'z   subject to   blower[:ms] ≤ z[:ms] ≤ bupper[:ms],   blower[ms:] ≤ A·z ≤ bupper[ms:]

``ms`` simple bounds on the first variables, then one general constraint a row of ``A``: ``m = ms + rows`` in all,
the bounds' arrays of length ``m`` (DAQP's own statement of the problem, docs.daqp "C interface").

:func:`solve` takes only C-contiguous float64 arrays and numbers, so that a law (:mod:`mjsusp.laws.family`) keeps
every one of them as a slice of its flat ``params`` (H, A, the address) and ``state`` (f, the bounds, the
constraints' flags, z, the multipliers, the work array). The constraints' flags (``sense``, DAQP's bits: 1 active,
2 active at the lower bound, 4 immutable, 8 soft; an equality is 5) are float64 numbers there; :func:`solve` copies
them into an int32 region of ``work`` for DAQP and, after an optimal solve, writes the final working set back into
them (DAQP 0.11 keeps its own copy and leaves the caller's flags as they were): calling :func:`solve` again with
the same ``sense`` starts from the last solution's active constraints (a warm start: typically 0 or 1 iteration
where the data moved little). DAQP's two structs (``DAQPProblem``, ``DAQPResult``) are built on the stack of the
compiled call, their layouts those of DAQP's ``include/types.h`` and ``include/api.h`` (read by hand: hence the
``daqp>=0.11,<0.12`` bound of the project's dependencies).

``daqp_quadprog`` allocates its workspace (C ``malloc``) and frees it at every call: no Python object, so a law
calls it without the GIL, but it is not an allocation-free solve.

The address (:func:`solver_address`) is valid in the process that took it only: a law's ``arrays`` takes it where
the run's loops run, as the engine takes MuJoCo's (:func:`mjsusp.sim.native.step_functions`).
"""

from __future__ import annotations

import ctypes
import functools

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

from mjsusp.model import numba_cache  # noqa: F401 (the package's cache stamp, before any decorator)

#: DAQP's exit flags (docs.daqp "Parameters": 2 soft-optimal, 1 optimal, -1 infeasible, -2 cycling, -3 unbounded,
#: -4 iteration limit, -5 non-convex, -6 initial working set overdetermined, -7 time limit, -8 unsupported). A
#: positive flag is a solution; any other leaves ``z`` undefined.
EXIT_SOFT_OPTIMAL, EXIT_OPTIMAL = 2, 1
EXIT_INFEASIBLE, EXIT_CYCLE, EXIT_UNBOUNDED, EXIT_ITERATION_LIMIT = -1, -2, -3, -4
EXIT_NONCONVEX, EXIT_OVERDETERMINED, EXIT_TIME_LIMIT, EXIT_UNSUPPORTED = -5, -6, -7, -8
#: :func:`solve`'s own flag: the arrays' sizes do not agree (DAQP not called)
EXIT_BAD_SIZES = -100

#: The constraints' flags (DAQP's ``sense`` bits, include/constants.h)
ACTIVE, LOWER, IMMUTABLE, SOFT = 1, 2, 4, 8
EQUALITY = ACTIVE + IMMUTABLE

#: ``work``'s fixed part: the settings' switch (0: DAQP's defaults), the last solve's objective value, its time (s:
#: DAQP's own setup and solve times, which the wheel measures: it is built with PROFILING), then room for a
#: ``DAQPSettings`` struct (:func:`limit_iterations`); the int32 flags follow (:func:`work_size`).
WORK_SETTINGS_ON, WORK_FVAL, WORK_TIME = 0, 1, 2
WORK_SETTINGS = 3
SETTINGS_SLOTS = 32  # float64 slots for DAQPSettings: 0.11.0's is 136 bytes (17 slots)
WORK_SIZE = WORK_SETTINGS + SETTINGS_SLOTS

_PROBLEM_BYTES, _RESULT_BYTES = 80, 64  # sizeof(DAQPProblem), sizeof(DAQPResult) on x86-64 (LP64)
_PAD = 8  # int64 words of zeros after each struct, should a field have been appended


def work_size(m: int) -> int:
    """The length of :func:`solve`'s ``work`` (float64) for ``m`` constraints (bounds and rows together)."""
    return WORK_SIZE + (m + 1) // 2


@functools.lru_cache(maxsize=1)
def _library() -> ctypes.CDLL:
    """The daqp extension module, whose C API it exports as dynamic symbols."""
    try:
        import daqp
    except ImportError as error:
        raise RuntimeError("the QP laws need the 'daqp' package (pip install 'daqp>=0.11,<0.12')") from error
    return ctypes.CDLL(daqp.__file__)


@functools.lru_cache(maxsize=1)
def solver_address() -> int:
    """The address of DAQP's ``daqp_quadprog`` in this process, for :func:`solve` (exact as a float64: the law may
    carry it in its float ``params``)."""
    address = ctypes.cast(_library().daqp_quadprog, ctypes.c_void_p).value
    if not address or address >= 2**53:
        raise RuntimeError(f"daqp_quadprog's address {address!r} is not exact as a float64")
    return int(address)


@functools.lru_cache(maxsize=1)
def _default_settings() -> np.ndarray:
    """DAQP's default ``DAQPSettings`` (``daqp_default_settings``) as SETTINGS_SLOTS float64 slots, after checking
    that the fields this module writes lie where include/types.h puts them: ``primal_tol`` (byte 0), ``dual_tol``
    (8), ``cycle_tol`` (int, 40), ``iter_limit`` (int, 44) hold the documented defaults 1e-6, 1e-12, 10, 10000, and
    the struct ends inside the slots."""
    sentinel = -123456.75
    buffer = np.full(SETTINGS_SLOTS + 16, sentinel)
    _library().daqp_default_settings(ctypes.c_void_p(buffer.ctypes.data))
    integers = buffer[5:6].view(np.int32)
    if not (
        buffer[0] == 1e-6
        and buffer[1] == 1e-12
        and integers[0] == 10
        and integers[1] == 10000
        and np.all(buffer[SETTINGS_SLOTS:] == sentinel)
    ):
        raise RuntimeError("DAQP's settings struct is not laid out as mjsusp.laws.qp reads it (daqp 0.11 expected)")
    return buffer[:SETTINGS_SLOTS].copy()


def limit_iterations(work: np.ndarray, iter_limit: int | None) -> None:
    """Have :func:`solve` run DAQP with its default settings but at most ``iter_limit`` iterations (the flag
    ``EXIT_ITERATION_LIMIT`` past it); None: DAQP's defaults (a NULL settings pointer; 10000 iterations)."""
    if iter_limit is None:
        work[WORK_SETTINGS_ON] = 0.0
        return
    if not 0 < iter_limit < 2**31:
        raise ValueError(f"iter_limit {iter_limit} is not a positive int32")
    settings = _default_settings().copy()
    settings[5:6].view(np.int32)[1] = iter_limit
    work[WORK_SETTINGS : WORK_SETTINGS + SETTINGS_SLOTS] = settings
    work[WORK_SETTINGS_ON] = 1.0


@intrinsic
def _quadprog(typingctx, address, n, m, ms, H, f, A, bupper, blower, sense, x, lam, settings, use_settings):
    """``daqp_quadprog(&result, &problem, settings)`` at ``address``: the structs on the stack, their pointers the
    arrays' data (``sense`` int32, the rest float64, C-contiguous); ``settings`` NULL where ``use_settings`` is 0.
    Gives (exitflag, iterations, fval, setup time + solve time)."""
    signature = types.Tuple((types.int64, types.int64, types.float64, types.float64))(
        address, n, m, ms, H, f, A, bupper, blower, sense, x, lam, settings, use_settings
    )

    def codegen(context, builder, sig, args):
        i32, i64, double = ir.IntType(32), ir.IntType(64), ir.DoubleType()
        doubles, integers = double.as_pointer(), i32.as_pointer()
        problem_type = ir.LiteralStructType(
            [i32, i32, i32, doubles, doubles, doubles, doubles, doubles, integers, integers, i32, i32]
        )
        result_type = ir.LiteralStructType([doubles, doubles, double, double, i32, i32, i32, double, double])
        data = {
            name: context.make_array(kind)(context, builder, value).data
            for name, kind, value in zip(("H", "f", "A", "bu", "bl", "sense", "x", "lam", "settings"), sig.args[4:13],
                                         args[4:13])
        }  # fmt: skip
        target = context.target_data
        if problem_type.get_abi_size(target) != _PROBLEM_BYTES or result_type.get_abi_size(target) != _RESULT_BYTES:
            raise TypeError("DAQP's structs do not have their x86-64 sizes on this target")
        padding = ir.ArrayType(i64, _PAD)
        problem_slot = cgutils.alloca_once(builder, ir.LiteralStructType([problem_type, padding]))
        result_slot = cgutils.alloca_once(builder, ir.LiteralStructType([result_type, padding]))
        builder.store(ir.Constant(problem_slot.type.pointee, None), problem_slot)
        builder.store(ir.Constant(result_slot.type.pointee, None), result_slot)
        problem = cgutils.gep_inbounds(builder, problem_slot, 0, 0)
        result = cgutils.gep_inbounds(builder, result_slot, 0, 0)

        def put(struct, index, value):
            builder.store(value, cgutils.gep_inbounds(builder, struct, 0, index))

        for index, value in enumerate(args[1:4]):  # n, m, ms
            put(problem, index, builder.trunc(value, i32))
        for index, name in enumerate(("H", "f", "A", "bu", "bl", "sense"), start=3):
            put(problem, index, data[name])  # break_points NULL, nh 0, problem_type 0 (a QP): the zeros
        put(result, 0, data["x"])
        put(result, 1, data["lam"])
        put(result, 4, ir.Constant(i32, EXIT_BAD_SIZES))  # what stays if DAQP returns before writing it

        on = builder.icmp_signed("!=", args[13], ir.Constant(args[13].type, 0))
        chosen = builder.select(on, data["settings"], ir.Constant(doubles, None))
        byte = ir.IntType(8).as_pointer()
        kind = ir.FunctionType(ir.VoidType(), [byte, byte, byte])
        function = builder.inttoptr(args[0], kind.as_pointer())
        builder.call(function, [builder.bitcast(v, byte) for v in (result, problem, chosen)])

        def get(index):
            return builder.load(cgutils.gep_inbounds(builder, result, 0, index))

        flag, iterations = builder.sext(get(4), i64), builder.sext(get(5), i64)
        seconds = builder.fadd(get(7), get(8))
        return context.make_tuple(builder, sig.return_type, [flag, iterations, get(2), seconds])

    return signature, codegen


@njit(cache=True, nogil=True)
def _to_int(flag: float) -> np.int32:
    """A constraint's flags, a float64 number, as DAQP's int (anything but 0 … 63 taken as 0)."""
    return np.int32(flag) if 0.0 <= flag < 64.0 else np.int32(0)


@njit(cache=True, nogil=True)
def solve(address, H, f, A, bupper, blower, ms, sense, z, lam, work) -> tuple[int, int]:
    """Solve the QP (the module's docstring) with DAQP's ``daqp_quadprog`` at ``address`` (int or float64,
    :func:`solver_address`), z ← the solution, lam ← the multipliers (one a constraint: > 0 at the upper bound,
    < 0 at the lower, 0 where inactive), ``work[WORK_FVAL]`` ← the objective's value.

    ``H`` (n × n, positive definite), ``A`` (m − ms rows × n; any (0, n) array where there are none), ``f``
    (n), ``bupper``, ``blower`` (m), ``sense`` (m, the flags as numbers), ``z`` (n), ``lam`` (m), ``work``
    (:func:`work_size`, zeros or as :func:`limit_iterations` left it): C-contiguous float64 arrays; ``ms`` an int.
    ``work[WORK_TIME]`` ← the solve's time as DAQP measured it (its setup and its iterations, s).

    Gives (exitflag, iterations): DAQP's flag (``EXIT_*``; ``EXIT_BAD_SIZES`` where the sizes disagree, DAQP not
    called). After a solution (flag > 0) ``sense`` holds its working set (ACTIVE, and LOWER where the lower bound
    holds) beside the constraints' other flags, for the next call's warm start; after a failure its working-set
    flags are cleared, so that the next call starts cold. Immutable constraints' flags are left as given. (DAQP drops
    from a warm start the active constraints that are linearly dependent on the others; ``EXIT_OVERDETERMINED``
    comes of inconsistent equalities only, which a cold start does not mend.)
    """
    n = f.size
    m = bupper.size
    ms = np.int64(ms)
    if (
        H.shape[0] != n
        or H.shape[1] != n
        or blower.size != m
        or sense.size != m
        or lam.size != m
        or z.size != n
        or ms < 0
        or ms > min(m, n)
        or A.shape[0] != m - ms
        or (A.shape[0] > 0 and A.shape[1] != n)
        or work.size < WORK_SETTINGS + SETTINGS_SLOTS + (m + 1) // 2
        or n == 0
    ):
        return EXIT_BAD_SIZES, 0
    target = np.int64(address)
    flags = work[WORK_SIZE : WORK_SIZE + (m + 1) // 2].view(np.int32)
    for i in range(m):
        flags[i] = _to_int(sense[i])
    settings = work[WORK_SETTINGS : WORK_SETTINGS + SETTINGS_SLOTS]
    use = np.int64(work[WORK_SETTINGS_ON] != 0.0)
    exitflag, iterations, fval, seconds = _quadprog(target, n, m, ms, H, f, A, bupper, blower, flags, z, lam,
                                                    settings, use)  # fmt: skip
    work[WORK_FVAL] = fval if exitflag > 0 else np.nan
    work[WORK_TIME] = seconds
    for i in range(m):
        flag = _to_int(sense[i])
        if flag & IMMUTABLE:
            continue
        flag &= ~(ACTIVE | LOWER)
        if exitflag > 0:
            if lam[i] > 0.0:
                flag |= ACTIVE
            elif lam[i] < 0.0:
                flag |= ACTIVE | LOWER
        sense[i] = flag
    return exitflag, iterations


@njit(cache=True, nogil=True)
def residual(H, f, A, bupper, blower, ms, z) -> float:
    """The largest violation of the QP's constraints at ``z`` (the bounds on z[:ms], then each row of A·z; ``H``
    and ``f`` unused, for a call like :func:`solve`'s): 0 where z satisfies them all, NaN where z holds a NaN."""
    worst = 0.0
    for i in range(ms):
        value = z[i]
        if value != value:
            return np.nan
        worst = max(worst, value - bupper[i], blower[i] - value)
    for row in range(A.shape[0]):
        value = 0.0
        for j in range(z.size):
            value += A[row, j] * z[j]
        if value != value:
            return np.nan
        worst = max(worst, value - bupper[ms + row], blower[ms + row] - value)
    return worst
