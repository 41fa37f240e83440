"""``mjsusp reproduce``: the thesis's study end to end, its numbers beside ours, in ``DIR/report.md``; and ``mjsusp
experiment NAME``, one study of it. The studies, their order and their settings are :mod:`mjsusp.study.registry`'s.
"""

from __future__ import annotations

import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from mjsusp.core.progress import log, section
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

    Each study is logged on stderr as it starts and ends, numbered (``[3/8] energy by event ...``). The studies
    marked ``beside`` (the gain-set study, section 1) run in a thread beside the others, so their lines come among
    theirs and they end last; the report keeps the sections' order. Parameters as :func:`run_experiment`'s.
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
            beside = {n: pool.submit(_numbered, s, n, total, session) for n, s in numbered if s.beside}
            try:
                sections |= _the_rest(session, [(n, s) for n, s in numbered if not s.beside], total)
            except BaseException:
                STOP.set()  # the study beside stops before its next chunk of steps; the pool's end waits for it
                raise
            sections |= {n: future.result() for n, future in beside.items()}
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


def _the_rest(session: Session, studies: list[tuple[int, Study]], total: int) -> dict[int, str]:
    """The report sections of the numbered ``studies`` that run in this thread, one after the other, by number."""
    return {number: _numbered(found, number, total, session) for number, found in studies}
