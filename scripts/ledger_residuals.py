"""The energy ledgers' residuals over sharp road features and rough roads, in each mode, as docs/design.md
(section 9.4) tabulates them: passive at 20 m/s and 1 ms over road files flat but for one feature at x = 100 m
(steps up and down of 2-20 cm, potholes 0.05-0.3 m deep and 0.3-1 m long, a 0.3 m bump 2 m long; 10 s, 0 / 9 000 /
18 000 kg), passive and ride_quality_half on ISO C-E (20 s, 9 000 kg), and the 0.3 × 0.5 m pothole's residual at
1, 0.5 and 0.25 ms (empty, ``limited``, 17 s); then the runs that miss the bound at 1 ms at each step a run halves
to (:mod:`mjsusp.sim.step_halving`: 1, 0.5, 0.25, 0.125 ms), with the step the run ends at by default.

    python scripts/ledger_residuals.py --out DIR          # DIR/ledger.md; --quick: one cargo, 7 s runs

Each run is the one ``mjsusp simulate --controller passive --road FILE --cargo C --mode M --duration 10
--step-halvings 0`` makes (at its step, whatever its ledger says); the figure is the largest |balance_residual| of a
feature's runs.
"""

from __future__ import annotations

import argparse
import tempfile
from dataclasses import replace
from pathlib import Path

import numpy as np

from mjsusp.rollout import RunSpec, simulate_many

MODES = ("linear", "limited", "nonlinear")
SPACING = 0.05  # m between a road file's points
LENGTH = 400.0  # m of road
FEATURE_AT = 100.0  # m
STEPS = (0.02, 0.05, 0.1, 0.2)  # m
POTHOLES = ((0.05, 0.3), (0.1, 0.8), (0.3, 0.3), (0.3, 0.6), (0.3, 1.0))  # (depth, length), m
ISO_CLASSES = ("iso-C", "iso-D", "iso-E")
POTHOLE_STEPS = (1e-3, 5e-4, 2.5e-4)  # s
HALVED_STEPS = (1e-3, 5e-4, 2.5e-4, 1.25e-4)  # s: the steps a run of the default 3 halvings may take
#: (row, road: a feature's (kind, name) or a generated road, cargo, mode, duration) of the halving table
HALVING_CASES = (
    ("pothole 0.3 x 1 m, empty, limited, 10 s", ("potholes", "0.3 x 1 m"), 0.0, "limited", 10.0),
    ("pothole 0.1 x 0.8 m, empty, limited, 10 s", ("potholes", "0.1 x 0.8 m"), 0.0, "limited", 10.0),
    ("ISO D, 9 000 kg, nonlinear, 5 s", "iso-D", 9000.0, "nonlinear", 5.0),
    ("ISO E, 9 000 kg, nonlinear, 20 s", "iso-E", 9000.0, "nonlinear", 20.0),
)


def feature_roads() -> dict[str, dict[str, np.ndarray]]:
    """Each kind of feature (``steps up``, ``steps down``, ``potholes``, ``bump``): its roads' heights on the grid
    ``SPACING · arange``, m."""
    x = SPACING * np.arange(int(round(LENGTH / SPACING)) + 1)
    after = x > FEATURE_AT
    bump = (x > FEATURE_AT) & (x < FEATURE_AT + 2.0)
    return {
        "steps up": {f"{h:g} m": np.where(after, h, 0.0) for h in STEPS},
        "steps down": {f"{h:g} m": np.where(after, -h, 0.0) for h in STEPS},
        "potholes": {f"{d:g} x {w:g} m": np.where(after & (x < FEATURE_AT + w), -d, 0.0) for d, w in POTHOLES},
        "bump": {"0.3 x 2 m": np.where(bump, 0.15 * (1.0 - np.cos(np.pi * (x - FEATURE_AT))), 0.0)},
    }


def write_road(path: Path, z: np.ndarray) -> str:
    """``z`` as an ``x,z`` road file at ``path`` (its points every ``SPACING``)."""
    x = SPACING * np.arange(z.size)
    path.write_text("x,z\n" + "\n".join(f"{a:.2f},{b:.3f}" for a, b in zip(x, z)) + "\n", encoding="utf-8")
    return str(path)


def residuals(folder: Path, quick: bool = False) -> dict[str, dict[str, float]]:
    """The largest |balance_residual| of each row's runs in each mode (rows: the feature kinds, ``ISO C-E``, and
    ``pothole 0.3 x 0.5 m, limited, <dt>`` for each of ``POTHOLE_STEPS``)."""
    cargos = (0.0,) if quick else (0.0, 9000.0, 18000.0)
    duration = 7.0 if quick else 10.0  # s: the feature at 100 m is met at 5 s
    specs, rows = [], []
    for kind, roads in feature_roads().items():
        for name, z in roads.items():
            path = write_road(folder / f"{kind}-{name}.csv".replace(" ", "_"), z)
            for cargo in cargos:
                for mode in MODES:
                    specs.append(RunSpec(controller="passive", cargo=cargo, road=path, mode=mode, duration=duration,
                                         step_halvings=0))  # fmt: skip
                    rows.append((kind, mode))
    for road in ISO_CLASSES:
        for controller in ("passive", "ride_quality_half"):
            for mode in MODES:
                specs.append(RunSpec(controller=controller, cargo=9000.0, road=road, mode=mode,
                                     duration=2 * duration, step_halvings=0))  # fmt: skip
                rows.append(("ISO C-E", mode))
    x = SPACING * np.arange(int(round(LENGTH * 2 / SPACING)) + 1)
    pothole = write_road(folder / "pothole.csv", np.where((x > 300.0) & (x < 300.5), -0.3, 0.0))
    for dt in POTHOLE_STEPS:
        specs.append(RunSpec(controller="passive", cargo=0.0, road=pothole, mode="limited", duration=17.0, dt=dt,
                             step_halvings=0))  # fmt: skip
        rows.append((f"pothole 0.3 x 0.5 m, empty, {dt * 1e3:g} ms", "limited"))
    table: dict[str, dict[str, float]] = {}
    for (row, mode), result in zip(rows, simulate_many(specs, progress=False)):
        residual = abs(result.summary["energy"]["balance_residual"])
        table.setdefault(row, {})[mode] = max(table.get(row, {}).get(mode, 0.0), residual)
    return table


def halving(folder: Path, quick: bool = False) -> dict[str, dict[str, float]]:
    """Each of ``HALVING_CASES`` (the first two only, ``quick``): its |balance_residual| at each of ``HALVED_STEPS``
    (``step_halvings=0``), and the step (``ends at``, s) its run with the default halvings ends at."""
    roads = feature_roads()
    cases = HALVING_CASES[:2] if quick else HALVING_CASES
    specs = []
    for _, road, cargo, mode, duration in cases:
        if isinstance(road, tuple):
            road = write_road(folder / f"halving-{road[1]}.csv".replace(" ", "_"), roads[road[0]][road[1]])
        base = RunSpec(controller="passive", cargo=cargo, road=road, mode=mode, duration=duration)
        specs += [replace(base, dt=dt, step_halvings=0) for dt in HALVED_STEPS] + [base]
    results = iter(simulate_many(specs, progress=False))
    table = {}
    for row, *_ in cases:
        cells = {f"{dt * 1e3:g} ms": abs(next(results).summary["energy"]["balance_residual"]) for dt in HALVED_STEPS}
        table[row] = cells | {"ends at": next(results).summary["dt"]}
    return table


def halving_markdown(table: dict[str, dict[str, float]]) -> str:
    """The halving table as docs/design.md's section 9.4 prints it."""
    heads = list(next(iter(table.values())))
    lines = ["| run | " + " | ".join(heads) + " |", "| --- |" + " --- |" * len(heads)]
    for row, cells in table.items():
        shown = [f"{cells[h]:.1e}" if h != "ends at" else f"{cells[h] * 1e3:g} ms" for h in heads]
        lines.append(f"| {row} | " + " | ".join(shown) + " |")
    return "\n".join(lines) + "\n"


def markdown(table: dict[str, dict[str, float]]) -> str:
    """The table as docs/design.md's section 9.4 prints it (a cell per mode; – where no run)."""
    lines = ["| road | " + " | ".join(MODES) + " |", "| --- |" + " --- |" * len(MODES)]
    for row, cells in table.items():
        lines.append(f"| {row} | " + " | ".join(f"{cells[m]:.1e}" if m in cells else "–" for m in MODES) + " |")
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, required=True, help="folder for ledger.md")
    parser.add_argument("--quick", action="store_true", help="one cargo (0 kg), 7 s runs")
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as folder:
        text = markdown(residuals(Path(folder), args.quick))
        text += "\n" + halving_markdown(halving(Path(folder), args.quick))
    (args.out / "ledger.md").write_text(text, encoding="utf-8")
    print(text, end="")


if __name__ == "__main__":
    main()
