"""The time step's error in the complex model's energy comparison against passive: a design and passive on one
road and cargo at 1, 0.5 and 0.25 ms, with what the achievable study reports of each pair (``mjsusp.study.
achievable``): the engine's work plus the actuators' supply per km against passive's, and the same with both
trucks' dampers regenerative (less what they could recover), kJ/km, beside each run's ledger residual.

    python scripts/step_error.py --design FILE_OR_NAME --cargo 18000 [--road iso-C] [--duration 30] [--seed 0]
    python scripts/step_error.py --search DIR

``--search DIR`` takes the folder of ``mjsusp experiment pareto`` and ``achievable --out DIR``: of its chosen
designs in the complex model, the one closest to passive's cost with both trucks' dampers regenerative (README's
"even with passive within the time step's error"), with the search's road, cargo, duration and seed.
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path
from typing import Any

from mjsusp.rollout import RunSpec, simulate_many
from mjsusp.study.achievable import cost_per_metre, resolve_design
from mjsusp.study.pareto_files import read_csv

STEPS = (1e-3, 5e-4, 2.5e-4)  # s


def closest_to_passive(search: Path) -> dict[str, Any]:
    """The search row of the chosen design whose complex-model cost against a regenerative passive truck is the
    smallest in size (``DIR/achievable/complex_model.csv``), with ``design``: the design it ran."""
    with open(search / "achievable" / "complex_model.csv", encoding="utf-8", newline="") as stream:
        chosen = [r for r in csv.DictReader(stream) if r["design"] != "passive" and r["diverged"] == "False"]
    best = min(chosen, key=lambda r: abs(float(r["vs_passive_regenerative_J_per_m"])))
    # the search's rows: where `experiment pareto` wrote them, or where achievable ran a search of its own
    folder = next(
        f for f in (search, search / "pareto", search / "achievable" / "search") if (f / "pareto.csv").is_file()
    )
    rows = read_csv(folder / "pareto.csv")
    row = next(r for r in rows if (r["design"], r["cargo"], r["road"]) == (best["design"], float(best["cargo"]),
                                                                            best["road"]))  # fmt: skip
    return {**row, "ran": resolve_design(row, rows, folder)}


def rows(design: Any, cargo: float, road: str, duration: float, seed: int, speed: float = 20.0) -> list[dict]:
    """Each step: the design's figures against passive (kJ/km) and both runs' residuals."""
    out = []
    for dt in STEPS:
        specs = [RunSpec(controller=name, cargo=cargo, road=road, speed=speed, duration=duration, mode="nonlinear",
                         seed=seed, dt=dt, step_halvings=0) for name in ("passive", design)]  # fmt: skip
        passive, active = (result.summary for result in simulate_many(specs, progress=False))
        (plain_p, regenerative_p), (plain_a, regenerative_a) = cost_per_metre(passive), cost_per_metre(active)
        out.append({
            "dt": dt,
            "vs_passive": plain_a - plain_p,
            "vs_passive_regenerative": regenerative_a - regenerative_p,
            "residual_passive": passive["energy"]["balance_residual"],
            "residual_design": active["energy"]["balance_residual"],
        })  # fmt: skip
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--design", help="a shipped design's name or a design file")
    parser.add_argument("--search", type=Path, help="a design search's folder: its design closest to passive")
    parser.add_argument("--cargo", type=float, help="kg (with --design)")
    parser.add_argument("--road", default="iso-C")
    parser.add_argument("--duration", type=float, default=30.0, help="s")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    if (args.design is None) == (args.search is None) or (args.design is not None and args.cargo is None):
        parser.error("give --design with --cargo, or --search")
    if args.search is not None:
        row = closest_to_passive(args.search)
        design, cargo, road, duration, seed = row["ran"], row["cargo"], row["road"], row["duration"], row["seed"]
        print(f"{row['design']} at {cargo:g} kg on {road}, {duration:g} s (the search's closest to passive):\n")
    else:
        design, cargo, road, duration, seed = args.design, args.cargo, args.road, args.duration, args.seed
    print("| dt (ms) | vs passive (kJ/km) | both regenerative (kJ/km) | residuals (passive, design) |")
    print("| --- | --- | --- | --- |")
    for row in rows(design, cargo, road, duration, seed):
        print(f"| {row['dt'] * 1e3:g} | {row['vs_passive']:+.2f} | {row['vs_passive_regenerative']:+.2f} | "
              f"{row['residual_passive']:+.1e}, {row['residual_design']:+.1e} |")  # fmt: skip


if __name__ == "__main__":
    main()
