"""The dense QP that compiled laws solve through DAQP's C function (mjsusp.laws.qp), checked against DAQP's own
Python interface."""

import sys

import numpy as np
import pytest
from numba import njit

daqp = pytest.importorskip("daqp")

from mjsusp.laws import qp  # noqa: E402

ADDRESS = qp.solver_address()


def random_qp(rng, n, ms, rows):
    """A strictly convex QP whose bounds hold z = 0 strictly (so it is feasible) and bind at the optimum."""
    root = rng.standard_normal((n, n))
    H = root @ root.T + n * np.eye(n)
    f = 30.0 * rng.standard_normal(n)
    A = rng.standard_normal((rows, n))
    bupper = np.r_[rng.uniform(0.2, 1.0, ms), rng.uniform(0.5, 2.0, rows)]
    blower = -np.r_[rng.uniform(0.2, 1.0, ms), rng.uniform(0.5, 2.0, rows)]
    return H, f, A, bupper, blower


def solve(H, f, A, bupper, blower, ms, sense=None, work=None, address=ADDRESS):
    m = bupper.size
    sense = np.zeros(m) if sense is None else sense
    work = np.zeros(qp.work_size(m)) if work is None else work
    z, lam = np.full(f.size, np.nan), np.zeros(m)
    exitflag, iterations = qp.solve(address, H, f, A, bupper, blower, ms, sense, z, lam, work)
    return z, lam, exitflag, iterations, sense, work


SIZES = [(42, 42, 80), (42, 42, 80), (42, 42, 80), (3, 0, 4), (4, 4, 0), (6, 3, 5), (10, 10, 12), (8, 5, 20)]


@pytest.mark.parametrize("case", range(len(SIZES)))
def test_the_solution_is_daqps_own(case):
    n, ms, rows = SIZES[case]
    rng = np.random.default_rng(case)
    H, f, A, bupper, blower = random_qp(rng, n, ms, rows)
    z, lam, exitflag, iterations, sense, work = solve(H, f, A, bupper, blower, ms, address=float(ADDRESS))
    x, fval, flag, info = daqp.solve(H, f, A, bupper, blower, np.zeros(bupper.size, dtype=np.int32))
    assert exitflag == flag == qp.EXIT_OPTIMAL
    np.testing.assert_allclose(z, x, rtol=0, atol=1e-9)
    np.testing.assert_allclose(lam, info["lam"], rtol=0, atol=1e-9)
    assert iterations == info["iterations"]
    assert work[qp.WORK_FVAL] == pytest.approx(fval, rel=1e-12)
    assert np.count_nonzero(lam) > 0  # the constraints bind: the solve is not the unconstrained one


def test_an_equality_row_holds():
    rng = np.random.default_rng(11)
    H, f, A, bupper, blower = random_qp(rng, 6, 6, 3)
    bupper[6] = blower[6] = 0.25  # row 0 of A: an equality, flagged so
    sense = np.zeros(9)
    sense[6] = qp.EQUALITY
    z, _, exitflag, _, sense, _ = solve(H, f, A, bupper, blower, 6, sense=sense)
    x, _, flag, _ = daqp.solve(H, f, A, bupper, blower, sense.astype(np.int32))
    assert exitflag == flag == qp.EXIT_OPTIMAL
    np.testing.assert_allclose(z, x, rtol=0, atol=1e-9)
    assert A[0] @ z == pytest.approx(0.25, abs=1e-12)
    assert sense[6] == qp.EQUALITY  # an immutable constraint's flags are left as given


@pytest.mark.parametrize("seed", range(4))
def test_the_returned_working_set_warm_starts_the_next_solve(seed):
    rng = np.random.default_rng(100 + seed)
    H, f, A, bupper, blower = random_qp(rng, 42, 42, 80)
    z, lam, exitflag, cold, sense, work = solve(H, f, A, bupper, blower, 42)
    assert exitflag == qp.EXIT_OPTIMAL and cold > 5
    active = sense.astype(int) & qp.ACTIVE
    assert np.array_equal(active != 0, lam != 0)
    assert np.array_equal((sense.astype(int) & qp.LOWER) != 0, lam < 0)
    again, _, exitflag, warm, sense, _ = solve(H, f, A, bupper, blower, 42, sense=sense, work=work)
    assert exitflag == qp.EXIT_OPTIMAL and warm <= 1
    np.testing.assert_allclose(again, z, rtol=0, atol=1e-12)
    # a step later the data have moved a little (an MPC's next step): the warm start still beats the cold one
    moved = f + 0.5 * rng.standard_normal(f.size)
    x = daqp.solve(H, moved, A, bupper, blower, np.zeros(122, dtype=np.int32))[0]
    after, _, exitflag, warm, _, _ = solve(H, moved, A, bupper, blower, 42, sense=sense, work=work)
    _, _, _, cold_moved, _, _ = solve(H, moved, A, bupper, blower, 42)
    assert exitflag == qp.EXIT_OPTIMAL and warm < cold_moved
    np.testing.assert_allclose(after, x, rtol=0, atol=1e-9)


def test_an_infeasible_qp_returns_a_negative_flag_and_clears_the_working_set():
    H, f = np.diag([1.0, 2.0, 3.0]), np.array([-5.0, 1.0, -1.0])
    A = np.array([[1.0, 1.0, 0.0]])
    bupper, blower = np.r_[np.ones(3), 10.0], np.r_[-np.ones(3), 5.0]  # z0 + z1 ≥ 5 with |z| ≤ 1
    sense = np.array([qp.ACTIVE, 0.0, qp.ACTIVE + qp.LOWER, 0.0])
    _, _, exitflag, _, sense, work = solve(H, f, A, bupper, blower, 3, sense=sense)
    assert exitflag == qp.EXIT_INFEASIBLE
    assert np.all(sense == 0.0) and np.isnan(work[qp.WORK_FVAL])
    blower[3] = 1.5  # feasible again: the same arrays solve
    z, _, exitflag, _, _, _ = solve(H, f, A, bupper, blower, 3, sense=sense, work=work)
    assert exitflag == qp.EXIT_OPTIMAL and z[0] + z[1] == pytest.approx(1.5, abs=1e-12)


def test_a_non_convex_qp_and_disagreeing_sizes_return_negative_flags():
    H, f = -np.eye(3), np.ones(3)
    A = np.zeros((0, 3))
    _, _, exitflag, _, _, _ = solve(H, f, A, np.ones(3), -np.ones(3), 3)
    assert exitflag == qp.EXIT_NONCONVEX
    H = np.eye(3)
    _, _, exitflag, _, _, _ = solve(H, f, np.zeros((1, 3)), np.ones(3), -np.ones(3), 3)  # a row too many
    assert exitflag == qp.EXIT_BAD_SIZES
    z, lam = np.zeros(3), np.zeros(3)
    assert qp.solve(ADDRESS, H, f, A, np.ones(3), -np.ones(3), 3, np.zeros(3), z, lam, np.zeros(3))[0] == (
        qp.EXIT_BAD_SIZES
    )  # work too short


def test_an_iteration_limit_stops_daqp_there():
    rng = np.random.default_rng(7)
    H, f, A, bupper, blower = random_qp(rng, 42, 42, 80)
    work = np.zeros(qp.work_size(122))
    qp.limit_iterations(work, 3)
    _, _, exitflag, iterations, _, _ = solve(H, f, A, bupper, blower, 42, work=work)
    assert (exitflag, iterations) == (qp.EXIT_ITERATION_LIMIT, 3)
    qp.limit_iterations(work, None)
    z, _, exitflag, _, _, _ = solve(H, f, A, bupper, blower, 42, work=work)
    assert exitflag == qp.EXIT_OPTIMAL
    with pytest.raises(ValueError):
        qp.limit_iterations(work, 0)


N, MS, ROWS = 42, 42, 80
M = MS + ROWS


@njit(cache=True, nogil=True)
def law_like(params, state):
    """A law's step: every array of the QP a slice of its flat params (address, H, A) and state (f, bupper,
    blower, sense, z, lam, work)."""
    H = params[1 : 1 + N * N].reshape((N, N))
    A = params[1 + N * N : 1 + N * N + ROWS * N].reshape((ROWS, N))
    f = state[0:N]
    bupper = state[N : N + M]
    blower = state[N + M : N + 2 * M]
    sense = state[N + 2 * M : N + 3 * M]
    z = state[N + 3 * M : 2 * N + 3 * M]
    lam = state[2 * N + 3 * M : 2 * N + 4 * M]
    work = state[2 * N + 4 * M :]
    exitflag, iterations = qp.solve(params[0], H, f, A, bupper, blower, MS, sense, z, lam, work)
    return exitflag, iterations, qp.residual(H, f, A, bupper, blower, MS, z)


def test_a_compiled_law_solves_on_slices_of_its_flat_arrays():
    rng = np.random.default_rng(3)
    H, f, A, bupper, blower = random_qp(rng, N, MS, ROWS)
    params = np.r_[float(ADDRESS), H.ravel(), A.ravel()]
    state = np.r_[f, bupper, blower, np.zeros(M), np.zeros(N), np.zeros(M), np.zeros(qp.work_size(M))]
    exitflag, cold, worst = law_like(params, state)
    x, _, flag, info = daqp.solve(H, f, A, bupper, blower, np.zeros(M, dtype=np.int32))
    assert exitflag == flag == qp.EXIT_OPTIMAL and cold == info["iterations"]
    np.testing.assert_allclose(state[N + 3 * M : 2 * N + 3 * M], x, rtol=0, atol=1e-9)
    assert worst < 1e-9
    exitflag, warm, _ = law_like(params, state)  # the state carries the working set to the next step
    assert exitflag == qp.EXIT_OPTIMAL and warm <= 1


def test_the_residual_is_the_largest_violation():
    rng = np.random.default_rng(5)
    H, f, A, bupper, blower = random_qp(rng, 10, 10, 12)
    z, _, exitflag, _, _, _ = solve(H, f, A, bupper, blower, 10)
    assert exitflag == qp.EXIT_OPTIMAL
    assert qp.residual(H, f, A, bupper, blower, 10, z) < 1e-9
    assert qp.residual(H, f, A, bupper, blower, 10, np.zeros(10)) == 0.0
    outside = np.zeros(10)
    outside[2] = bupper[2] + 0.3  # a bound broken by 0.3 and the rows by what A·z gives
    rows = A @ outside
    expected = max(0.3, *(rows - bupper[10:]), *(blower[10:] - rows))
    assert qp.residual(H, f, A, bupper, blower, 10, outside) == pytest.approx(expected, rel=1e-12)
    assert qp.residual(H, f, A, bupper, blower, 10, outside) >= 0.3
    outside[0] = np.nan
    assert np.isnan(qp.residual(H, f, A, bupper, blower, 10, outside))


def test_a_missing_daqp_is_named(monkeypatch):
    monkeypatch.setitem(sys.modules, "daqp", None)
    qp._library.cache_clear()
    qp.solver_address.cache_clear()
    try:
        with pytest.raises(RuntimeError, match="daqp"):
            qp.solver_address()
    finally:
        qp._library.cache_clear()
        qp.solver_address.cache_clear()
