"""A user's first second: a short run of a design with no gains to compute, or of an LQR design whose gains are in the
disk cache, imports neither python-control nor matplotlib nor dm_control nor scipy.signal (the package records their
versions from their installed metadata; the gains and the Wk filter's sections come back from the disk cache digit for
digit, and the Wk filter runs as scipy's ``sosfilt`` recurrence compiled)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from importlib import metadata

import numpy as np
import pytest

from mjsusp.sim.output import versions

#: What a short run must not load: each takes from ~0.7 s (scipy.signal) to ~1.1 s (python-control) to import.
HEAVY = ("control", "matplotlib", "dm_control", "scipy.signal")


#: The law families whose compiled entry point a process loaded (mjsusp.laws.family.LawFamily.compiled_entry)
COMPILED = (
    "sorted(f.name for f in __import__('mjsusp.laws.registry').laws.registry.FAMILIES if '_compiled_entry' in vars(f))"
)


def _probe(controller: str, mode: str, out, families: list | None = None) -> tuple[int, list[str]]:
    """A 0.01 s simulate in a fresh interpreter: its exit code and which of ``HEAVY`` it loaded; ``families``, where
    given, gets the law families whose entry point it compiled or loaded."""
    probe = (
        "import json, sys; from mjsusp.app.cli import main\n"
        f"code = main(['--quiet', 'simulate', '--controller', '{controller}', '--cargo', '0', '--road', 'flat',"
        f" '--mode', '{mode}', '--duration', '0.01', '--out', r'{out}'])\n"
        f"heavy = sorted(m for m in {HEAVY!r} if m in sys.modules)\n"
        f"print('HEAVY', json.dumps([code, heavy, {COMPILED}]), file=sys.stderr)"
    )
    result = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=300)
    lines = [line for line in result.stderr.splitlines() if line.startswith("HEAVY ")]
    assert lines, result.stderr
    code, heavy, compiled = json.loads(lines[-1][len("HEAVY ") :])
    if families is not None:
        families.extend(compiled)
    return code, heavy


@pytest.fixture(scope="module")
def primed(tmp_path_factory):
    """The session's cache holds what a first run keeps: ride_quality_half's gains and the Wk filter at 1 kHz (the
    run that keeps them loads python-control and scipy.signal once); the folder that run wrote."""
    out = tmp_path_factory.mktemp("primed") / "run"
    code, heavy = _probe("ride_quality_half", "limited", out)
    assert code == 0
    return out


@pytest.mark.parametrize("mode", ["limited", "nonlinear"])
def test_a_short_passive_run_loads_no_python_control_matplotlib_dm_control_or_scipy_signal(primed, tmp_path, mode):
    """Nor any law family's compiled code but its own (each family's entry point is a load from numba's cache)."""
    families: list[str] = []
    assert _probe("passive", mode, tmp_path / "run", families) == (0, [])
    assert (tmp_path / "run" / "summary.json").is_file() and families == ["passive"]


def test_a_short_run_of_a_cached_lqr_design_loads_none_of_them_and_writes_the_same_files(primed, tmp_path):
    """ride_quality_half's gains from the disk cache: nothing heavy loaded, and the trace and summary of the run
    that designed them, byte for byte."""
    families: list[str] = []
    assert _probe("ride_quality_half", "limited", tmp_path / "run", families) == (0, [])
    assert families == ["lqr"]
    for name in ("trace.csv", "summary.json"):
        assert (tmp_path / "run" / name).read_bytes() == (primed / name).read_bytes(), name


# ---------------------------------------------------------------------------------------------- the Wk filter


def _chunked(sosfilt, sos, x, cuts):
    """``x`` through ``sosfilt`` in the chunks ``cuts`` gives, the state carried over."""
    state = np.zeros((sos.shape[0], 2))
    parts = []
    for start, stop in zip([0, *cuts], [*cuts, x.size]):
        y, state = sosfilt(sos, x[start:stop], zi=state)
        parts.append(y)
    return np.concatenate(parts), state


@pytest.mark.parametrize("fs, prewarp", [(100.0, True), (100.0, False), (250.0, True), (1000.0, True), (1e4, True)])
def test_the_compiled_sosfilt_is_scipys_on_the_wk_filter(fs, prewarp):
    from scipy import signal

    from mjsusp.model.iso2631 import sosfilt, wk_filter, wk_sos

    rng = np.random.default_rng(int(fs))
    x = rng.normal(size=5000) * 3.0 + np.sin(np.arange(5000) * 0.01)
    sos = wk_sos(fs, prewarp)
    expected = signal.sosfilt(sos, x)
    scale = np.max(np.abs(expected))
    np.testing.assert_allclose(sosfilt(sos, x)[0], expected, rtol=1e-12, atol=1e-12 * scale)
    np.testing.assert_allclose(wk_filter(x, fs, prewarp), expected, rtol=1e-12, atol=1e-12 * scale)
    whole, state = sosfilt(sos, x)
    zi = signal.sosfilt_zi(sos) * 0.3  # a state not at rest, as a later chunk starts
    ours, ours_state = sosfilt(sos, x, zi=zi)
    theirs, theirs_state = signal.sosfilt(sos, x, zi=zi)
    np.testing.assert_allclose(ours, theirs, rtol=1e-12, atol=1e-12 * np.max(np.abs(theirs)))
    np.testing.assert_allclose(ours_state, theirs_state, rtol=1e-12, atol=1e-12 * np.max(np.abs(theirs_state)))
    chunked, chunked_state = _chunked(sosfilt, sos, x, [1, 4096, 4097, 4999])  # the recorder's chunks: same digits
    np.testing.assert_array_equal(chunked, whole)
    np.testing.assert_array_equal(chunked_state, state)


def test_the_compiled_sosfilt_is_scipys_on_other_filters_and_leaves_its_inputs_alone():
    from scipy import signal

    from mjsusp.model.iso2631 import sosfilt

    rng = np.random.default_rng(7)
    x = rng.normal(size=3000)
    for sos in (signal.butter(6, 0.1, output="sos"), signal.cheby1(4, 1.0, [0.05, 0.3], "bandpass", output="sos")):
        expected = signal.sosfilt(sos, x)
        np.testing.assert_allclose(sosfilt(sos, x)[0], expected, rtol=1e-12, atol=1e-12 * np.max(np.abs(expected)))
    zi, copy = np.ones((sos.shape[0], 2)), x.copy()
    sosfilt(sos, x, zi=zi)
    assert np.all(zi == 1.0) and np.array_equal(x, copy)
    assert sosfilt(sos, np.array([]))[0].size == 0
    unnormalised = sos.copy()
    unnormalised[:, 3] = 2.0
    for bad in (np.ones((2, 5)), unnormalised):  # not sections; a0 != 1
        with pytest.raises(ValueError):
            sosfilt(bad, x)
    with pytest.raises(ValueError):
        sosfilt(sos, x, zi=np.zeros((1, 2)))


def test_the_wk_sections_come_back_from_the_disk_cache_digit_for_digit(tmp_path, monkeypatch):
    from mjsusp.model import iso2631

    monkeypatch.setenv("MJSUSP_CACHE", str(tmp_path))
    sos = iso2631._sos.__wrapped__  # past the in-process memo: the disk each time
    designed = iso2631._designed_sos(1000.0, True, iso2631.WK, True)
    first = sos(1000.0, True, iso2631.WK)
    assert len(list(tmp_path.glob("wk-*.json"))) == 1
    again = sos(1000.0, True, iso2631.WK)
    np.testing.assert_array_equal(first, designed)
    np.testing.assert_array_equal(again, designed)
    sos(100.0, True, iso2631.WK)
    sos(1000.0, False, iso2631.WK)
    assert len(list(tmp_path.glob("wk-*.json"))) == 3  # each rate and prewarp its own entry
    key = iso2631._sos_key(1000.0, True, iso2631.WK)
    for damaged in ("{truncated", "[[1, 2, 3]]", json.dumps([[0.0] * 6] * 4), json.dumps([[0.0] * 6] * 3)):
        (tmp_path / f"wk-{key}.json").write_text(damaged)  # not whole: designed again, and kept again
        np.testing.assert_array_equal(sos(1000.0, True, iso2631.WK), designed)
        assert json.loads((tmp_path / f"wk-{key}.json").read_text()) == designed.tolist()


# ------------------------------------------------------------------------------------------ the gain cache


@pytest.mark.parametrize(
    "approach, weights, cargo, variant, plant, integral",
    [
        ("half", "ride_quality", 18000.0, "physical", "standard", None),
        ("quarter", "road_holding", 4500.0, "thesis", "standard", None),
        ("half", "ride_quality", 9000.0, "physical", "driving", (0.4, 0.4)),
        ("quarter", "heavily_road_holding", 0.0, "physical", "driving", (160.0, 160.0)),
    ],
)
def test_gains_from_the_disk_cache_are_the_designed_ones(tmp_path, monkeypatch, approach, weights, cargo, variant,
                                                         plant, integral):  # fmt: skip
    from mjsusp.design.gain_cache import cached_design_gains
    from mjsusp.design.lqr import design_gains

    monkeypatch.setenv("MJSUSP_CACHE", str(tmp_path))
    designed = design_gains(approach, weights, cargo, variant, plant=plant, integral=integral)
    first = cached_design_gains(approach, weights, cargo, variant, None, plant, integral)
    kept = cached_design_gains(approach, weights, cargo, variant, None, plant, integral)
    assert first.designs and kept.designs == ()  # designed the first time, read back the second
    for gains in (first, kept):
        for field in ("approach", "weights", "cargo", "variant", "plant", "speed"):
            assert getattr(gains, field) == getattr(designed, field), field
        np.testing.assert_array_equal(gains.front, designed.front)
        np.testing.assert_array_equal(gains.rear, designed.rear)
        np.testing.assert_array_equal(gains.integral_gain(), designed.integral_gain())
        assert (gains.integral is None) == (designed.integral is None)
        assert gains.as_dict() == designed.as_dict()


def test_a_design_and_mjsusp_gains_share_the_cache_and_a_damaged_entry_is_designed_again(tmp_path, monkeypatch):
    from mjsusp.design.gain_cache import cached_design_gains, cached_gains, cached_schedule, gains_key
    from mjsusp.design.lqr import default_integral_weights, design_gains, gain_schedule
    from mjsusp.design.weights import WeightSet, weight_set

    monkeypatch.setenv("MJSUSP_CACHE", str(tmp_path))
    record = cached_gains("half", "ride_quality", 18000.0, "physical", None, "driving", True)
    assert record == design_gains("half", "ride_quality", 18000.0, plant="driving", integral=True).as_dict()
    named = weight_set("half", "ride_quality")
    integral = default_integral_weights(named)
    assert gains_key("half", named, 18000.0, "physical", None, "driving", integral) == gains_key(
        "half", "ride_quality", 18000.0, "physical", None, "driving", True
    )
    assert len(list(tmp_path.glob("gains-*.json"))) == 1
    own = WeightSet("mine", "half", (1.0, 5.0), (1.0,) * 8)  # a design file's own table: keyed by its values
    renamed = WeightSet("other", "half", (1.0, 5.0), (1.0,) * 8)
    assert gains_key("half", own, 9000.0, "physical", None) != gains_key("half", renamed, 9000.0, "physical", None)
    assert gains_key("half", own, 9000.0, "physical", None) != gains_key("half", own, 9000.5, "physical", None)
    (path,) = tmp_path.glob("gains-*.json")
    whole = json.loads(path.read_text())
    for damaged in ({**whole, "front": whole["front"][:7]}, {**whole, "integral": None}, {"front": [], "rear": []}):
        path.write_text(json.dumps(damaged))
        gains = cached_design_gains("half", named, 18000.0, "physical", None, "driving", integral)
        assert gains.designs and gains.as_dict() == whole  # designed again, and kept again
        assert json.loads(path.read_text()) == whole
    cargos = (0.0, 9000.0, 18000.0)
    schedule = cached_schedule("quarter", "ride_quality", "physical", None, "driving", True, cargos)
    expected = gain_schedule("quarter", "ride_quality", plant="driving", integral=True, cargos=cargos)
    for cargo in (0.0, 3000.0, 13000.0, 20000.0):
        for ours, theirs in zip(schedule.rows(cargo), expected.rows(cargo)):
            np.testing.assert_array_equal(ours, theirs)


def test_a_shipped_design_takes_its_gains_from_the_disk_cache(tmp_path, monkeypatch):
    from mjsusp.design.lqr import design_gains
    from mjsusp.laws import design_file
    from mjsusp.laws.designs import load_design

    monkeypatch.setenv("MJSUSP_CACHE", str(tmp_path))
    design_file._cached_gains.cache_clear()
    try:
        gains = load_design("ride_quality_half").gains()
        assert len(list(tmp_path.glob("gains-*.json"))) == 1
        np.testing.assert_array_equal(gains.front, design_gains("half", "ride_quality", 18000.0).front)
    finally:
        design_file._cached_gains.cache_clear()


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


def test_a_law_family_says_when_it_compiles_its_entry_point_and_how_long_it_took(tmp_path, monkeypatch, capsys):
    """A family's entry point is compiled when a run first takes the family: where numba's cache has none yet (a
    fresh module), that is said before and timed after; from the cache, nothing is said."""
    import importlib

    from mjsusp.core import progress
    from mjsusp.laws.family import LawFamily

    module = tmp_path / "fresh_family_for_the_test.py"
    module.write_text(
        "from numba import njit\nfrom mjsusp.laws.family import views\n\n\n"
        "@njit(cache=True, nogil=True)\ndef step(step, dt, sensors, before, road, params, state, out):\n"
        "    out[0] = 2.0 * params[0]\n\n\n"
        "def entry(step_, dt, sensors, before, road, sizes, params, state, out):\n"
        "    step(step_, dt, *views(sensors, before, road, sizes, params, state, out))\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    fresh = importlib.import_module("fresh_family_for_the_test")

    def family() -> LawFamily:
        return LawFamily(name="fresh", approaches=("fresh",), step=fresh.step, entry=fresh.entry, arrays=len, parse=len)

    progress.configure(quiet=False)
    capsys.readouterr()
    first = family()
    assert first.address == first.address != 0  # compiled once, then kept
    lines = capsys.readouterr().err.splitlines()
    assert lines[0].startswith("compiling the fresh law for this machine") and len(lines) == 2
    assert lines[1].startswith("compiled the fresh law in ") and lines[1].endswith(" s")
    assert family().address != 0 and capsys.readouterr().err == ""  # from numba's cache now: nothing said


# ------------------------------------------------------------------------------------------- the process's end


def test_the_executable_ends_at_once_with_its_files_whole_and_its_lines_printed(primed, tmp_path):
    """``python -m mjsusp.app.cli`` (``run``, as the installed ``mjsusp`` is) ends through ``exit_now``: its exit code,
    its stdout lines through a pipe, and files identical to those of the in-process run that designed the gains."""
    out = tmp_path / "run"
    command = [sys.executable, "-m", "mjsusp.app.cli", "simulate", "--controller", "ride_quality_half", "--cargo",
               "0", "--road", "flat", "--mode", "limited", "--duration", "0.01", "--out", str(out)]  # fmt: skip
    result = subprocess.run(command, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    assert result.stdout.splitlines()[-1] == f"wrote {out / 'trace.csv'} and {out / 'summary.json'}"
    for name in ("trace.csv", "summary.json"):
        assert (out / name).read_bytes() == (primed / name).read_bytes(), name
    bad = subprocess.run([*command[:-2], "--out", str(tmp_path / "bad"), "--cargo", "-5"], capture_output=True,
                         text=True, timeout=300)  # fmt: skip
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1 and "cargo" in bad.stderr


def test_exit_now_runs_the_atexit_handlers_and_waits_for_a_thread_still_running(tmp_path):
    """``exit_now`` ends the process with its code once the atexit handlers have run (they write a file here); where a
    thread other than the main one still runs, it leaves the exit to Python, which waits for the thread (it writes
    its file after 0.3 s)."""
    handler, thread = tmp_path / "handler", tmp_path / "thread"
    probe = (
        "import atexit, pathlib, threading, time, sys\n"
        "from mjsusp.app.cli import exit_now\n"
        f"atexit.register(lambda: pathlib.Path(r'{handler}').write_text('ran'))\n"
        "late = sys.argv[1] == 'thread'\n"
        f"work = lambda: (time.sleep(0.3), pathlib.Path(r'{thread}').write_text('done'))\n"
        "late and threading.Thread(target=work).start()\n"
        "print('printed', end='')\n"
        "exit_now(7)\n"
    )
    alone = subprocess.run([sys.executable, "-c", probe, "alone"], capture_output=True, text=True, timeout=60)
    assert (alone.returncode, alone.stdout) == (7, "printed") and handler.read_text() == "ran"
    handler.unlink()
    waited = subprocess.run([sys.executable, "-c", probe, "thread"], capture_output=True, text=True, timeout=60)
    assert waited.returncode == 7 and thread.read_text() == "done" and handler.read_text() == "ran"


@pytest.mark.parametrize("unbuffered", ["1", ""])
def test_output_read_by_a_reader_that_goes_away_ends_quietly_with_141(unbuffered):
    """``mjsusp designs | head -0``: the reader has closed the pipe before the command writes (it closes it at once,
    while the command still starts); the command says nothing and exits as SIGPIPE would have it (128 + 13), not
    ``mjsusp: Broken pipe: None`` with exit 2, whether its lines reach the pipe as they are printed (unbuffered) or
    at its end."""
    env = {key: value for key, value in os.environ.items() if key != "PYTHONUNBUFFERED"}
    if unbuffered:
        env["PYTHONUNBUFFERED"] = unbuffered
    process = subprocess.Popen(
        [sys.executable, "-m", "mjsusp.app.cli", "designs"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env
    )
    process.stdout.close()
    error = process.stderr.read()
    process.stderr.close()
    assert process.wait(timeout=60) == 141 and error == b""


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="needs /dev/full (a device every write to fails, full)")
@pytest.mark.parametrize("unbuffered", ["1", ""])
def test_output_that_cannot_be_written_exits_2_with_one_line(unbuffered):
    """``mjsusp designs > /dev/full``: every write fails (ENOSPC), whether as the lines are printed or at the end: one
    line on stderr and exit 2, never exit 0 with the output lost."""
    env = {key: value for key, value in os.environ.items() if key != "PYTHONUNBUFFERED"}
    if unbuffered:
        env["PYTHONUNBUFFERED"] = unbuffered
    with open("/dev/full", "w") as full:
        command = [sys.executable, "-m", "mjsusp.app.cli", "designs"]
        result = subprocess.run(command, stdout=full, stderr=subprocess.PIPE, text=True, env=env, timeout=60)
    assert result.returncode == 2 and result.stderr == "mjsusp: No space left on device (the output)\n"
