"""README's figures, regenerated from one run on one machine: every command whose output README quotes, run once into
one folder, each timed, and ``DIR/FIGURES.md`` saying where each section's figures now lie.

    python scripts/readme_figures.py --out DIR [--quick]

The commands, in order (each one's wall time in ``FIGURES.md``, the machine stated once at its top):

* ``mjsusp reproduce --out DIR/study``: the main job; README's study figures (sections 3a–3i of its report.md), its
  one time, and the preview study (``DIR/study/preview``, report section 3i);
* ``mjsusp experiment pareto`` and ``achievable --out DIR/search``: the design search and what it answers;
* ``mjsusp experiment mpc --out DIR/mpc``: MPC against the clipped LQR;
* ``mjsusp validate --out DIR/validation``: the MuJoCo truck against the linear model;
* ``python scripts/bench.py --short --repeat 3``: the speed table (``DIR/bench.txt``);
* ``python scripts/skyhook_comfort.py --out DIR/skyhook``: the skyhook design's comfort and tire load against
  passive (README's design table);
* ``python scripts/levelled_deflection.py DIR/levelled_deflection.png``: the levelled design's deflection
  along the custom road (README's levelled section);
* ``python scripts/step_error.py --search DIR/search``: the search's design closest to passive's cost, at three
  steps (``DIR/step_error.txt``; README's achievable paragraph);
* ``python -m pytest -q tests/test_driving.py tests/test_levelled.py``: the complex model's and the levelled
  designs' figures README quotes from the runs those tests make, each held to its quoted precision there
  (``DIR/held_by_tests.txt``).

``--quick`` runs each with ``--quick`` (and the benchmark with ``--startup``): minutes, for trying the script.
A command that fails stops the script with its exit status; what ran before it stays in ``DIR``.
"""

from __future__ import annotations

import argparse
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

import mujoco
import numpy as np


def commands(out: Path, quick: bool) -> list[tuple[str, list[str], Path | None]]:
    """(what, the command, the file its standard output goes to or None) in the order they run."""
    mjsusp = [sys.executable, "-m", "mjsusp.app.cli", "--quiet"]
    fast = ["--quick"] if quick else []
    bench = [sys.executable, str(Path(__file__).with_name("bench.py"))]
    script = [sys.executable, str(Path(__file__).with_name("skyhook_comfort.py"))]
    deflection = [sys.executable, str(Path(__file__).with_name("levelled_deflection.py"))]
    step_error = [sys.executable, str(Path(__file__).with_name("step_error.py")), "--search", str(out / "search")]
    held = Path(__file__).resolve().parents[1] / "tests"
    tests = [str(held / name) for name in ("test_driving.py", "test_levelled.py")]
    return [
        ("the main job", [*mjsusp, "reproduce", "--out", str(out / "study"), *fast], None),
        ("the design search", [*mjsusp, "experiment", "pareto", "--out", str(out / "search"), *fast], None),
        ("what it answers", [*mjsusp, "experiment", "achievable", "--out", str(out / "search"), *fast], None),
        ("MPC against the clipped LQR", [*mjsusp, "experiment", "mpc", "--out", str(out / "mpc"), *fast], None),
        ("the validation", [*mjsusp, "validate", "--out", str(out / "validation")], None),
        ("the speed", [*bench, *(["--startup"] if quick else ["--short", "--repeat", "3"])], out / "bench.txt"),
        ("skyhook against passive", [*script, "--out", str(out / "skyhook")], None),
        ("the levelled deflection", [*deflection, str(out / "levelled_deflection.png")], None),
        ("the step's error at break-even", step_error, out / "step_error.txt"),
        ("the figures the tests hold", [sys.executable, "-m", "pytest", "-q", *tests], out / "held_by_tests.txt"),
    ]


def machine() -> str:
    """The machine and the versions, one line."""
    return (
        f"{platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, {platform.system()}; Python "
        f"{platform.python_version()}, mujoco {mujoco.__version__}, numpy {np.__version__}"
    )


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True, type=Path, help="the folder every command writes into")
    parser.add_argument("--quick", action="store_true", help="each command's --quick (minutes)")
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    lines = ["# README's figures, from one run", "", f"Machine: {machine()}.", "", "| what | command | wall time |",
             "| --- | --- | --- |"]  # fmt: skip
    for what, command, stdout in commands(args.out, args.quick):
        print(f"{what}: {' '.join(command)}", file=sys.stderr, flush=True)
        start = time.perf_counter()
        with open(stdout, "w") if stdout else open(os.devnull, "w") as sink:
            status = subprocess.run(command, stdout=sink if stdout else None, check=False).returncode
        seconds = time.perf_counter() - start
        root = Path(__file__).resolve().parent.parent
        shown = " ".join("python" if part == sys.executable else part.replace(f"{root}/", "") for part in command)
        lines.append(f"| {what} | `{shown}` | {seconds:.1f} s |")
        if status != 0:
            print(f"readme_figures: {what} exited {status}", file=sys.stderr)
            (args.out / "FIGURES.md").write_text("\n".join(lines) + "\n")
            return status
    lines += [
        "",
        "Where each of README's sections finds its figures: the study's in `study/report.md` (sections 3a–3i; what "
        "preview buys is 3i, its rows in `study/preview/preview.csv`), the design search in `search/pareto.md` and "
        "`search/achievable.md`, MPC in `mpc/mpc.md` and `mpc/mpc/mpc.csv`, the agreement with the linear model in "
        "`validation/`, the speed table in `bench.txt`, the skyhook design's in `skyhook/skyhook.md`, the levelled "
        "deflection in `levelled_deflection.png`, the break-even at three steps in `step_error.txt`, and the "
        "complex model's and the levelled designs' (held to "
        "README's precision by their tests) in `held_by_tests.txt`.",
    ]
    (args.out / "FIGURES.md").write_text("\n".join(lines) + "\n")
    print(f"wrote {args.out / 'FIGURES.md'}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
