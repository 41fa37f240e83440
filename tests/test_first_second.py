"""A user's first second: a short run of a design with no gains to compute imports neither python-control nor
matplotlib nor dm_control (the package records their versions from their installed metadata)."""

from __future__ import annotations

import subprocess
import sys
from importlib import metadata

import pytest

from mjsusp.sim.output import versions


@pytest.mark.parametrize("mode", ["limited", "nonlinear"])
def test_a_short_passive_run_loads_no_python_control_matplotlib_or_dm_control(tmp_path, mode):
    probe = (
        "import sys; from mjsusp.app.cli import main\n"
        f"code = main(['simulate', '--controller', 'passive', '--cargo', '0', '--road', 'flat', '--mode', '{mode}',"
        f" '--duration', '0.01', '--out', r'{tmp_path / 'run'}'])\n"
        "heavy = sorted(m for m in ('control', 'matplotlib', 'dm_control') if m in sys.modules)\n"
        "print('HEAVY', code, heavy, file=sys.stderr)"
    )
    result = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=300)
    assert "HEAVY 0 []" in result.stderr, result.stderr
    assert (tmp_path / "run" / "summary.json").is_file()


def test_the_versions_a_summary_records_are_the_installed_ones():
    import control
    import scipy

    recorded = versions()
    assert recorded["control"] == control.__version__ == metadata.version("control")
    assert recorded["scipy"] == scipy.__version__
    recorded["control"] = "changed"  # each summary gets its own copy
    assert versions()["control"] == control.__version__


def test_the_readme_lists_every_command():
    """README's command list names every subcommand of ``mjsusp`` (a newcomer reads it before --help)."""
    import argparse
    import re
    from pathlib import Path

    from mjsusp.app.cli import build_parser

    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text(encoding="utf-8")
    listed = set(re.findall(r"^mjsusp ([a-z]+)", readme, flags=re.M))
    (commands,) = [a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction)]
    assert set(commands.choices) <= listed, sorted(set(commands.choices) - listed)


def test_the_engine_says_when_it_compiles_its_loop_and_how_long_it_took(tmp_path, monkeypatch, capsys):
    """A loop neither in this process nor in numba's cache is compiled by its first call: the engine says so before
    and gives the time once the first chunk is in; a loop already loaded says nothing."""
    import importlib

    from mjsusp.core import progress
    from mjsusp.sim import engine

    module = tmp_path / "fresh_loop_for_the_test.py"  # its cache goes beside it, in a fresh __pycache__
    module.write_text("from numba import njit\n\n@njit(cache=True)\ndef loop(x):\n    return x + 1\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    fresh = importlib.import_module("fresh_loop_for_the_test").loop
    assert engine._needs_compiling(fresh)
    progress.configure(quiet=False)
    capsys.readouterr()
    note = engine._Progress(fresh, 10, None)
    assert fresh(1) == 2
    note.update(5)
    note.update(5)
    note.close()
    lines = capsys.readouterr().err.splitlines()
    assert lines[0].startswith("compiling the engine's loop") and lines[1].startswith("compiled in ")
    assert len(lines) == 2 and not engine._needs_compiling(fresh)  # loaded now: no note the next time
    assert (
        engine._Progress(fresh, 10, None).compiling is False and engine._Progress(fresh, 10, False).compiling is False
    )
