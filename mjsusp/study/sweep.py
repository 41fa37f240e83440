"""Sweeps: any grid of runs, on this machine's cores or on a dask.distributed cluster, resumable.

Every finished run is stored as ``DIR/runs/<key>.json`` (written atomically), its key a hash of its full
configuration (controller design and its weights, cargo, road and seed, speed, duration, mode, timestep, log
rate, engine commands, vehicle, package version). A sweep that is started again computes only the runs it does
not find there, and ``DIR/results.csv`` (one row a run, in the grid's order) is written anew from the stored
runs; a sweep that finds runs stored says so (``resumed: N of M runs already done``, a progress line). A run file
that cannot be read back (cut short by a crash or a full disk) is named in a warning, set aside as
``<key>.json.bad`` and run again. Every run's values, every file the sweep will write (``results.csv``, the run
files) and the scheduler (reached and asked who it is, within ``CONNECT_TIMEOUT``) are checked before the first run.

``results.csv`` ends with ``comfort`` (the summary's, Wk RMS at the cab, m/s²) and ``pitch_stability`` (whether the
design holds the truck up in pitch with its CG above the hubs: ``driving.pitch_stability.stable`` of a complex-model
run; empty at constant speed, whose truck has its hubs at the pitch axis's height, so that no weight overturns it);
a design that cannot is named in one warning on stderr, with the cargos of its runs that could not.

Runs are stepped in batches, in lockstep on every core (:func:`mjsusp.sim.rollout.simulate_many`); a run's result does
not depend on the batch it shares, so the local path and the dask path (which sends the same batches to the
workers) give identical results.
"""

from __future__ import annotations

import csv
import dataclasses
import hashlib
import io
import itertools
import json
import math
import os
import struct
import sys
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

from mjsusp import __version__
from mjsusp.core.defaults import MAX_SWEEP_RUNS, STEP_HALVINGS
from mjsusp.core.errors import InputError
from mjsusp.core.files import output_file, read_input_bytes
from mjsusp.model.road import Road
from mjsusp.model.road_file import MAX_ROAD_FILE_BYTES
from mjsusp.sim.rollout import (
    PreparedRun,
    RunResult,
    RunSpec,
    _batch_key,
    even_batches,
    prepare,
    simulate_many,
    simulate_prepared_many,
    write_atomically,
)
from mjsusp.sim.step_halving import with_halved_steps

BATCH_SIZE = 64  # runs stepped together at most: more share each step's Python and thread start-up cost, fewer
# are lost when a sweep is stopped (a batch is stored when it ends)
BATCH_STEPS = 5_000_000  # physics steps a batch holds, runs × steps: a constant-speed run keeps ~150 B a step
# (its road inputs and control offsets), so a batch holds no more than one run of rollout.MAX_STEPS (~0.75 GB);
# the thesis's 180 s runs at 1 ms go 25 to a batch
IDENTITY_COLUMNS = ("controller", "cargo", "road", "speed", "seed", "duration", "mode", "dt")
#: The last columns of ``results.csv``, after every other (added later: the columns before them keep their order).
TRAILING_COLUMNS = ("comfort", "pitch_stability", "cost", "step_halvings")
CONNECT_TIMEOUT = 5.0  # s: to reach a dask scheduler and hear it answer as one (connection, handshake, identity)


def grid(
    controllers: Iterable[str],
    cargos: Iterable[float],
    roads: Iterable[str] = ("rough",),
    speeds: Iterable[float] = (20.0,),
    seeds: Iterable[int | None] = (None,),
    **fixed: Any,
) -> list[RunSpec]:
    """Every combination of the axes, as RunSpecs (``fixed``: the other RunSpec fields, e.g. duration).

    InputError, before any is made, for a grid of more than ``defaults.MAX_SWEEP_RUNS`` runs."""
    axes = [list(axis) for axis in (controllers, cargos, roads, speeds, seeds)]
    _check_size(math.prod(len(axis) for axis in axes), " × ".join(str(len(axis)) for axis in axes))
    return [
        RunSpec(controller=c, cargo=float(m), road=r, speed=float(v), seed=s, **fixed)
        for c, m, r, v, s in itertools.product(*axes)
    ]


def _check_size(runs: int, shape: str = "") -> None:
    if runs > MAX_SWEEP_RUNS:
        raise InputError(
            f"a sweep of {runs:,} runs{f' ({shape})' if shape else ''} is more than one sweep may hold "
            f"({MAX_SWEEP_RUNS:,}): split it into sweeps of their own folders"
        )


#: RunSpec fields that enter a key only when set (None changes nothing), so that runs stored before they
#: existed keep their keys.
KEYED_WHEN_SET = ("engine_torque", "engine_off_at")
#: RunSpec fields that enter a key only when they differ from their default, for the same reason.
KEYED_UNLESS_DEFAULT = {"step_halvings": STEP_HALVINGS}
#: The same for the design's fields (a semi-active design's rule).
DESIGN_KEYED_WHEN_SET = ("skyhook", "parameters", "preview")


def configuration(spec: RunSpec) -> dict[str, Any]:
    """The run's full configuration as plain data (what its key hashes): every field of the RunSpec, so that a
    field added later is keyed too, with the design, the vehicle and the road as what they hold (a road file's
    or a Road's heights by their hash), and the package's version."""
    config: dict[str, Any] = {}
    for item in dataclasses.fields(spec):
        value = getattr(spec, item.name)
        if item.name in KEYED_WHEN_SET and value is None:
            continue
        if item.name in KEYED_UNLESS_DEFAULT and value == KEYED_UNLESS_DEFAULT[item.name]:
            continue
        if item.name == "controller":
            value = dataclasses.asdict(spec.design())
            for name in DESIGN_KEYED_WHEN_SET:
                if value.get(name) is None:
                    value.pop(name, None)
        elif item.name == "road":
            value = _road_identity(value)
        elif item.name == "seed":
            value = 0 if value is None else value
        elif item.name == "vehicle":
            value = dataclasses.asdict(value)
        config[item.name] = value
    config["mjsusp"] = __version__
    return config


def _road_identity(road: str | Road) -> Any:
    """A road as its key sees it: a generated road's name, a file's path and contents, a Road's every sample."""
    if isinstance(road, Road):
        heights = hashlib.sha256(np.ascontiguousarray(road.z, dtype=float).tobytes()).hexdigest()
        return {
            "road object": road.name,
            "x0": road.x0,
            "spacing": road.spacing,
            "seed": road.seed,
            "description": road.description,
            "samples": int(road.z.size),
            "sha256": heights,
        }
    if road.lower().endswith(".csv"):
        try:
            contents = read_input_bytes(road, "road file", MAX_ROAD_FILE_BYTES)
        except OSError as error:
            raise InputError(f"road file {road} cannot be read ({error.strerror or error})") from None
        return {"file": road, "sha256": hashlib.sha256(contents).hexdigest()}
    return road


def run_key(spec: RunSpec) -> str:
    """A short hash of the run's configuration."""
    text = json.dumps(configuration(spec), sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:20]


def record(result: RunResult) -> dict[str, Any]:
    """What a sweep keeps of a run: its configuration, summary and the figures of ``results.csv``."""
    from mjsusp.analysis.metrics import performance_index, run_metrics

    spec = result.spec
    truck = spec.vehicle.loaded(spec.cargo)
    row = flat_row(result.summary) | run_metrics(result, truck)
    design = spec.design()
    if design.weights is not None:  # the design's own cost, J at the run's end (eqs 5-14/6-28)
        index = performance_index(result, design.gain_approach, design.weights, truck)
        row["performance_index"] = float((index["total"] if isinstance(index, dict) else index)[-1])
    row |= trailing_columns(result.summary)
    return {"key": run_key(spec), "configuration": configuration(spec), "summary": result.summary, "row": row}


def trailing_columns(summary: dict[str, Any]) -> dict[str, Any]:
    """The last columns of a run's row (``TRAILING_COLUMNS``): ``comfort``, the summary's (ISO 2631-1 Wk RMS at the
    cab, m/s²), and ``pitch_stability``, whether the design holds the truck up in pitch with its CG above the hubs:
    ``driving.pitch_stability.stable`` of a complex-model run, None (an empty cell) at constant speed, where the
    hubs are at the pitch axis's height (no overturning weight: docs/design.md section 10.4); ``cost``, the
    summary's (the design's own quadratic cost per second; empty for a design without weights); and
    ``step_halvings``, how often the run's step was halved because its ledger missed its bound at the step asked
    for (:mod:`mjsusp.sim.step_halving`; the ``dt`` column is the step it ran at)."""
    stability = (summary.get("driving") or {}).get("pitch_stability")
    return {
        "comfort": summary.get("comfort"),
        "pitch_stability": None if stability is None else bool(stability["stable"]),
        "cost": summary.get("cost"),
        "step_halvings": (summary.get("step") or {}).get("halvings", 0),
    }


def results_row(entry: dict[str, Any]) -> dict[str, Any]:
    """A stored run's row of ``results.csv`` (a run stored before the trailing columns were kept gets them from its
    summary)."""
    return entry["row"] | trailing_columns(entry["summary"])


def flat_row(summary: dict[str, Any]) -> dict[str, Any]:
    """The run's identity and its summary's figures, flattened to one row; then the efficiencies of the
    actuators' supply the run's ``energy_actuator_drawn`` and ``_regenerated`` were counted with
    (``actuator_motoring_efficiency``, ``actuator_regenerating_efficiency``: the vehicle's ``[actuator]``)."""
    row: dict[str, Any] = {name: summary[name] for name in IDENTITY_COLUMNS}
    for group in ("rms", "peak"):
        row.update({f"{group}_{k}": v for k, v in summary[group].items()})
    row.update({f"energy_{k}": v for k, v in summary["energy"].items()})
    for group in ("tire_force_min", "liftoff_time"):
        row.update({f"{group}_{k}": v for k, v in summary[group].items()})
    actuator = summary.get("vehicle", {}).get("actuator", {})
    row.update({f"actuator_{k}": v for k, v in actuator.items()})
    return row


def run_batch(specs: Sequence[RunSpec]) -> list[dict[str, Any]]:
    """Simulate one batch (:func:`mjsusp.sim.rollout.simulate_many`) and return its records; what a dask worker runs."""
    return records(simulate_many(specs, progress=False))


def prepare_batch(specs: Sequence[RunSpec]) -> list[PreparedRun]:
    """Each run of a batch prepared (:func:`mjsusp.sim.rollout.prepare`): its model, law and road inputs."""
    return [prepare(spec) for spec in specs]


def records(results: Sequence[RunResult]) -> list[dict[str, Any]]:
    """What the sweep keeps of each run (:func:`record`)."""
    return [record(result) for result in results]


def _run_here(work: list[list[RunSpec]], keep: Callable[[list[dict[str, Any]]], None]) -> None:
    """The batches one after another on this machine's cores; while a batch steps (its threads without the GIL),
    a helper thread prepares the next and makes the records of the one before, so that their Python runs beside
    the steps rather than between them. ``keep`` gets each batch's records in order."""
    if not work:
        return
    with ThreadPoolExecutor(1) as helper:
        prepared = helper.submit(prepare_batch, work[0])
        recorded = None
        for index in range(len(work)):
            runs = prepared.result()
            if index + 1 < len(work):
                prepared = helper.submit(prepare_batch, work[index + 1])
            results = simulate_prepared_many(runs, progress=False)
            results = with_halved_steps(work[index], results, lambda finer: simulate_many(finer, progress=False))
            if recorded is not None:
                keep(recorded.result())
            recorded = helper.submit(records, results)
        keep(recorded.result())


def batches(specs: Sequence[RunSpec], size: int = BATCH_SIZE) -> list[list[RunSpec]]:
    """The specs in batches of runs that can be stepped together (same road, duration, timestep, mode), at most
    ``size`` runs and ``BATCH_STEPS`` physics steps (runs × steps) a batch; a group's batches as even as can be
    (:func:`mjsusp.sim.rollout.even_batches`)."""
    groups: dict[tuple, list[RunSpec]] = {}
    for spec in specs:
        groups.setdefault(_batch_key(spec), []).append(spec)
    work = []
    for group in groups.values():
        work += even_batches(group, max(1, min(size, BATCH_STEPS // max(group[0].nstep, 1))))
    return work


def check_specs(specs: Sequence[RunSpec]) -> None:
    """Raise InputError naming the first bad value of any run, before any run is simulated: the sweep's size, each
    spec's values and sizes, design and its LQR gains, cargo, and road (a road file is read and its length
    checked)."""
    _check_size(len(specs))
    roads: set[tuple[str, float]] = set()
    for spec in specs:
        spec.check()
        design = spec.design()
        design.check_mode(spec.mode)  # integral action only in the complex model
        spec.vehicle.loaded(spec.cargo)
        design.gains(spec.vehicle)  # the LQR design a run would solve (cached)
        if isinstance(spec.road, str) and spec.road.lower().endswith(".csv"):
            road = (spec.road, spec.speed * spec.duration)
            if road not in roads:
                spec.make_road()  # reads the file and checks that it is long enough
                roads.add(road)


class Store:
    """The runs a sweep has finished, one JSON file each under ``folder/runs``.

    A run file that cannot be read back whole (cut short, not JSON, not a run's record, another run's) is named
    in a warning on stderr, set aside as ``<key>.json.bad`` and counts as not stored: the sweep runs it again.
    """

    def __init__(self, folder: str | Path, warn: Callable[[str], None] | None = None) -> None:
        self.folder = Path(folder)
        self.runs = self.folder / "runs"
        try:
            self.runs.mkdir(parents=True, exist_ok=True)
        except FileExistsError:
            raise InputError(f"the sweep's runs folder {self.runs} is not a folder (a file stands there)") from None
        except OSError as error:  # e.g. a file where one of the folders above it should be
            raise InputError(f"the sweep's runs folder {self.runs} cannot be made ({error.strerror})") from None
        self._warn = warn or _warn

    def path(self, key: str) -> Path:
        return self.runs / f"{key}.json"

    def has(self, key: str) -> bool:
        return self.load(key) is not None

    def put(self, entry: dict[str, Any]) -> dict[str, Any]:
        """Store ``entry``; return it as it reads back (plain JSON types)."""
        text = json.dumps(entry, default=float)
        write_atomically(self.path(entry["key"]), text + "\n")
        return json.loads(text)

    def get(self, key: str) -> dict[str, Any]:
        entry = self.load(key)
        if entry is None:
            raise KeyError(f"run {key} is not stored in {self.runs}")
        return entry

    def load(self, key: str) -> dict[str, Any] | None:
        """The stored record of run ``key``, or None (none, or one that was unreadable and is set aside)."""
        path = self.path(key)
        try:
            entry = json.loads(path.read_text(encoding="utf-8"))
        except FileNotFoundError:
            return None
        except OSError as error:
            problem = error.strerror or str(error)
        except (UnicodeDecodeError, json.JSONDecodeError) as error:  # e.g. cut short by a crash or a full disk
            problem = str(error).splitlines()[0]
        else:
            problem = _record_problem(entry, key)
            if problem is None:
                return entry
        aside = path.with_name(f"{path.name}.bad")
        try:
            os.replace(path, aside)
        except OSError as error:
            raise InputError(
                f"run file {path} is unreadable ({problem}) and cannot be set aside ({error.strerror})"
            ) from None
        self._warn(f"mjsusp: warning: run file {path} is unreadable ({problem}); set aside as {aside.name}, run again")
        return None


def _record_problem(entry: Any, key: str) -> str | None:
    """What keeps ``entry`` from being the stored record of run ``key``, or None."""
    if not isinstance(entry, dict):
        return f"a {type(entry).__name__}, not a run's record"
    for name in ("configuration", "summary", "row"):
        if not isinstance(entry.get(name), dict):
            return f"no {name}"
    if entry.get("key") != key:
        return f"the record of run {entry.get('key')!r}"
    missing = [name for name in IDENTITY_COLUMNS if name not in entry["row"]]
    if missing:
        return f"its row has no {missing[0]}"
    return None


def _warn(message: str) -> None:
    print(message, file=sys.stderr)


def run_sweep(
    specs: Sequence[RunSpec],
    out: str | Path,
    scheduler: str | None = None,
    progress: bool | None = None,
    on_run: Callable[[dict[str, Any]], None] | None = None,
) -> list[dict[str, Any]]:
    """Run the grid (only the runs not stored yet) and write ``results.csv``; return the rows in grid order.

    Before any run: every run's values (:func:`check_specs`), every file the sweep will write
    (:func:`mjsusp.core.files.output_file`: ``results.csv`` and each run's file, never a folder, a device or a
    dangling link) and the scheduler (:func:`connect`) are checked, each an InputError naming what is wrong. A
    sweep that finds runs stored logs ``resumed: N of M runs already done`` (with the progress lines: not when
    ``progress`` is False or progress is quiet). Each design that cannot hold the truck up in pitch in some run
    (``pitch_stability`` False) is named in one warning on stderr; the runs whose step was halved
    (:mod:`mjsusp.sim.step_halving`) are counted in one progress line, and those whose ledger still does not hold in
    one warning.

    Parameters
    ----------
    scheduler : str, optional
        Address of a dask.distributed scheduler (e.g. ``tcp://127.0.0.1:8786``): the batches run on its workers.
        None runs them here, one batch at a time on all cores.
    on_run : callable, optional
        Called with each record as it is stored (after the run's batch finishes).
    """
    check_specs(specs)  # every bad value named before anything runs
    results = output_file(Path(out) / "results.csv", "results file")
    client = connect(scheduler) if scheduler is not None else None
    try:
        store = Store(out)
        keys = [run_key(spec) for spec in specs]
        stored: dict[str, dict[str, Any]] = {}
        for key in dict.fromkeys(keys):
            entry = store.load(key)  # an unreadable run file is set aside here, and its run done again
            if entry is not None:
                stored[key] = entry
        missing = {key: spec for spec, key in zip(specs, keys) if key not in stored}  # a run named twice runs once
        for key in missing:
            output_file(store.path(key), "run file")  # e.g. a dangling link: refused before any run
        todo = list(missing.values())
        runs = len(set(keys))
        from mjsusp.core import progress as progress_lines

        if stored and progress is not False:
            progress_lines.log(f"resumed: {len(stored)} of {runs} runs already done")
        work = batches(todo)
        bar = progress_lines.bar(runs, "sweep", unit="run", initial=len(stored), enabled=progress)

        def keep(entries: list[dict[str, Any]]) -> None:
            for entry in entries:
                stored[entry["key"]] = store.put(entry)
                if on_run is not None:
                    on_run(entry)
            bar.update(len(entries))

        try:
            if client is None:
                _run_here(work, keep)
            else:
                _run_on_cluster(work, client, keep)
        finally:
            bar.close()
    finally:
        if client is not None:
            client.close()
    rows = [results_row(stored[key]) for key in keys]
    write_results(rows, results, last=TRAILING_COLUMNS)
    _warn_pitch_unstable(rows)
    _note_halved_steps(rows, progress)
    return rows


def _note_halved_steps(
    rows: Sequence[dict[str, Any]], progress: bool | None, warn: Callable[[str], None] | None = None
) -> None:
    """A progress line for the runs whose step was halved (their ledger missed its bound at the step asked for;
    none when ``progress`` is False or progress is quiet), and one warning for those whose ledger still does not
    hold."""
    from mjsusp.core import progress as progress_lines

    halved = sum(1 for row in rows if row.get("step_halvings"))
    if halved and progress is not False:
        progress_lines.log(
            f"{halved} of {len(rows)} runs ran at a smaller step than --dt, their energy ledger missing its bound at "
            "it (step_halvings and dt in results.csv)"
        )
    broken = sum(1 for row in rows if row.get("energy_ledger_holds") is False)
    if broken:
        (warn or _warn)(
            f"mjsusp: warning: the energy ledger of {broken} of {len(rows)} runs does not hold (energy_ledger_holds "
            "False in results.csv; each run's summary names why)"
        )


def _warn_pitch_unstable(rows: Sequence[dict[str, Any]], warn: Callable[[str], None] | None = None) -> None:
    """One warning a design whose runs include one that cannot hold the truck up in pitch, with those cargos."""
    unstable: dict[str, list[float]] = {}
    for row in rows:
        if row.get("pitch_stability") is False:
            cargos = unstable.setdefault(str(row["controller"]), [])
            if row["cargo"] not in cargos:
                cargos.append(row["cargo"])
    for controller, cargos in unstable.items():
        shown = ", ".join(f"{float(cargo):g}" for cargo in sorted(cargos)[:8]) + (", …" if len(cargos) > 8 else "")
        (warn or _warn)(
            f"mjsusp: warning: {controller} cannot hold the truck up in pitch with its CG above the hubs at cargo "
            f"{shown} kg (pitch_stability False in results.csv): there the bushings and force limits catch it"
        )


#: What reaching a dask scheduler raises when nothing answers or something else does: OSError (refused, reset,
#: timed out, distributed's CommClosedError), TimeoutError (no answer in time), ValueError (an address it cannot
#: read, a scheme it does not know; frames it cannot unpack), TypeError (TLS without a certificate, ucx missing;
#: an answer of the wrong kind), KeyError (a handshake without dask's keys), MemoryError (a frame length read from
#: garbage, e.g. 3.07 EiB), struct.error (fewer bytes than a frame header), EOFError (a frame cut short).
SCHEDULER_ERRORS = (OSError, TimeoutError, ValueError, TypeError, KeyError, MemoryError, struct.error, EOFError)


def connect(scheduler: str, timeout: float | None = None) -> Any:
    """A ``distributed.Client`` of the dask scheduler at ``scheduler``, asked who it is first.

    Within ``timeout`` s (default ``CONNECT_TIMEOUT``) the scheduler must take the connection, answer dask's
    handshake and say it is a scheduler (its ``identity``); the question is asked on an event loop of its own in a
    helper thread, so that it is bounded whatever answers (a server that accepts and stays silent included) and
    whatever loop the caller runs. InputError naming the address, in one line, for an address that is not one, for
    nothing answering in time, for something that is not a dask scheduler (a worker, another server), and for a
    client that then cannot be made.
    """
    timeout = CONNECT_TIMEOUT if timeout is None else float(timeout)
    try:
        from distributed import Client
    except ImportError:  # pragma: no cover - dask is a dependency
        raise InputError("--scheduler needs dask.distributed: pip install 'dask[distributed]'") from None
    scheme = _scheduler_scheme(scheduler)
    if scheme != "inproc":  # an in-process scheduler (LocalCluster(processes=False)) answers on the caller's loop
        identity = _ask_identity(scheduler, timeout)
        if not isinstance(identity, dict):
            raise InputError(
                f"{scheduler} did not answer as a dask scheduler (its identity is a {type(identity).__name__})"
            )
        if identity.get("type") in ("Worker", "Nanny"):
            raise InputError(
                f"{scheduler} is a dask {str(identity['type']).lower()}, not the scheduler: give its address"
            )
    try:
        return Client(scheduler, timeout=timeout)
    except SCHEDULER_ERRORS as error:
        raise InputError(_scheduler_problem(scheduler, error, timeout)) from None


def _scheduler_scheme(scheduler: str) -> str:
    """The scheme of a dask address; InputError for what is not one (no port, an unknown scheme, a port beyond
    65535)."""
    from distributed.comm.addressing import get_address_host_port, parse_address
    from distributed.comm.registry import get_backend

    example = "expected e.g. tcp://HOST:8786"
    if not isinstance(scheduler, str) or not scheduler.strip():
        raise InputError(f"the dask scheduler's address is empty ({scheduler!r}): {example}")
    try:
        scheme, _ = parse_address(scheduler)
        get_backend(scheme)
        if scheme != "inproc":
            _, port = get_address_host_port(scheduler)
            if not 0 < int(port) < 65536:
                raise ValueError(f"port {port} is not one of 1 to 65535")
    except (ValueError, TypeError) as error:
        raise InputError(f"{scheduler!r} is not a dask scheduler's address ({_first_line(error)}): {example}") from None
    return scheme


def _ask_identity(scheduler: str, timeout: float) -> Any:
    """What the server at ``scheduler`` answers to dask's handshake and ``identity``, within ``timeout`` s."""
    import asyncio

    from distributed.comm import connect as open_comm
    from distributed.security import Security

    async def ask() -> Any:
        comm = await open_comm(scheduler, timeout=timeout, **Security().get_connection_args("client"))
        try:
            await comm.write({"op": "identity", "reply": True})
            return await comm.read()
        finally:
            comm.abort()

    def bounded() -> Any:
        return asyncio.run(asyncio.wait_for(ask(), timeout))

    with ThreadPoolExecutor(1) as helper:
        try:
            return helper.submit(bounded).result()
        except SCHEDULER_ERRORS as error:
            raise InputError(_scheduler_problem(scheduler, error, timeout)) from None


def _scheduler_problem(scheduler: str, error: BaseException, timeout: float) -> str:
    """One line: why ``scheduler`` cannot be used."""
    from distributed.comm.core import CommClosedError

    text = _first_line(error)
    if isinstance(error, TimeoutError) or text.startswith("Timed out trying to connect"):
        return f"no dask scheduler answered at {scheduler} within {timeout:g} s"
    if isinstance(error, (MemoryError, struct.error, EOFError, ValueError)):  # frames unpacked from garbage
        return f"{scheduler} answered, but not as a dask scheduler (what it sent is not dask's protocol)"
    if isinstance(error, CommClosedError):
        return f"{scheduler} closed the connection without answering as a dask scheduler"
    return f"{scheduler} did not answer as a dask scheduler ({type(error).__name__}: {text})"


def _first_line(error: BaseException, limit: int = 160) -> str:
    lines = str(error).strip().splitlines()
    text = lines[0] if lines else type(error).__name__
    return text if len(text) <= limit else text[: limit - 1] + "…"


def _run_on_cluster(work: list[list[RunSpec]], client: Any, keep: Callable[[list[dict[str, Any]]], None]) -> None:
    """The batches on the workers of ``client`` (:func:`connect`), each batch's records kept as it finishes."""
    from distributed import as_completed

    futures = client.map(run_batch, work, pure=False)
    for future in as_completed(futures):
        keep(future.result())


def write_results(rows: list[dict[str, Any]], path: Path, last: Sequence[str] = ()) -> None:
    """``results.csv``: one row a run (the union of the rows' columns, in the order they first come; the columns
    ``last`` names after every other), written atomically."""
    columns: list[str] = []
    for row in rows:
        columns += [name for name in row if name not in columns]
    columns = [name for name in columns if name not in last] + [name for name in last if name in columns]
    text = io.StringIO()
    writer = csv.DictWriter(text, fieldnames=columns, lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    write_atomically(path, text.getvalue())
