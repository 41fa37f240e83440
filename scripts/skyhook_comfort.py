"""The semi-active skyhook design against passive, as README's design table quotes it: the complex model at 20 m/s
over 30 s on ISO C and the rough road, empty, at 9 000 and at 18 000 kg; its comfort (the summary's ``comfort``,
m/s²) and each axle's dynamic tire load coefficient (:func:`mjsusp.analysis.metrics.dynamic_tire_load_coefficient`)
against passive's.

    python scripts/skyhook_comfort.py --out DIR      # DIR/skyhook.md

Each run is the one ``mjsusp simulate --controller skyhook --cargo 9000 --road iso-C --duration 30`` makes.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from mjsusp.analysis.metrics import run_metrics
from mjsusp.rollout import RunSpec, simulate_many

CARGOS = (0.0, 9000.0, 18000.0)
ROADS = ("iso-C", "rough")
DURATION = 30.0  # s


def rows() -> list[dict[str, float | str]]:
    """Each road and cargo: passive's and skyhook's comfort and DTLCs, and skyhook's change against passive (%)."""
    cases = [(road, cargo) for road in ROADS for cargo in CARGOS]
    specs = [RunSpec(controller=name, cargo=cargo, road=road, duration=DURATION) for road, cargo in cases
             for name in ("passive", "skyhook")]  # fmt: skip
    results = simulate_many(specs, progress=False)
    out = []
    for index, (road, cargo) in enumerate(cases):
        passive, skyhook = results[2 * index], results[2 * index + 1]
        row: dict[str, float | str] = {"road": road, "cargo": cargo}
        row["comfort_passive"], row["comfort_skyhook"] = passive.summary["comfort"], skyhook.summary["comfort"]
        row["comfort_change"] = 100.0 * (skyhook.summary["comfort"] / passive.summary["comfort"] - 1.0)
        loads = [run_metrics(result) for result in (passive, skyhook)]
        for axle in "fr":
            row[f"dtlc_change_{axle}"] = 100.0 * (loads[1][f"dtlc_{axle}"] / loads[0][f"dtlc_{axle}"] - 1.0)
        out.append(row)
    return out


def markdown(table: list[dict[str, float | str]]) -> str:
    """The rows as README's skyhook figures read them."""
    lines = [
        f"# skyhook against passive: complex model, 20 m/s, {DURATION:g} s",
        "",
        "| road | cargo kg | comfort passive m/s² | comfort skyhook m/s² | comfort | DTLC front | DTLC rear |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for row in table:
        lines.append(
            f"| {row['road']} | {row['cargo']:,.0f} | {row['comfort_passive']:.3f} | {row['comfort_skyhook']:.3f} | "
            f"{row['comfort_change']:+.1f} % | {row['dtlc_change_f']:+.1f} % | {row['dtlc_change_r']:+.1f} % |"
        )
    return "\n".join(lines) + "\n"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True, type=Path)
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "skyhook.md").write_text(markdown(rows()))
    print(f"wrote {args.out / 'skyhook.md'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
