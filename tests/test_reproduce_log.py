"""reproduce's log reads in order: its sections start and end in the report's order, the study it runs in the
background (slower here than the others, as the gain-set study is) says so and marks its lines with its number,
a line says what still runs when the others are done, a silent section has its heartbeat, and --quiet is silent.
Stub studies (as in test_registries.py): fast."""

import io
import re
import sys
import threading
import time

import pytest

from mjsusp.core import progress
from mjsusp.study import registry, reproduce


def _until(predicate, timeout: float = 5.0) -> None:
    deadline = time.monotonic() + timeout
    while not predicate():
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.005)


class Stubs:
    """Three studies: ``slow`` (section 1, in the background) reaches half its sweep, lets the others run, and
    ends only once reproduce has asked what still runs (then runs ``tail``); ``first`` and ``second`` each log a
    line. ``first`` ends only once ``slow`` is half-way: the two run side by side, or the test times out."""

    def __init__(self) -> None:
        self.half, self.asked = threading.Event(), threading.Event()
        self.tail = lambda: None

    def slow(self, session) -> str:
        bar = progress.bar(4, "sweep", unit="run", min_interval=0.0)
        bar.update(2)
        self.half.set()
        assert self.asked.wait(5)
        self.tail()
        bar.update(2)
        bar.close()
        return "## slow"

    def first(self, session) -> str:
        progress.log("a line of first")
        assert self.half.wait(5)  # slow runs beside it
        return "## first"

    def second(self, session) -> str:
        progress.log("a line of second")
        return "## second"


@pytest.fixture
def stubs(monkeypatch):
    progress.configure(quiet=False)
    made = Stubs()
    studies = {
        name: registry.Study(name, f"study {name}", run, beside=name == "slow")
        for name, run in (("slow", made.slow), ("first", made.first), ("second", made.second))
    }
    monkeypatch.setattr(registry, "STUDIES", studies)
    monkeypatch.setattr(registry, "NAMES", tuple(studies))
    monkeypatch.setattr(reproduce, "gain_tables", lambda: "GAIN TABLES")
    monkeypatch.setattr(reproduce, "errata", lambda: "ERRATA")
    asking = reproduce.still_running

    def still_running():
        lines = asking()
        made.asked.set()
        return lines

    monkeypatch.setattr(reproduce, "still_running", still_running)
    yield made
    progress.configure(quiet=False)


def _run(tmp_path, monkeypatch) -> tuple[list[str], str]:
    """reproduce's stderr lines (a StringIO that is not a terminal) and its report."""
    stream = io.StringIO()
    monkeypatch.setattr(sys, "stderr", stream)
    text = reproduce.reproduce(tmp_path, quick=True).read_text()
    return stream.getvalue().splitlines(), text


def test_reproduce_logs_its_sections_in_order_and_what_still_runs_in_the_background(stubs, tmp_path, monkeypatch):
    lines, report = _run(tmp_path, monkeypatch)
    assert re.findall(r"^## \w+$", report, re.M) == ["## slow", "## first", "## second"]
    assert lines[0] == "[1/3] study slow ... (in the background: its lines begin [1/3])"
    own = [line for line in lines[1:] if line.startswith("[1/3] ")]  # the background study's, in its order
    expected_own = [
        r"\[1/3\] sweep: 2/4 runs \(50 %\), .*",
        r"\[1/3\] study slow still running \(sweep: 2/4 runs, \d+\.\d s so far\)",
        r"\[1/3\] sweep: 4/4 runs \(100 %\), \d+\.\d s",
        r"\[1/3\] study slow done in \d+\.\d s \(in the background\)",
    ]
    assert len(own) == len(expected_own) and all(map(re.fullmatch, expected_own, own)), own
    rest = [line for line in lines[1:] if not line.startswith("[1/3] ")]
    expected_rest = [
        r"\[2/3\] study first \.\.\.",
        r"  a line of first",
        r"\[2/3\] study first done in \d+\.\d s",
        r"\[3/3\] study second \.\.\.",
        r"  a line of second",
        r"\[3/3\] study second done in \d+\.\d s",
        r"3 experiments done in \d+\.\d s",
    ]
    assert len(rest) == len(expected_rest) and all(map(re.fullmatch, expected_rest, rest)), rest
    still = lines.index(own[1])
    assert lines.index(rest[5]) < still < lines.index(own[-1]) < lines.index(rest[-1])  # after the others' end


def test_a_silent_background_study_has_its_heartbeat_in_reproduce_s_log(stubs, tmp_path, monkeypatch):
    monkeypatch.setattr(progress, "HEARTBEAT", 0.05)
    stubs.tail = lambda: _until(lambda: "[1/3] still running: study slow" in sys.stderr.getvalue())
    lines, _ = _run(tmp_path, monkeypatch)
    beats = [line for line in lines if "still running:" in line and line.startswith("[1/3] ")]
    assert beats and all(
        re.fullmatch(r"\[1/3\] still running: study slow \(\d+\.\d s; sweep: 2/4 runs\)", b) for b in beats
    )
    assert lines.index(beats[-1]) < [i for i, line in enumerate(lines) if line.startswith("[1/3] study slow done")][0]
    starts = [line for line in lines if re.fullmatch(r"\[\d/3\] study \w+ \.\.\..*", line)]
    assert [s[:5] for s in starts] == ["[1/3]", "[2/3]", "[3/3]"]


def test_quiet_reproduce_prints_nothing_heartbeat_included(stubs, tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(progress, "HEARTBEAT", 0.05)
    stubs.tail = lambda: time.sleep(0.3)
    progress.configure(quiet=True)
    lines, report = _run(tmp_path, monkeypatch)
    assert lines == [] and "## second" in report
    assert capsys.readouterr() == ("", "")
