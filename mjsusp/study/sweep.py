"""Sweeps: any grid of runs, on this machine's cores or on a dask.distributed cluster, resumable.

Every finished run is stored as ``DIR/runs/<key>.json`` (written atomically), its key a hash of its full
configuration (controller design and its weights, cargo, road and seed, speed, duration, mode, timestep, log
rate, engine commands, vehicle, package version). A sweep that is started again computes only the runs it does
not find there, and ``DIR/results.csv`` (one row a run, in the grid's order) is written anew from the stored
runs. A run file that cannot be read back (cut short by a crash or a full disk) is named in a warning, set aside
as ``<key>.json.bad`` and run again. Every run's values are checked before the first one runs.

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
import sys
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

from mjsusp import __version__
from mjsusp.core.defaults import MAX_SWEEP_RUNS
from mjsusp.core.errors import InputError
from mjsusp.core.files import read_input_bytes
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

BATCH_SIZE = 64  # runs stepped together at most: more share each step's Python and thread start-up cost, fewer
# are lost when a sweep is stopped (a batch is stored when it ends)
BATCH_STEPS = 5_000_000  # physics steps a batch holds, runs × steps: a constant-speed run keeps ~150 B a step
# (its road inputs and control offsets), so a batch holds no more than one run of rollout.MAX_STEPS (~0.75 GB);
# the thesis's 180 s runs at 1 ms go 25 to a batch
IDENTITY_COLUMNS = ("controller", "cargo", "road", "speed", "seed", "duration", "mode", "dt")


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
#: The same for the design's fields (a semi-active design's rule).
DESIGN_KEYED_WHEN_SET = ("skyhook", "parameters")


def configuration(spec: RunSpec) -> dict[str, Any]:
    """The run's full configuration as plain data (what its key hashes): every field of the RunSpec, so that a
    field added later is keyed too, with the design, the vehicle and the road as what they hold (a road file's
    or a Road's heights by their hash), and the package's version."""
    config: dict[str, Any] = {}
    for item in dataclasses.fields(spec):
        value = getattr(spec, item.name)
        if item.name in KEYED_WHEN_SET and value is None:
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
        index = performance_index(result, design.approach, design.weights, truck)
        row["performance_index"] = float((index["total"] if isinstance(index, dict) else index)[-1])
    return {"key": run_key(spec), "configuration": configuration(spec), "summary": result.summary, "row": row}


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
        self.runs.mkdir(parents=True, exist_ok=True)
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

    Parameters
    ----------
    scheduler : str, optional
        Address of a dask.distributed scheduler (e.g. ``tcp://127.0.0.1:8786``): the batches run on its workers.
        None runs them here, one batch at a time on all cores.
    on_run : callable, optional
        Called with each record as it is stored (after the run's batch finishes).
    """
    check_specs(specs)  # every bad value named before anything runs
    store = Store(out)
    keys = [run_key(spec) for spec in specs]
    stored: dict[str, dict[str, Any]] = {}
    for key in dict.fromkeys(keys):
        entry = store.load(key)  # an unreadable run file is set aside here, and its run done again
        if entry is not None:
            stored[key] = entry
    todo = list({key: spec for spec, key in zip(specs, keys) if key not in stored}.values())  # a run named twice
    work = batches(todo)
    from mjsusp.core.progress import bar as progress_bar

    bar = progress_bar(len(specs), "sweep", unit="run", initial=len(specs) - len(todo), enabled=progress)

    def keep(entries: list[dict[str, Any]]) -> None:
        for entry in entries:
            stored[entry["key"]] = store.put(entry)
            if on_run is not None:
                on_run(entry)
        bar.update(len(entries))

    try:
        if scheduler is None:
            _run_here(work, keep)
        else:
            _run_on_cluster(work, scheduler, keep)
    finally:
        bar.close()
    rows = [stored[key]["row"] for key in keys]
    write_results(rows, Path(out) / "results.csv")
    return rows


def _run_on_cluster(work: list[list[RunSpec]], scheduler: str, keep: Callable[[list[dict[str, Any]]], None]) -> None:
    try:
        from distributed import Client, as_completed
    except ImportError:  # pragma: no cover - dask is a dependency
        raise InputError("--scheduler needs dask.distributed: pip install 'dask[distributed]'") from None
    try:
        client = Client(scheduler, timeout=20)
    except (OSError, TimeoutError) as error:
        raise InputError(f"cannot reach the dask scheduler at {scheduler}: {error}") from None
    with client:
        futures = client.map(run_batch, work, pure=False)
        for future in as_completed(futures):
            keep(future.result())


def write_results(rows: list[dict[str, Any]], path: Path) -> None:
    """``results.csv``: one row a run (the union of the rows' columns), written atomically."""
    columns: list[str] = []
    for row in rows:
        columns += [name for name in row if name not in columns]
    text = io.StringIO()
    writer = csv.DictWriter(text, fieldnames=columns, lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    write_atomically(path, text.getvalue())
