"""Progress on stderr: sections with their wall time, labelled bars, lines in a log, silence when quiet."""

import io
import re
import sys
import threading
import time

import pytest

from mjsusp.core import progress


@pytest.fixture(autouse=True)
def loud():
    progress.configure(quiet=False)
    yield
    progress.configure(quiet=False)
    assert progress.current() is None  # every section closed


class Terminal(io.StringIO):
    """A stderr that says it is a terminal."""

    def isatty(self) -> bool:
        return True


class Flushes(io.StringIO):
    """A stderr (not a terminal) that counts its flushes."""

    flushes = 0

    def flush(self) -> None:
        self.flushes += 1
        super().flush()


def test_a_section_logs_its_start_and_its_end_with_its_time(capsys):
    with progress.section("gain-set study", 3, 6):
        assert progress.current() == "[3/6] gain-set study"
    start, end = capsys.readouterr().err.splitlines()
    assert start == "[3/6] gain-set study ..."
    assert re.fullmatch(r"\[3/6\] gain-set study done in \d+\.\d s", end)


def test_sections_nest_indented_and_a_failure_is_logged(capsys):
    with pytest.raises(RuntimeError), progress.section("outer"):
        with progress.section("run", 1, 2):
            progress.log("a note")
        with progress.section("run", 2, 2):
            raise RuntimeError("diverged")
    lines = capsys.readouterr().err.splitlines()
    assert lines[0] == "outer ..."
    assert lines[1] == "  [1/2] run ..." and lines[2] == "    a note"
    assert re.fullmatch(r"  \[1/2\] run done in \d+\.\d s", lines[3])
    assert re.fullmatch(r"  \[2/2\] run failed after \d+\.\d s", lines[5])
    assert re.fullmatch(r"outer failed after \d+\.\d s", lines[6])


def test_every_line_is_flushed(monkeypatch):
    stream = Flushes()
    monkeypatch.setattr(sys, "stderr", stream)
    with progress.section("energy by event"):
        pass
    assert stream.flushes >= 2 and stream.getvalue().count("\n") == 2


def test_quiet_prints_nothing(capsys, monkeypatch):
    progress.configure(quiet=True)
    with progress.section("gain-set study", 1, 6):
        progress.log("a note")
        bar = progress.bar(100, "sweep", unit="run", min_interval=0.0)
        for _ in range(100):
            bar.update(1)
        bar.close()
    assert capsys.readouterr().err == ""
    monkeypatch.setattr(sys, "stderr", Terminal())
    with progress.bar(100, "sweep") as bar:
        bar.update(100)
    assert sys.stderr.getvalue() == ""


def test_a_bar_in_a_log_prints_a_line_every_tenth(capsys):
    with progress.section("ride indices", 2, 6):
        bar = progress.bar(200, "simulate", unit="step", min_interval=0.0)
        for _ in range(200):
            bar.update(1)
        bar.close()
    lines = [line for line in capsys.readouterr().err.splitlines() if "simulate" in line]
    assert len(lines) == 10
    assert lines[0].startswith("  simulate: 20/200 steps (10 %), ")
    assert lines[-1].startswith("  simulate: 200/200 steps (100 %), ")
    assert all(re.search(r"\d+\.\d s", line) for line in lines)
    assert "left" in lines[4] and "left" not in lines[-1]


def test_a_log_bar_holds_back_lines_that_come_too_fast_but_not_the_last(capsys):
    bar = progress.bar(1000, "sweep", unit="run", min_interval=3600.0)
    for _ in range(1000):
        bar.update(1)
    lines = capsys.readouterr().err.splitlines()
    assert lines == [lines[-1]] and lines[-1].startswith("sweep: 1,000/1,000 runs (100 %)")


def test_a_bar_counts_from_what_is_done_already(capsys):
    bar = progress.bar(10, "sweep", unit="run", initial=5, min_interval=0.0)
    bar.update(1)
    assert capsys.readouterr().err.startswith("sweep: 6/10 runs (60 %)")


def test_a_bar_on_a_terminal_is_tqdm_labelled_with_the_sections(monkeypatch):
    from tqdm import tqdm

    monkeypatch.setattr(sys, "stderr", Terminal())
    with progress.section("forward-speed drop", 5, 6), progress.section("passive, rough road", 3, 9):
        bar = progress.bar(50, "simulate", unit="step")
        assert isinstance(bar, tqdm)
        assert bar.desc == "[5/6] forward-speed drop › [3/9] passive, rough road: simulate"
        bar.update(50)
        bar.close()
    assert "simulate" in sys.stderr.getvalue()


def test_a_disabled_or_empty_bar_shows_nothing(capsys):
    for bar in (progress.bar(10, "sweep", enabled=False, min_interval=0.0), progress.bar(0, "sweep")):
        bar.update(10)
        bar.close()
    assert capsys.readouterr().err == ""


def test_the_simulation_bar_is_the_labelled_one(capsys):
    from mjsusp.rollout import PROGRESS_STEPS, _progress

    assert _progress(PROGRESS_STEPS - 1, None) is None and _progress(10**6, False) is None
    with progress.section("energy by event", 3, 6):
        bar = _progress(PROGRESS_STEPS, None)
        bar.update(PROGRESS_STEPS)
        bar.close()
    assert f"  simulate: {PROGRESS_STEPS:,}/{PROGRESS_STEPS:,} steps (100 %)" in capsys.readouterr().err
    progress.configure(quiet=True)
    bar = _progress(PROGRESS_STEPS, True)
    bar.update(PROGRESS_STEPS)
    assert capsys.readouterr().err == ""


def test_the_sweep_logs_its_runs(capsys, tmp_path):
    from mjsusp.rollout import RunSpec
    from mjsusp.study.sweep import run_sweep

    specs = [RunSpec(controller="passive", cargo=m, road="sines", duration=0.5, mode="linear") for m in (0.0, 9000.0)]
    with progress.section("gain-set study", 1, 6):
        run_sweep(specs, tmp_path)
    err = capsys.readouterr().err
    assert "  sweep: 2/2 runs (100 %)" in err and re.search(r"gain-set study done in \d+\.\d s", err)
    run_sweep(specs, tmp_path, progress=False)  # all stored, and no bar asked for
    assert capsys.readouterr().err == ""


def test_sections_open_in_two_threads_keep_their_own_nesting(monkeypatch):
    stream = io.StringIO()
    monkeypatch.setattr(sys, "stderr", stream)
    inside, leave = threading.Event(), threading.Event()

    def beside():
        with progress.section("beside", 1, 2):
            inside.set()
            leave.wait(5)
            progress.log("a line beside")

    worker = threading.Thread(target=beside)
    with progress.section("main", 2, 2):
        worker.start()
        inside.wait(5)
        assert progress.current() == "[2/2] main"  # not the other thread's section
        progress.log("a line in main")
        leave.set()
        worker.join()
    lines = stream.getvalue().splitlines()
    assert "  a line in main" in lines and "  a line beside" in lines  # each under its own section, one deep
    assert lines[-1].startswith("[2/2] main done in")


# ------------------------------------------------------------------------------ the heartbeat and the background


def _until(predicate, timeout: float = 5.0) -> None:
    """Wait until ``predicate()`` holds (failing after ``timeout`` s)."""
    deadline = time.monotonic() + timeout
    while not predicate():
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.005)


def _stderr(monkeypatch, heartbeat: float = 0.1) -> io.StringIO:
    """sys.stderr as a StringIO (read while another thread writes to it; set in the test, as pytest sets its own
    before each test) and a heartbeat of ``heartbeat`` s."""
    stream = io.StringIO()
    monkeypatch.setattr(sys, "stderr", stream)
    monkeypatch.setattr(progress, "HEARTBEAT", heartbeat)
    return stream


def test_a_silent_section_says_it_is_still_running_and_a_short_one_says_nothing(monkeypatch):
    stderr = _stderr(monkeypatch)
    with progress.section("quick", 1, 2):
        pass
    with progress.section("energy by event", 2, 2):
        _until(lambda: stderr.getvalue().count("still running") >= 3)
    lines = stderr.getvalue().splitlines()
    assert lines[0] == "[1/2] quick ..." and lines[1].startswith("[1/2] quick done in")  # no heartbeat
    assert lines[2] == "[2/2] energy by event ..." and lines[-1].startswith("[2/2] energy by event done in")
    beats = lines[3:-1]
    assert beats and all(re.fullmatch(r"  still running: \[2/2\] energy by event \(\d+\.\d s\)", b) for b in beats)
    seconds = [float(re.search(r"\((\d+\.\d) s\)", b)[1]) for b in beats]
    assert seconds[0] >= 0.1 and all(b - a >= 0.05 for a, b in zip(seconds, seconds[1:]))  # one a heartbeat, no more


def test_a_section_that_prints_gets_no_heartbeat(monkeypatch):
    stderr = _stderr(monkeypatch, heartbeat=0.3)
    with progress.section("ride indices", 2, 8):
        for n in range(20):
            progress.log(f"line {n}")
            time.sleep(0.02)
    assert "still running" not in stderr.getvalue()


def test_the_heartbeat_gives_the_bar_s_count(monkeypatch):
    stderr = _stderr(monkeypatch)
    with progress.section("design search", 8, 8), progress.section("3 designs a family"):
        bar = progress.bar(100, "sweep", unit="run", min_interval=0.0)
        bar.update(3)  # not a tenth: no line of the bar's
        _until(lambda: "still running" in stderr.getvalue())
        bar.close()
    beat = [line for line in stderr.getvalue().splitlines() if "still running" in line][0]
    assert re.fullmatch(r"    still running: 3 designs a family \(\d+\.\d s; sweep: 3/100 runs\)", beat)


def test_quiet_silences_the_heartbeat(monkeypatch):
    stderr = _stderr(monkeypatch)
    progress.configure(quiet=True)
    with progress.section("event figures", 4, 8):
        time.sleep(0.35)
    assert stderr.getvalue() == ""


def test_no_heartbeat_beside_a_bar_on_a_terminal_and_one_after_it(monkeypatch):
    stream = Terminal()
    monkeypatch.setattr(sys, "stderr", stream)
    monkeypatch.setattr(progress, "HEARTBEAT", 0.05)
    with progress.section("forward-speed drop", 5, 8):
        bar = progress.bar(50, "simulate", unit="step")
        time.sleep(0.3)
        assert "still running" not in stream.getvalue()  # the bar shows the progress
        bar.update(50)
        bar.close()
        _until(lambda: "still running" in stream.getvalue())


def test_a_section_in_the_background_marks_its_lines_and_is_named_while_it_runs(monkeypatch):
    stderr = _stderr(monkeypatch, heartbeat=60.0)
    inside, leave = threading.Event(), threading.Event()

    def beside():
        with progress.section("gain-set study", 1, 3, background=True):
            with progress.section("8 runs"):
                bar = progress.bar(8, "sweep", unit="run", min_interval=0.0)
                bar.update(4)
                inside.set()
                leave.wait(5)
                bar.update(4)
                bar.close()
            progress.log("a note")

    worker = threading.Thread(target=beside)
    worker.start()
    assert inside.wait(5)
    with progress.section("ride indices", 2, 3):
        progress.log("a line of its own")
        assert progress.current() == "[2/3] ride indices"
    (line,) = progress.still_running()
    assert re.fullmatch(r"\[1/3\] gain-set study still running \(sweep: 4/8 runs, \d+\.\d s so far\)", line)
    leave.set()
    worker.join(5)
    assert progress.still_running() == []
    expected = [
        r"\[1/3\] gain-set study \.\.\. \(in the background: its lines begin \[1/3\]\)",
        r"\[1/3\] 8 runs \.\.\.",
        r"\[1/3\]   sweep: 4/8 runs \(50 %\), .*",
        r"\[2/3\] ride indices \.\.\.",
        r"  a line of its own",
        r"\[2/3\] ride indices done in \d+\.\d s",
        r"\[1/3\]   sweep: 8/8 runs \(100 %\), \d+\.\d s",
        r"\[1/3\] 8 runs done in \d+\.\d s",
        r"\[1/3\] a note",
        r"\[1/3\] gain-set study done in \d+\.\d s \(in the background\)",
    ]
    lines = stderr.getvalue().splitlines()
    assert len(lines) == len(expected) and all(re.fullmatch(e, s) for e, s in zip(expected, lines)), lines


def test_a_section_in_the_background_has_its_heartbeat_under_its_mark(monkeypatch):
    stderr = _stderr(monkeypatch)

    def beside():
        with progress.section("gain-set study", 1, 2, background=True):
            _until(lambda: "still running" in stderr.getvalue())

    worker = threading.Thread(target=beside)
    worker.start()
    worker.join(5)
    beat = [line for line in stderr.getvalue().splitlines() if "still running" in line][0]
    assert re.fullmatch(r"\[1/2\] still running: gain-set study \(\d+\.\d s\)", beat)
