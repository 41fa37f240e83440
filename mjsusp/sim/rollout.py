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

from collections.abc import Sequence

from mjsusp import sim
from mjsusp.core.errors import InputError, SimulationDiverged
from mjsusp.design.pitch_stability import pitch_stability
from mjsusp.model.road import Road
from mjsusp.sim import *  # noqa: F403 (the simulation's public names, which scripts import from here)
from mjsusp.sim.checks import envelope_violations, raise_first
from mjsusp.sim.engine import _progress, _slack_tires, run_batch, run_driving_batch, run_recorded, run_steps
from mjsusp.sim.ledger import DrivingEnergyRecorder, EnergyRecorder
from mjsusp.sim.output import RunResult, run_summary, summarize
from mjsusp.sim.prepare import PreparedRun, prepare
from mjsusp.sim.recorders import DrivingSummaryRecorder, StatisticsRecorder, TraceRecorder, trace_column_names
from mjsusp.sim.spec import RunSpec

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
    "raise_first",
    "simulate",
    "simulate_driving",
    "simulate_many",
    "simulate_prepared",
    "simulate_prepared_many",
    "even_batches",
]


def simulate(spec: RunSpec, progress: bool | None = None) -> RunResult:
    """Run one simulation and return its trace and summary.

    Raises
    ------
    ValueError
        For a bad spec (named in the message).
    SimulationDiverged
        With the time and the quantity that blew up.
    """
    return simulate_prepared(prepare(spec), progress)


def simulate_prepared(run: PreparedRun, progress: bool | None = None) -> RunResult:
    """Run a prepared run of any mode (:func:`mjsusp.sim.prepare.prepare`) and return its trace and summary."""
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


def simulate_many(specs: Sequence[RunSpec], nthread: int = 0, progress: bool | None = None) -> list[RunResult]:
    """Run many simulations at once, in lockstep on ``nthread`` threads; results in the order of ``specs``.

    Constant-speed runs that share road, speed, duration, timestep and mode are stepped together, each on its own
    model (cargo masses and gains differ per run), the control law compiled over all of them, one call a step
    (:mod:`mjsusp.sim.constant_kernel`). Complex-model runs of one step count and timestep are stepped together
    whatever their roads, cargos, designs, speeds and seeds, in even batches of at most ``MAX_DRIVING_BATCH``, their
    forces compiled over the trucks (:mod:`mjsusp.sim.kernel`). Each result is bit-identical to what
    :func:`simulate` gives for its spec.

    Parameters
    ----------
    nthread : int
        Threads, each stepping its share of a batch's runs (0: all CPUs).
    """
    groups: dict[tuple, list[int]] = {}
    for index, spec in enumerate(specs):
        groups.setdefault(_batch_key(spec), []).append(index)
    results: list[RunResult | None] = [None] * len(specs)
    for indices in groups.values():
        if specs[indices[0]].mode == "nonlinear":
            for part in even_batches(indices, MAX_DRIVING_BATCH):
                runs = [prepare(specs[i]) for i in part]
                for i, result in zip(part, _simulate_driving_batch(runs, nthread, progress)):
                    results[i] = result
            continue
        runs = [prepare(specs[i]) for i in indices]
        for i, result in zip(indices, _simulate_batch(runs, nthread, progress)):
            results[i] = result
    return results  # type: ignore[return-value]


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
    runs = list(runs)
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
