"""A finished run and its files: :class:`RunResult` (the trace and the summary), ``trace.csv`` and
``summary.json`` written as one unit, any other result file written atomically, and the summary's contents.

docs/design.md lists every trace column (section 6) and summary key (section 7) with its unit and sign.
"""

from __future__ import annotations

import csv
import dataclasses
import functools
import io
import json
import platform
from collections.abc import Sequence
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from mjsusp import __version__
from mjsusp.core.files import output_file, replace_file, write_temporary
from mjsusp.laws.controller import law_summary
from mjsusp.model.road import Road
from mjsusp.sim.ledger import EnergyRecorder, constant_speed_ledger
from mjsusp.sim.prepare import PreparedRun
from mjsusp.sim.recorders import TRACE_COLUMNS, StatisticsRecorder
from mjsusp.sim.spec import RunSpec


@dataclass
class RunResult:
    """A finished run: the trace (rows at the log rate, the columns of docs/design.md) and its summary."""

    spec: RunSpec
    trace: np.ndarray
    summary: dict[str, Any]
    columns: tuple[str, ...] = TRACE_COLUMNS

    def column(self, name: str) -> np.ndarray:
        return self.trace[:, self.columns.index(name)]

    def write(self, out_dir: str | Path) -> None:
        """Write ``trace.csv`` and ``summary.json`` into ``out_dir``: both or neither.

        Each is written whole to a temporary file beside it first (a full disk fails there, and the old pair
        stays); then the two renames. Should the second rename fail, both are removed rather than leave a new
        trace beside an old summary. An OSError names the file it failed on.
        """
        out_dir = Path(out_dir)
        out_dir.mkdir(parents=True, exist_ok=True)
        targets = [output_file(out_dir / "trace.csv"), output_file(out_dir / "summary.json")]
        summary = json.dumps(self.summary, indent=2) + "\n"
        temporaries: list[Path] = []
        try:
            temporaries.append(write_temporary(targets[0], self._write_trace))
            temporaries.append(write_temporary(targets[1], lambda stream: stream.write(summary)))
            replaced = 0
            try:
                for temporary, target in zip(temporaries, targets):
                    replace_file(temporary, target)
                    replaced += 1
            except BaseException:
                if replaced:  # a new trace must not stay beside an old summary
                    for target in targets:
                        target.unlink(missing_ok=True)
                raise
        finally:
            for temporary in temporaries:
                temporary.unlink(missing_ok=True)

    def _write_trace(self, stream: io.TextIOBase, block: int = 4096) -> None:
        """The trace as CSV, ``block`` rows at a time (the text of a long trace is several times its array)."""
        writer = csv.writer(stream, lineterminator="\n")
        writer.writerow(self.columns)
        for start in range(0, len(self.trace), block):
            writer.writerows([[f"{v:.10g}" for v in row] for row in self.trace[start : start + block]])


def versions() -> dict[str, str]:
    """Versions of the package and of what it runs on (python-control's and scipy's from their installed metadata:
    importing python-control for its version took ~1 s of a short run)."""
    return dict(_versions())


@functools.lru_cache(maxsize=1)
def _versions() -> dict[str, str]:
    return {
        "mjsusp": __version__,
        "mujoco": mujoco.__version__,
        "numpy": np.__version__,
        "scipy": metadata.version("scipy"),
        "control": metadata.version("control"),
        "python": platform.python_version(),
    }


def summarize(
    run: PreparedRun,
    statistics: StatisticsRecorder,
    energy: EnergyRecorder,
    mechanical: Sequence[float],
) -> dict[str, Any]:
    """The run's summary: parameters, statistics, energy ledger with its balance residual, versions (``mechanical``:
    :class:`mjsusp.sim.engine.Mechanical`)."""
    return run_summary(run, statistics, constant_speed_ledger(energy, mechanical))


def run_summary(run: PreparedRun, statistics: StatisticsRecorder, ledger: dict[str, Any]) -> dict[str, Any]:
    """Parameters, statistics, the energy ``ledger`` and versions of a finished run."""
    spec, design = run.spec, run.design
    road = spec.road.name if isinstance(spec.road, Road) else str(spec.road)
    return {
        "controller": design.name,
        "approach": design.approach,
        "weights": design.weights.name if design.weights else None,
        "design_cargo": design.design_cargo if design.feedback and not design.scheduled else None,
        "variant": design.variant,
        "cargo": spec.cargo,
        "road": road,
        "road_description": run.truck_model.road.description,
        "speed": spec.speed,
        "duration": spec.duration,
        "mode": spec.mode,
        "seed": 0 if spec.seed is None else spec.seed,
        "dt": spec.dt,
        # the step asked for, and how often and from which steps it was halved where the ledger missed its bound
        # (sim.step_halving; a run that needed none: its own step, 0 and none)
        "step": {"requested": spec.dt, "halvings": 0, "missed": []},
        "log_rate": spec.log_rate,
        "vehicle": dataclasses.asdict(spec.vehicle),
        "limits": {
            "force": design.force_limit if run.limited else None,
            "power": list(design.power_limits) if run.limited and design.power_limits else None,
        },
        "gain": run.law.gain.tolist(),
        "law": law_summary(design, run.law),
        **statistics.summary(spec.dt),
        # ISO 2631-1 Wk-weighted RMS vertical acceleration of the cab over the front axle (zddot_sf), m/s², from
        # every physics step (sim.recorders.StatisticsRecorder.comfort; docs/design.md, section 7)
        "comfort": statistics.comfort(),
        # the design's own quadratic cost per second, over every physics step (StatisticsRecorder.cost)
        "cost": statistics.cost(),
        "energy": ledger,
        "versions": versions(),
    }
