"""Instrumented rollouts of the MuJoCo truck: one run, or many at once (stepped in lockstep on every core).

This is the interface scripts use: :func:`simulate` (a :class:`RunSpec` in, a :class:`RunResult` out) and
:func:`simulate_many`, with every name of the simulation they need. The simulation itself is the package
:mod:`mjsusp.sim`: run specs (:mod:`~mjsusp.sim.spec`), preparation (:mod:`~mjsusp.sim.prepare`), the stepping loops
(:mod:`~mjsusp.sim.engine`), the recorders (:mod:`~mjsusp.sim.recorders`), the energy ledgers
(:mod:`~mjsusp.sim.ledger`), divergence and validity checks (:mod:`~mjsusp.sim.checks`), results and their files
(:mod:`~mjsusp.sim.output`).

Modes
-----
``linear``
    The plant the LQR was designed on: constant speed, linear tire without lift-off, no actuator limits.
``limited``
    The linear plant at constant speed with tire lift-off (the tire force is clipped at 0, and is 0, damper and
    all, with the hub beyond the free tire's reach), the design's force limit (MuJoCo ``forcerange``) and power
    limit (:func:`mjsusp.laws.controller.power_limited_force`).
``nonlinear``
    The complex model of chapter 4 (:mod:`mjsusp.model.driving`): the truck drives under its engine, cruise control,
    tires with slip and lift-off in the road's frame, drag, rolling resistance, bushings and the design's
    limits; its speed is the outcome, not an input. Its ledger (``energy``) is the whole truck's, from the
    engine to the road, the air, the tires and the dampers. ``simulate_many`` steps these runs together,
    whatever their roads, cargos and designs, with the forces compiled over the trucks (:mod:`mjsusp.sim.fleet`).

The ``limited`` and ``nonlinear`` modes stop with SimulationDiverged where the truck leaves the model's validity
envelope (:func:`mjsusp.sim.checks.envelope_violations`: pitch beyond 30°, a tire compressed beyond the wheel's
radius, a hub more than 2 m off the road). docs/design.md (sections 6, 7 and 9) lists every trace column and
summary key with its unit and sign and derives both energy ledgers (:mod:`mjsusp.sim.ledger`).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

from mjsusp import sim
from mjsusp.core.errors import InputError, SimulationDiverged
from mjsusp.design.pitch_stability import pitch_stability
from mjsusp.laws.registry import FAMILIES
from mjsusp.model.road import Road
from mjsusp.sim import *  # noqa: F403 (the simulation's public names, which scripts import from here)
from mjsusp.sim.checks import envelope_violations, raise_first
from mjsusp.sim.engine import _progress, _slack_tires, run_batch, run_driving_batch, run_recorded, run_steps
from mjsusp.sim.ledger import DrivingEnergyRecorder, EnergyRecorder
from mjsusp.sim.output import RunResult, run_summary, summarize
from mjsusp.sim.prepare import PreparedRun, prepare
from mjsusp.sim.recorders import (
    DRIVING_TRACE_COLUMNS,
    TRACE_COLUMNS,
    DrivingSummaryRecorder,
    StatisticsRecorder,
    TraceRecorder,
    trace_column_names,
)
from mjsusp.sim.spec import RunSpec, described
from mjsusp.sim.step_halving import with_halved_steps

# the names scripts imported from here before the simulation became mjsusp.sim, under their old names too
_envelope_violations, _raise_first = envelope_violations, raise_first

__all__ = [
    *sim.__all__,
    "SimulationDiverged",
    "_batch_key",
    "_envelope_violations",
    "_progress",
    "_raise_first",
    "_simulate_batch",
    "_slack_tires",
    "MAX_BATCH_RUNS",
    "MAX_BATCH_STEPS",
    "MAX_DRIVING_BATCH",
    "MAX_RESULTS_BYTES",
    "RESULT_OVERHEAD_BYTES",
    "raise_first",
    "result_bytes",
    "simulate",
    "simulate_driving",
    "simulate_many",
    "simulate_prepared",
    "simulate_prepared_many",
    "even_batches",
    "run_batches",
]


def simulate(spec: RunSpec, progress: bool | None = None) -> RunResult:
    """Run one simulation and return its trace and summary; where its energy ledger misses its bound, run it again
    at half its step, up to ``spec.step_halvings`` times (:mod:`mjsusp.sim.step_halving`).

    Raises
    ------
    InputError
        For a bad spec (named in the message), or anything but a RunSpec.
    SimulationDiverged
        With the time and the quantity that blew up.
    """
    if not isinstance(spec, RunSpec):
        hint = " (a prepared run: simulate_prepared)" if isinstance(spec, PreparedRun) else ""
        raise InputError(f"simulate takes a RunSpec, got {described(spec)}{hint}")
    result = simulate_prepared(prepare(spec), progress)
    return with_halved_steps([spec], [result], lambda finer: simulate_many(finer, progress=progress))[0]


def simulate_prepared(run: PreparedRun, progress: bool | None = None) -> RunResult:
    """Run a prepared run of any mode (:func:`mjsusp.sim.prepare.prepare`) and return its trace and summary, at its
    step whatever its ledger says (:func:`simulate` halves the step where the ledger misses)."""
    if not isinstance(run, PreparedRun):
        raise InputError(f"simulate_prepared takes a PreparedRun (mjsusp.sim.prepare.prepare), got {described(run)}")
    if run.driving:
        return simulate_driving(run, progress)
    trace, statistics, energy = TraceRecorder(trace_column_names(run)), StatisticsRecorder(), EnergyRecorder()
    ends: list[dict | None] = []
    mechanical = run_steps(run, (trace, statistics, energy), progress, ends)
    return RunResult(run.spec, trace.trace(), _with_law_end(summarize(run, statistics, energy, mechanical), ends[0]),
                     trace.columns)  # fmt: skip


def _with_law_end(summary: dict, end: dict | None) -> dict:
    """The summary with what the law says of its state at the run's end in its ``law`` (a driving LQI's
    integrators; a family's own)."""
    summary["law"] |= end or {}
    return summary


#: Complex-model runs stepped together at most. A truck-step costs about the same from 32 trucks up (2.76 us at 32,
#: 2.70 at 128 on 2 threads, 4 s runs: README's Speed), while each run holds two chunk buffers of ~3 MB.
MAX_DRIVING_BATCH = 32
#: Constant-speed runs stepped together at most, and the physics steps (runs × steps) such a batch holds, as the
#: sweep batches them (:mod:`mjsusp.study.sweep`): a constant-speed run keeps ~150 B a step (its road inputs and
#: control offsets) and ~1.7 MB besides (its MjData, recorders and chunk buffers: 200 runs of 1 s held 0.36 GB above
#: the interpreter), so a batch holds at most ~0.75 GB of per-step arrays and ~0.1 GB besides.
MAX_BATCH_RUNS = 64
MAX_BATCH_STEPS = 5_000_000
#: Bytes the results of one :func:`simulate_many` may hold (every trace is returned, so they are all held at its
#: end): 4 GB, a sixth of the 24 GiB machine the run bounds are sized for (mjsusp.core.defaults), so that the
#: results, the batch in flight (≤ ~1 GB) and the caller's own work on the results fit beside each other. It is 920
#: constant-speed runs of the thesis's 180 s at 100 Hz (4.3 MB of trace each), 460 complex-model ones (8.6 MB), or
#: 98 000 constant-speed runs of 1 s; a larger set of runs is a sweep (:func:`mjsusp.study.sweep.run_sweep` keeps
#: a record of each run, not its trace) or several calls.
MAX_RESULTS_BYTES = 4_000_000_000
#: Bytes a result holds beside its trace: its summary, spec and array header (measured: 10-12 kB).
RESULT_OVERHEAD_BYTES = 16_000


def _batch_key(spec: RunSpec) -> tuple:
    """Runs with equal keys can be stepped together: constant-speed runs share a road and a step
    count (their road inputs are precomputed alike); complex-model runs need only a step count and a timestep
    (each truck samples its own road)."""
    if spec.mode == "nonlinear":
        return (spec.mode, spec.nstep, spec.dt)
    road = id(spec.road) if isinstance(spec.road, Road) else spec.road
    return (road, spec.seed, spec.speed, spec.duration, spec.dt, spec.mode, spec.log_rate, spec.vehicle.wheelbase)


def even_batches(items: Sequence, most: int) -> list[list]:
    """``items`` in order, in as few batches of at most ``most`` as can be, their sizes as even as can be (200 of
    at most 27: 8 of 25, not 7 of 27 and one of 11)."""
    if not items:
        return []
    count = -(-len(items) // most)  # ceil
    bounds = [round(i * len(items) / count) for i in range(count + 1)]
    return [list(items[first:last]) for first, last in zip(bounds, bounds[1:])]


def result_bytes(spec: RunSpec) -> int:
    """Bytes at most that ``spec``'s result holds: its trace (rows × columns × 8 B, the columns those of its mode
    and the most any law family adds) and ``RESULT_OVERHEAD_BYTES``. ``spec`` must have passed its check."""
    columns = len(DRIVING_TRACE_COLUMNS if spec.mode == "nonlinear" else TRACE_COLUMNS)
    columns += max((len(family.columns) for family in FAMILIES), default=0)
    rows = spec.nstep // spec.log_every + 1
    return rows * columns * 8 + RESULT_OVERHEAD_BYTES


def _run_specs(specs: Any) -> list[RunSpec]:
    """``specs`` (any iterable of RunSpecs, a generator included) as a list, each checked (InputError naming the
    index of the first that is no RunSpec or is bad)."""
    if isinstance(specs, RunSpec):
        raise InputError("simulate_many takes an iterable of RunSpecs, got one RunSpec (simulate runs one)")
    if isinstance(specs, (str, bytes, dict)) or not isinstance(specs, Iterable):
        raise InputError(f"simulate_many takes an iterable of RunSpecs, got {described(specs)}")
    specs = list(specs)
    for index, spec in enumerate(specs):
        if not isinstance(spec, RunSpec):
            raise InputError(f"simulate_many takes RunSpecs: item {index} is {described(spec)}")
        try:
            spec.check()
        except InputError as error:
            raise InputError(f"run {index} of simulate_many: {error}") from None
    return specs


def _check_nthread(nthread: Any) -> int:
    if isinstance(nthread, bool) or not isinstance(nthread, (int, np.integer)) or nthread < 0:
        raise InputError(f"nthread must be a non-negative integer (0: all CPUs), got {described(nthread)}")
    return int(nthread)


def _check_results_size(specs: list[RunSpec]) -> None:
    """InputError, before any run, where the results of ``specs`` would hold more than ``MAX_RESULTS_BYTES``."""
    needed = sum(result_bytes(spec) for spec in specs)
    if needed > MAX_RESULTS_BYTES:
        raise InputError(
            f"simulate_many of {len(specs):,} runs would return {needed / 1e9:.3g} GB of results (each run's trace, "
            f"rows × columns × 8 B, and {RESULT_OVERHEAD_BYTES / 1e3:g} kB), at most {MAX_RESULTS_BYTES / 1e9:g} GB: "
            "run them in parts, or as a sweep (mjsusp.study.sweep.run_sweep keeps each run's record, not its trace)"
        )


def run_batches(specs: Sequence[RunSpec]) -> list[list[int]]:
    """The indices of ``specs`` in the batches :func:`simulate_many` steps, in the order it steps them: each group
    of runs that can be stepped together (:func:`_batch_key`, in the order of its first run) in even batches of at
    most ``MAX_DRIVING_BATCH`` complex-model runs, or ``MAX_BATCH_RUNS`` constant-speed runs and
    ``MAX_BATCH_STEPS`` physics steps."""
    groups: dict[tuple, list[int]] = {}
    for index, spec in enumerate(specs):
        groups.setdefault(_batch_key(spec), []).append(index)
    work: list[list[int]] = []
    for indices in groups.values():
        first = specs[indices[0]]
        most = MAX_DRIVING_BATCH
        if first.mode != "nonlinear":
            most = max(1, min(MAX_BATCH_RUNS, MAX_BATCH_STEPS // max(first.nstep, 1)))
        work += even_batches(indices, most)
    return work


def simulate_many(specs: Iterable[RunSpec], nthread: int = 0, progress: bool | None = None) -> list[RunResult]:
    """Run many simulations at once, in lockstep on ``nthread`` threads; results in the order of ``specs``.

    Constant-speed runs that share road, speed, duration, timestep and mode are stepped together, each on its own
    model (cargo masses and gains differ per run), the control law compiled over all of them, one call a step
    (:mod:`mjsusp.sim.constant_kernel`), in even batches of at most ``MAX_BATCH_RUNS`` runs and
    ``MAX_BATCH_STEPS`` physics steps. Complex-model runs of one step count and timestep are stepped together
    whatever their roads, cargos, designs, speeds and seeds, in even batches of at most ``MAX_DRIVING_BATCH``, their
    forces compiled over the trucks (:mod:`mjsusp.sim.kernel`). A batch is prepared when it is stepped, so that what
    is held is the results so far and one batch. A run whose energy ledger misses its bound is run again at half
    its step, as :func:`simulate` does (:mod:`mjsusp.sim.step_halving`), those of one halving together. Each result
    is bit-identical to what :func:`simulate` gives for its spec, whatever the batch it shares.

    Parameters
    ----------
    specs : iterable of RunSpec
        A list, a tuple, a generator, …: it is read once.
    nthread : int
        Threads, each stepping its share of a batch's runs (0: all CPUs).

    Raises
    ------
    InputError
        Before any run: an item that is no RunSpec or a bad spec (its index named); results that would hold more
        than ``MAX_RESULTS_BYTES`` (:func:`result_bytes`; the bytes named); a bad ``nthread``.
    """
    nthread = _check_nthread(nthread)
    specs = _run_specs(specs)
    _check_results_size(specs)
    results: list[RunResult | None] = [None] * len(specs)
    for part in run_batches(specs):
        runs = [_prepared(specs, i) for i in part]
        step = _simulate_driving_batch if runs[0].driving else _simulate_batch
        for i, result in zip(part, step(runs, nthread, progress)):
            results[i] = result
        del runs  # the batch's road inputs and models go before the next batch is prepared
    return with_halved_steps(specs, results, lambda finer: simulate_many(finer, nthread, progress))  # type: ignore[arg-type]


def _prepared(specs: list[RunSpec], index: int) -> PreparedRun:
    """``specs[index]`` prepared; an InputError names the run's index."""
    try:
        return prepare(specs[index])
    except InputError as error:
        raise InputError(f"run {index} of simulate_many: {error}") from None


def simulate_prepared_many(
    runs: Sequence[PreparedRun], nthread: int = 0, progress: bool | None = None
) -> list[RunResult]:
    """Step prepared runs (:func:`mjsusp.sim.prepare.prepare`) together, as one group of :func:`simulate_many`
    (complex-model runs in even batches of at most ``MAX_DRIVING_BATCH``), on ``nthread`` threads (0: all CPUs);
    results in their order, each bit-identical to its run alone.

    Raises
    ------
    ValueError
        If the runs cannot be stepped together (constant-speed runs of other roads, speeds, durations, steps or
        modes; complex-model runs of other step counts or steps): the first that differs is named.
    """
    nthread = _check_nthread(nthread)
    if isinstance(runs, PreparedRun) or not isinstance(runs, Iterable):
        raise InputError(f"simulate_prepared_many takes an iterable of PreparedRuns, got {described(runs)}")
    runs = list(runs)
    for index, run in enumerate(runs):
        if not isinstance(run, PreparedRun):
            raise InputError(f"simulate_prepared_many takes PreparedRuns: item {index} is {described(run)}")
    if not runs:
        return []
    key = _batch_key(runs[0].spec)
    for index, run in enumerate(runs):
        if _batch_key(run.spec) != key:
            raise InputError(
                f"run {index} cannot be stepped with run 0 (its road, speed, duration, step or mode differ)"
            )
    if runs[0].driving:
        parts = even_batches(runs, MAX_DRIVING_BATCH)
        return [result for part in parts for result in _simulate_driving_batch(part, nthread, progress)]
    return _simulate_batch(runs, nthread, progress)


def _simulate_batch(runs: list[PreparedRun], nthread: int, progress: bool | None) -> list[RunResult]:
    recorders = [(TraceRecorder(trace_column_names(run)), StatisticsRecorder(), EnergyRecorder()) for run in runs]
    ends: list[dict | None] = []
    mechanical = run_batch(runs, recorders, nthread, progress, ends)
    return [
        RunResult(run.spec, trace.trace(), _with_law_end(summarize(run, statistics, energy, mech), end), trace.columns)
        for run, (trace, statistics, energy), mech, end in zip(runs, recorders, mechanical, ends)
    ]


def _driving_recorders(run: PreparedRun) -> tuple:
    trace, statistics, energy = TraceRecorder(trace_column_names(run)), StatisticsRecorder(), DrivingEnergyRecorder()
    return trace, statistics, energy, DrivingSummaryRecorder()


def _driving_result(run: PreparedRun, recorders: tuple, integrators: dict | None = None) -> RunResult:
    trace, statistics, energy, drive = recorders
    summary = _with_law_end(run_summary(run, statistics, energy.ledger()), integrators)
    summary["driving"] = drive.summary(run)
    law = run.law
    summary["driving"]["pitch_stability"] = pitch_stability(
        run.truck_model.truck, law.gain, law.integral_gain, run.spec.speed
    )
    return RunResult(run.spec, trace.trace(), summary, trace.columns)


def _simulate_driving_batch(runs: list[PreparedRun], nthread: int, progress: bool | None) -> list[RunResult]:
    recorders = [_driving_recorders(run) for run in runs]
    integrators = run_driving_batch(runs, recorders, nthread, progress)
    return [_driving_result(run, parts, ends) for run, parts, ends in zip(runs, recorders, integrators)]


def simulate_driving(run: PreparedRun, progress: bool | None = None) -> RunResult:
    """Run a prepared ``nonlinear`` run (the complex model) and return its trace and summary."""
    recorders = _driving_recorders(run)
    return _driving_result(run, recorders, run_recorded(run, recorders, progress))
