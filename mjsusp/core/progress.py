"""Progress on stderr: named sections with their wall time, and labelled progress bars.

* :func:`section` — a block of work named as it starts and as it ends, with its wall time::

      [3/6] energy by event (chapter 7) ...
      [3/6] energy by event (chapter 7) done in 41.2 s

  Sections nest; an inner one is indented under its outer one.
* :func:`bar` — a labelled progress bar. On a terminal it is a tqdm bar, its label led by the open sections'
  names; when stderr is not a terminal (a log file, a pipe) it prints a line at about every tenth of the work
  instead, indented under the open sections, so that a log shows how far a long step has come.

Every line goes to stderr and is flushed at once. ``configure(quiet=True)`` silences all of it.
"""

from __future__ import annotations

import contextlib
import sys
import threading
import time
from collections.abc import Iterator
from typing import Any, TextIO

_QUIET = False
_OPEN = threading.local()  # each thread's open sections: work run beside other work logs its own nesting


def _sections() -> list[str]:
    """The names of the sections open now in this thread, outermost first."""
    if not hasattr(_OPEN, "sections"):
        _OPEN.sections = []
    return _OPEN.sections


LINE_STEP = 0.1  # fraction of a bar's total between two of its lines in a log
MIN_LINE_INTERVAL = 1.0  # s: in a log, a bar's intermediate lines are at least this far apart


def configure(quiet: bool) -> None:
    """Silence (``quiet=True``) or allow the sections' lines and the bars."""
    global _QUIET
    _QUIET = bool(quiet)


def is_quiet() -> bool:
    return _QUIET


def _stream() -> TextIO:
    return sys.stderr  # looked up at each use: a redirected stderr is honoured


def _write(message: str, depth: int) -> None:
    if _QUIET:
        return
    stream = _stream()
    stream.write("  " * max(depth, 0) + message + "\n")
    stream.flush()


def log(message: str) -> None:
    """One line on stderr, indented under the open sections, flushed; nothing when quiet."""
    _write(message, len(_sections()))


def current() -> str | None:
    """The name of the innermost open section (with its count), or None outside every section."""
    sections = _sections()
    return sections[-1] if sections else None


def _duration(seconds: float) -> str:
    if seconds < 60.0:
        return f"{seconds:.1f} s"
    minutes, rest = divmod(seconds, 60.0)
    return f"{int(minutes)} min {rest:04.1f} s"


@contextlib.contextmanager
def section(name: str, index: int | None = None, total: int | None = None) -> Iterator[None]:
    """Log ``name`` as the block starts and, with the block's wall time, as it ends (or fails).

    ``index`` and ``total`` number the section among its siblings: ``[3/6] name``.
    """
    if index is not None and total is not None:
        label = f"[{index}/{total}] {name}"
    elif index is not None:
        label = f"[{index}] {name}"
    else:
        label = name
    sections = _sections()
    depth = len(sections)
    _write(f"{label} ...", depth)
    sections.append(label)
    started = time.perf_counter()
    try:
        yield
    except BaseException:
        del sections[depth:]
        _write(f"{label} failed after {_duration(time.perf_counter() - started)}", depth)
        raise
    del sections[depth:]
    _write(f"{label} done in {_duration(time.perf_counter() - started)}", depth)


class _Silent:
    """A bar that shows nothing."""

    def update(self, n: int = 1) -> None:
        pass

    def close(self) -> None:
        pass

    def __enter__(self) -> _Silent:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class _Lines:
    """A bar for a log: a line each time another ``LINE_STEP`` of the total is done (the last one always)."""

    def __init__(self, total: int, label: str, unit: str, initial: int, min_interval: float) -> None:
        self.total, self.label, self.unit, self.n = max(int(total), 0), label, unit, int(initial)
        self.min_interval = min_interval
        self.started = self.last_line = time.perf_counter()
        self.initial = int(initial)
        self.shown = self._tenths()

    def _tenths(self) -> int:
        if self.total <= 0:
            return 0
        return int(self.n / self.total / LINE_STEP + 1e-9)

    def update(self, n: int = 1) -> None:
        self.n += int(n)
        tenths = self._tenths()
        if tenths <= self.shown:
            return
        now = time.perf_counter()
        if self.n < self.total and now - self.last_line < self.min_interval:
            return
        self.shown, self.last_line = tenths, now
        self._line(now)

    def _line(self, now: float) -> None:
        elapsed = now - self.started
        fraction = self.n / self.total if self.total else 1.0
        text = f"{self.label}: {self.n:,}/{self.total:,} {self.unit}s ({100 * fraction:.0f} %), {_duration(elapsed)}"
        done_here = self.n - self.initial
        if 0 < done_here and self.n < self.total:
            remaining = elapsed / done_here * (self.total - self.n)
            text += f", about {_duration(remaining)} left"
        log(text)

    def close(self) -> None:
        pass

    def __enter__(self) -> _Lines:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def bar(
    total: int,
    label: str = "progress",
    unit: str = "it",
    initial: int = 0,
    enabled: bool | None = None,
    min_interval: float | None = None,
    **tqdm_options: Any,
):
    """A progress bar over ``total`` units (``initial`` of them done already), labelled ``label``.

    Returns an object with ``update(n)`` and ``close()`` (also a context manager). Nothing is shown when quiet,
    when ``enabled`` is False or when there is nothing to count. On a terminal it is a tqdm bar (``tqdm_options``
    passed on) whose label leads with the open sections' names (``[5/6] speed drop › [3/13] passive: simulate``).
    Elsewhere (a log) it prints ``label: n/total units (p %)`` with the time taken and left, indented under the
    open sections, each time another tenth of the total is done, at least ``min_interval`` s apart (default
    ``MIN_LINE_INTERVAL``; the line of the last tenth is never held back).
    """
    if _QUIET or enabled is False or total <= 0:
        return _Silent()
    stream = _stream()
    if not _is_terminal(stream):
        interval = MIN_LINE_INTERVAL if min_interval is None else min_interval
        return _Lines(total, label, unit, initial, interval)
    from tqdm import tqdm

    sections = _sections()
    description = f"{' › '.join(sections)}: {label}" if sections else label
    options = {"leave": False, "dynamic_ncols": True} | tqdm_options
    return tqdm(total=total, initial=initial, desc=description, unit=unit, file=stream, **options)


def _is_terminal(stream: TextIO) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):
        return False
