"""scripts/readme_figures.py: the commands it runs for README's figures, in order, and the machine line."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import mujoco

SCRIPT = Path(__file__).parents[1] / "scripts" / "readme_figures.py"


def _script():
    spec = importlib.util.spec_from_file_location("readme_figures", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_it_runs_every_command_readme_quotes_into_one_folder(tmp_path):
    script = _script()
    full = script.commands(tmp_path, quick=False)
    names = [command[4] if command[3] == "--quiet" else Path(command[1]).name for _, command, _ in full]
    assert names == ["reproduce", "experiment", "experiment", "experiment", "validate", "bench.py"]
    assert [c[1][5] for c in full[1:4]] == ["pareto", "achievable", "mpc"]
    assert all(str(tmp_path) in " ".join(c) for _, c, _ in full[:5]) and full[5][2] == tmp_path / "bench.txt"
    assert full[5][1][-3:] == ["--short", "--repeat", "3"] and full[0][1][0] == sys.executable
    quick = script.commands(tmp_path, quick=True)
    assert all(c[-1] == "--quick" for _, c, _ in quick[:4]) and quick[5][1][-1] == "--startup"
    assert f"mujoco {mujoco.__version__}" in script.machine()
