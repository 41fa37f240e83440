"""``mjsusp reproduce``: the thesis's study end to end, its numbers beside ours, in ``DIR/report.md``; and ``mjsusp
experiment NAME``, one study of it. The studies, their order and their settings are :mod:`mjsusp.study.registry`'s.
"""

from __future__ import annotations

import threading
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from mjsusp.core.progress import log, section, still_running
from mjsusp.sim.lockstep import STOP
from mjsusp.study.registry import Session, Study, report_studies, study
from mjsusp.study.sections import errata, gain_tables
from mjsusp.study.tables import write_report


def run_experiment(
    name: str, out: Path, quick: bool = False, scheduler: str | None = None, progress: bool | None = None
) -> str:
    """Run one study into ``out`` (its CSV and PNG files) and return its report section (Markdown).

    Parameters
    ----------
    name : str
        A registered study's name (:data:`mjsusp.study.registry.NAMES`).
    out : Path
        The folder its files go in (made if need be).
    quick : bool
        Its ``quick`` settings (shorter runs, fewer cases) in place of its ``full`` ones.
    scheduler : str or None
        A dask.distributed scheduler's address, for the studies that sweep; None runs here.
    progress : bool or None
        Progress bars on stderr (None: where stderr is a terminal).

    Its start and its end, with its wall time, are logged on stderr (:mod:`mjsusp.core.progress`).

    Raises
    ------
    InputError
        No study has that name.
    """
    found = study(name)
    out.mkdir(parents=True, exist_ok=True)
    with section(f"{found.title}" + (" (quick)" if quick else "")):
        return found.run(Session(out, quick, scheduler, progress))


def reproduce(out: Path, quick: bool = False, scheduler: str | None = None, progress: bool | None = None) -> Path:
    """Run every study of the report into ``out`` and write ``out/report.md``; return its path.

    Each study is logged on stderr as it starts and ends, numbered (``[3/8] energy by event ...``), in the report's
    order. The studies marked ``beside`` (the gain-set study, section 1) run in a thread beside the others, one
    after another: the first one's start line comes first, each says it runs in the background, its lines begin
    with its number (``[1/8]   sweep: 4/8 runs``) and its end line, which comes when it ends, says it ran in the
    background. When the others are done and it is not, a line says so and how far it has come (``[1/8] gain-set
    study still running (sweep: 5/8 runs, 2 min 10.0 s so far)``). The report keeps the sections' order.
    Parameters as :func:`run_experiment`'s.
    """
    out.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    numbered = list(enumerate(report_studies(), start=1))
    total = len(numbered)
    session = Session(out, quick, scheduler, progress)
    sections: dict[int, str] = {}  # by number
    try:
        with ThreadPoolExecutor(1) as pool:
            # the gain-set study (most of the work) runs beside the others: each one's Python and set-up time is
            # spent while the other's trucks step, so the two cores stay busy
            opened = threading.Event()
            beside = pool.submit(_in_background, [(n, s) for n, s in numbered if s.beside], total, session, opened)
            try:
                opened.wait()  # its start line before the next section's
                sections |= _the_rest(session, [(n, s) for n, s in numbered if not s.beside], total)
                for line in still_running():
                    log(line)
            except BaseException:
                STOP.set()  # the study beside stops before its next chunk of steps; the pool's end waits for it
                raise
            sections |= beside.result()
    finally:
        STOP.clear()
    header = [
        "# mjsusp: the thesis's study, reproduced" + (" (quick)" if quick else ""),
        "Made by `mjsusp reproduce" + (" --quick" if quick else "") + f"` in {time.perf_counter() - started:.0f} s. "
        "Tables are also in the CSV files beside this report.",
        gain_tables(),
    ]
    path = out / "report.md"
    write_report(path, header + [sections[n] for n in sorted(sections)] + [errata()])
    log(f"{total} experiments done in {time.perf_counter() - started:.1f} s")
    return path


def _numbered(found: Study, index: int, total: int, session: Session) -> str:
    """Study ``found``'s report section, logged as section ``index`` of ``total``."""
    with section(found.title, index, total):
        return found.run(session)


def _in_background(
    studies: list[tuple[int, Study]], total: int, session: Session, opened: threading.Event
) -> dict[int, str]:
    """The report sections of the numbered ``studies`` that run in the background, one after the other, by number;
    ``opened`` is set once the first one's start line is written (or at once where there is none)."""
    done: dict[int, str] = {}
    try:
        for number, found in studies:
            with section(found.title, number, total, background=True):
                opened.set()
                done[number] = found.run(session)
    finally:
        opened.set()
    return done


def _the_rest(session: Session, studies: list[tuple[int, Study]], total: int) -> dict[int, str]:
    """The report sections of the numbered ``studies`` that run in this thread, one after the other, by number."""
    return {number: _numbered(found, number, total, session) for number, found in studies}
