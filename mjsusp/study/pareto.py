"""Comfort against energy: a search of the LQR weights and its Pareto front (``mjsusp experiment pareto``).

What is measured
----------------
* **Comfort** is the summary's ``comfort``: the ISO 2631-1 Wk-weighted RMS vertical acceleration of the cab over
  the front axle (``zddot_sf``), m/s², over every physics step (:meth:`mjsusp.sim.recorders.StatisticsRecorder.
  comfort`). The driver of a heavy truck sits over the front axle, and there the body's pitch adds to its heave;
  the CG, between the axles, has no seat and feels the least of the pitch.
* **Energy** is ``energy.actuator_drawn``: what both actuators drew from their supply, J, with the vehicle's
  ``[actuator]`` efficiencies (less what it got back).
* **Constraints.** A design is *feasible* when its LQR problem has a stabilising solution at the run's cargo, its
  closed loop holds the truck up in pitch in the complex model (:func:`mjsusp.design.pitch_stability.pitch_stability`:
  a design
  that does not leans on the bushings), its run does not diverge, its dynamic tire load coefficient (DTLC,
  :func:`mjsusp.analysis.metrics.dynamic_tire_load_coefficient`, from the trace) is no worse than the passive truck's at
  either axle, on the same road at the same cargo, and its suspension working space (the largest \\|deflection\\|
  over every physics step, the summary's ``peak.susp_defl_*``) stays inside the bushings' travel
  (``vehicle.bushings.travel_front``/``_rear``) at both axles. The CSV's ``dtlc`` and ``sws`` are the worse axle's.
* **The front.** ``on_front`` is true exactly for the feasible designs that no other feasible design of the same
  cargo and road dominates: none has comfort ≤ and energy ≤ with one of them <. Passive (energy 0), the thesis's
  designs and the semi-active skyhook designs (energy 0: they draw nothing from the supply) take part like any
  other; a skyhook design more comfortable than passive takes passive's place on the front.

The search
----------
Each family of designs is searched on a designed grid of log-scaled weights. The acceleration weight of Z̈s (Z̈cg)
stays 1 (LQR gains do not change when every weight is scaled alike); the state weights are the thesis's
ride-quality set times 10^b on the body's velocities (Żs; Żcg and θ̇), times 10^w on the rest (the deflections and
the wheels' velocities), and for the half car ρ1 = 10^p on θ̈. In these coordinates the thesis's sets lie at
(b, w[, p]) = (0, 0[, 0]) (ride quality), ≈ (0.8, 0.7) (road holding), ≈ (0.8, 2.7) (heavily road holding), and
ride-quality-pitch at p = 1.3. The candidates are a scrambled Sobol sample (seeded: ``SEARCH_SEED``) of the box
that holds the thesis's sets with a decade's margin each way, taken from the thesis's sets outward: in order of
their distance to the nearest set, each at least half a decade from the sets and from the designs before it.
The first n designs of a family are therefore the same in every search, the quick one included.

Families: ``quarter`` and ``half`` (the thesis's plant, gains designed at the cargo of the run), and for each
approach with a shipped levelled design (``controllers/*_levelled.toml`` with ``plant = "driving"``),
``<approach>_levelled``: that file's plant, integral action and gain schedule with the searched weights. The
shipped designs (source ``thesis``) and passive are evaluated beside them.

The semi-active family ``skyhook`` (:mod:`mjsusp.laws.skyhook`; ``controllers/skyhook.toml``'s damper range) searches
s = log10(c_sky/b), the skyhook damping in decades of the passive damper's b, both axles alike: ``min(designs,
SKYHOOK_DESIGNS)`` points (3 quick, 6 full) of a seeded Sobol sample of ``SKYHOOK_BOX`` taken outward from the
shipped design's s (:func:`outward`), which is evaluated beside them (source ``shipped``); s is in ``log10_sky``.

Every run is a complex-model run (``mode = "nonlinear"``) through the sweep (:func:`mjsusp.study.sweep.run_sweep`: one
stored run a configuration under ``DIR/sweep``, resumable, batched, dask with ``scheduler``). Runs that diverge
are named in ``DIR/sweep/diverged.json`` and not run again.

Outputs: ``DIR/pareto.csv`` (one row per design evaluated at each cargo and road), ``DIR/pareto.png`` and
``DIR/designs/<design>.toml`` for every design on a front: ``mjsusp simulate --controller FILE`` with the row's
cargo, road, speed, duration, seed and mode gives the row's ``comfort`` and ``energy_drawn``. The figure marks
passive (a star), the thesis's designs (red squares) and the skyhook designs (green triangles, the shipped one
large).

The modules
-----------
:mod:`~mjsusp.study.pareto_settings` (what a search covers), :mod:`~mjsusp.study.pareto_space` (the families, their
grids and the candidates), :mod:`~mjsusp.study.pareto_runs` (screening, the runs, the rows and the front),
:mod:`~mjsusp.study.pareto_files` (``pareto.csv`` and the design files), :mod:`~mjsusp.study.pareto_report` (the
figure and the report section); this module runs a search with them, and their names are importable from here.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from mjsusp.design.weights import WEIGHT_SETS
from mjsusp.study.pareto_files import COLUMNS, design_toml, read_csv, write_csv, write_designs
from mjsusp.study.pareto_report import SKYHOOK_COLOUR, section, write_figure
from mjsusp.study.pareto_runs import MODE, SEED, SPEED, evaluate, front, groups, mark, screen, simulate, spec_of
from mjsusp.study.pareto_settings import FULL, QUICK, Settings
from mjsusp.study.pareto_space import (
    BODY_VELOCITIES,
    MARGIN,
    PASSIVE_DAMPING,
    POOL,
    RIDE_QUALITY,
    SEARCH_SEED,
    SKYHOOK_BOX,
    SKYHOOK_DESIGNS,
    SKYHOOK_SPACING,
    SPACING,
    Candidate,
    Family,
    candidates,
    families,
    outward,
    search_points,
    searched,
    shipped,
    skyhook_damping,
    skyhook_point,
    skyhook_points,
    thesis_point,
    weights_at,
)

__all__ = [
    "BODY_VELOCITIES",
    "COLUMNS",
    "FULL",
    "MARGIN",
    "MODE",
    "PASSIVE_DAMPING",
    "POOL",
    "QUICK",
    "RIDE_QUALITY",
    "SEARCH_SEED",
    "SEED",
    "SKYHOOK_BOX",
    "SKYHOOK_COLOUR",
    "SKYHOOK_DESIGNS",
    "SKYHOOK_SPACING",
    "SPACING",
    "SPEED",
    "WEIGHT_SETS",
    "Candidate",
    "Family",
    "Settings",
    "candidates",
    "design_toml",
    "evaluate",
    "families",
    "front",
    "groups",
    "mark",
    "outward",
    "pareto_experiment",
    "read_csv",
    "run",
    "screen",
    "search_points",
    "searched",
    "section",
    "shipped",
    "simulate",
    "skyhook_damping",
    "skyhook_point",
    "skyhook_points",
    "spec_of",
    "thesis_point",
    "weights_at",
    "write_csv",
    "write_designs",
    "write_figure",
]


def run(
    out: Path,
    settings: Settings = FULL,
    scheduler: str | None = None,
    progress: bool | None = None,
    extra: Sequence[Candidate] = (),
) -> list[dict[str, Any]]:
    """Search into ``out``: ``pareto.csv``, ``pareto.png``, ``designs/``, the runs in ``sweep/``; return the rows.

    Parameters
    ----------
    out : Path
        The search's folder.
    settings : Settings
        Its cargos (kg), roads, designs per family and run duration (s).
    scheduler : str or None
        A dask.distributed scheduler's address for the sweep, or None to run here.
    progress : bool or None
        Progress bars on stderr (None: where stderr is a terminal).
    extra : sequence of Candidate
        Designs evaluated beside the search's own.

    Returns
    -------
    list of dict
        The rows of ``pareto.csv``: one a design at each cargo and road, feasibility and the front marked.
    """
    out.mkdir(parents=True, exist_ok=True)
    rows = evaluate(settings, out, scheduler, progress, extra)
    write_csv(rows, out / "pareto.csv")
    write_designs(rows, list(candidates(settings)) + list(extra), out / "designs")
    write_figure(rows, out / "pareto.png")
    return rows


def pareto_experiment(
    out: Path, settings: Settings = FULL, scheduler: str | None = None, progress: bool | None = None
) -> str:
    """``mjsusp experiment pareto``: the search at ``settings`` (:data:`FULL`, or :data:`QUICK` with ``--quick``)
    into ``out``, and its report section (Markdown), which says how long the search took (s)."""
    started = time.perf_counter()
    rows = run(out, settings, scheduler, progress)
    return section(rows, settings, time.perf_counter() - started)
