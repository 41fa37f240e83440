"""Shared test helpers."""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

import pytest

from mjsusp.app.gl import choose_backend

choose_backend()  # MUJOCO_GL for off-screen rendering (EGL, else OSMesa), before any test module imports mujoco

DATA = Path(__file__).parent / "data"
SCRIPTS = Path(__file__).parents[1] / "scripts"
os.environ["MJSUSP_CACHE"] = tempfile.mkdtemp(prefix="mjsusp-cache-")  # the tests never touch the user's cache


@dataclass
class CliResult:
    """What a run of the command line gave: its exit code and what it printed."""

    returncode: int
    stdout: str
    stderr: str


def run_cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    """Run ``mjsusp`` as a user would, in a fresh interpreter (for the few tests that need a real process)."""
    return subprocess.run(
        [sys.executable, "-m", "mjsusp.app.cli", *args], capture_output=True, text=True, cwd=cwd, timeout=600
    )


@pytest.fixture
def cli(capsys):
    """Run ``mjsusp.app.cli.main`` in this process (fast: no interpreter start) and capture what it prints."""
    from mjsusp.app.cli import main
    from mjsusp.core import progress

    def run(*args: str) -> CliResult:
        capsys.readouterr()  # drop what came before
        try:
            code = main(list(args))
        except SystemExit as stop:  # --help and --version exit through argparse
            code = stop.code if isinstance(stop.code, int) else 0
        finally:
            progress.configure(quiet=False)  # --quiet holds for one command line
        out, err = capsys.readouterr()
        return CliResult(code, out, err)

    return run


@pytest.fixture
def cli_process():
    """Run ``mjsusp`` in a fresh interpreter."""
    return run_cli


def simulate_row(cli, design_file: Path, row: dict, out: Path) -> dict:
    """``mjsusp simulate --controller design_file`` with a design-search row's arguments (cargo, road, speed,
    duration, seed, mode), through ``cli``; the run's summary."""
    import json

    args = ["--cargo", f"{row['cargo']!r}", "--road", row["road"], "--speed", f"{row['speed']!r}"]
    args += ["--duration", f"{row['duration']!r}", "--seed", str(row["seed"]), "--mode", row["mode"]]
    result = cli("simulate", "--controller", str(design_file), *args, "--out", str(out))
    assert result.returncode == 0, result.stderr
    return json.loads((out / "summary.json").read_text())


def quoted_miss(value: float, quoted: str, what: str) -> str | None:
    """None where ``value`` is README's figure ``quoted`` to the precision it is quoted with, within half a unit of
    its last digit (``"0.043"``: ±0.0005; ``"6e-5"``: ±0.5e-5; ``"100"``: ±0.5); else a sentence naming the figure
    and what the run gives (README's figure, or the model, has moved)."""
    from decimal import Decimal

    figure = Decimal(quoted)
    half = float(Decimal(1).scaleb(figure.as_tuple().exponent)) / 2
    if abs(value - float(figure)) <= half * (1 + 1e-12):
        return None
    return f"README quotes {what} as {quoted} (±{half:g}); the run gives {value:.6g}"


def assert_quoted(*figures: tuple[float, str, str]) -> None:
    """Each ``(value, quoted, what)`` is README's figure to its quoted precision (:func:`quoted_miss`); the failure
    lists every one that is not."""
    misses = [miss for miss in (quoted_miss(*figure) for figure in figures) if miss]
    if misses:
        raise AssertionError("; ".join(misses))


def pothole_road(folder: Path) -> str:
    """``folder/pothole.csv``: a road file flat but for a 0.3 m deep, 0.5 m long pothole at x = 300 m (800 m, a
    point every 5 cm); its path."""
    import numpy as np

    x = np.arange(0.0, 800.0, 0.05)
    z = np.where((x > 300.0) & (x < 300.5), -0.3, 0.0)
    road = folder / "pothole.csv"
    road.write_text("x,z\n" + "\n".join(f"{a:.2f},{b:.3f}" for a, b in zip(x, z)), encoding="utf-8")
    return str(road)


def load_script(name: str):
    """``scripts/<name>.py`` as a module (the scripts are no package)."""
    spec = importlib.util.spec_from_file_location(name, SCRIPTS / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module
