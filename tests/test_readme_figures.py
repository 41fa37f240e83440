"""scripts/readme_figures.py: the commands it runs for README's figures, in order, and the machine line."""

from __future__ import annotations

import sys
from pathlib import Path

import mujoco
import pytest
from conftest import load_script


def _script():
    return load_script("readme_figures")


def test_it_runs_every_command_readme_quotes_into_one_folder(tmp_path):
    script = _script()
    full = script.commands(tmp_path, quick=False)
    names = [
        command[4] if "--quiet" in command else command[2] if command[1] == "-m" else Path(command[1]).name
        for _, command, _ in full
    ]
    assert names == ["reproduce", "experiment", "experiment", "experiment", "validate", "bench.py",
                     "skyhook_comfort.py", "levelled_deflection.py", "step_error.py", "pytest"]  # fmt: skip
    assert all(Path(c[1]).is_file() for _, c, _ in full[5:9])  # the scripts are there
    assert full[8][1][-2:] == ["--search", str(tmp_path / "search")] and full[8][2] == tmp_path / "step_error.txt"
    assert full[9][2] == tmp_path / "held_by_tests.txt" and all(Path(p).is_file() for p in full[9][1][-2:])
    assert [c[1][5] for c in full[1:4]] == ["pareto", "achievable", "mpc"]
    assert all(str(tmp_path) in " ".join(c) for _, c, _ in full[:5]) and full[5][2] == tmp_path / "bench.txt"
    assert full[5][1][-3:] == ["--short", "--repeat", "3"] and full[0][1][0] == sys.executable
    quick = script.commands(tmp_path, quick=True)
    assert all(c[-1] == "--quick" for _, c, _ in quick[:4]) and quick[5][1][-1] == "--startup"
    assert f"mujoco {mujoco.__version__}" in script.machine()


def _skyhook_script():
    return load_script("skyhook_comfort")


def test_the_skyhook_figures_are_skyhooks_runs_against_passives(monkeypatch):
    """Short runs (5 s): every road and cargo a row, the changes those of the two runs' own figures, and on ISO C
    the skyhook rides better than passive at every cargo (README: 18–23 % over 30 s)."""
    script = _skyhook_script()
    monkeypatch.setattr(script, "DURATION", 5.0)
    table = script.rows()
    assert [(r["road"], r["cargo"]) for r in table] == [(road, c) for road in script.ROADS for c in script.CARGOS]
    for row in table:
        expected = 100.0 * (row["comfort_skyhook"] / row["comfort_passive"] - 1.0)
        assert row["comfort_change"] == pytest.approx(expected, rel=1e-12)
        if row["road"] == "iso-C":
            assert row["comfort_change"] < -5.0
    text = script.markdown(table)
    assert text.count("\n| iso-C |") == 3 and "5 s" in text.splitlines()[0]
