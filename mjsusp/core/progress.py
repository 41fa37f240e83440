"""Progress on stderr: named sections with their wall time, labelled progress bars, and a line when a section
has been silent a while.

* :func:`section` — a block of work named as it starts and as it ends, with its wall time::

      [3/6] energy by event (chapter 7) ...
      [3/6] energy by event (chapter 7) done in 41.2 s

  Sections nest; an inner one is indented under its outer one. Each thread has its own open sections. A section
  opened with ``background=True`` (work run in a thread beside the rest) says so as it starts, and every line
  of its own (its inner sections', its bars', its notes) begins with its number, so that a log read in order
  tells them from the lines of the work beside them::

      [1/8] gain-set study ... (in the background: its lines begin [1/8])
      [2/8] ride indices ...
      [1/8] 8 runs: rough road, 20 s each, linear mode ...
      [1/8]   sweep: 4/8 runs (50 %), 1.2 s, about 1.2 s left
        simulate: 240,000/240,000 steps (100 %), 2.0 s
      [2/8] ride indices done in 3.6 s
      …
      [1/8] gain-set study done in 3 min 02.4 s (in the background)

  :func:`still_running` names what is open in the background still (``[1/8] gain-set study still running
  (sweep: 5/8 runs, 2 min 10.0 s so far)``).
* :func:`bar` — a labelled progress bar. On a terminal it is a tqdm bar, its label led by the open sections'
  names; when stderr is not a terminal (a log file, a pipe) it prints a line at about every tenth of the work
  instead, indented under the open sections, so that a log shows how far a long step has come.
* A heartbeat: a thread whose sections have printed nothing for ``HEARTBEAT`` s (a log's line of a bar
  included) prints ``still running: [3/6] energy by event (chapter 7) (20.0 s)`` under its innermost section
  (with its bar's count where it has one), then again after as long a silence; a short section prints nothing
  more. A tqdm bar on a terminal shows its own progress: no heartbeat beside it.

Every line goes to stderr, whole, and is flushed at once (a lock keeps the threads' lines apart).
``configure(quiet=True)`` silences all of it.
"""

from __future__ import annotations

import contextlib
import os
import sys
import threading
import time
from collections.abc import Iterator
from typing import Any, TextIO

_QUIET = False

LINE_STEP = 0.1  # fraction of a bar's total between two of its lines in a log
MIN_LINE_INTERVAL = 1.0  # s: in a log, a bar's intermediate lines are at least this far apart
HEARTBEAT = 9.5  # s: a thread's sections silent this long print a "still running" line (under 10 s of silence)


class _Open:
    """One open section: its label (``[3/6] name``), its name, when it started and the bars opened in it."""

    def __init__(self, label: str, name: str) -> None:
        self.label, self.name, self.started = label, name, time.perf_counter()
        self.bars: list[Any] = []  # _Lines or tqdm bars, not closed yet


class _Track:
    """A thread's open sections, when it last printed a line, and its mark when it runs in the background."""

    def __init__(self) -> None:
        self.sections: list[_Open] = []
        self.last = time.perf_counter()
        self.mark: str | None = None  # "[1/8]": the lines of the background section begin with it
        self.base = 0  # the depth of that section

    def bars(self, first: int = 0) -> list[Any]:
        """The bars open in its sections from the ``first`` on, outermost first."""
        return [b for s in self.sections[first:] for b in s.bars if not getattr(b, "disable", False)]

    def in_background(self) -> _Open | None:
        """The section this thread runs in the background, if any."""
        return self.sections[self.base] if self.mark is not None else None


_LOCK = threading.RLock()  # one line at a time; the tracks and their sections change under it
_WAKE = threading.Condition(_LOCK)  # the heartbeat's watch waits on it, woken as a section opens
_LOCAL = threading.local()  # this thread's _Track
_TRACKS: list[_Track] = []  # the threads with a section open now, in the order they opened their first
_WATCH: threading.Thread | None = None


def _reset_after_fork() -> None:  # a forked child has none of its parent's threads: nothing is open in it
    global _LOCK, _WAKE, _LOCAL, _WATCH
    _LOCK = threading.RLock()
    _WAKE = threading.Condition(_LOCK)
    _LOCAL = threading.local()
    _TRACKS.clear()
    _WATCH = None


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_reset_after_fork)


def _track() -> _Track:
    """This thread's track (made the first time it is asked for)."""
    track = getattr(_LOCAL, "track", None)
    if track is None:
        track = _LOCAL.track = _Track()
    return track


def configure(quiet: bool) -> None:
    """Silence (``quiet=True``) or allow the sections' lines, the bars and the heartbeat."""
    global _QUIET
    _QUIET = bool(quiet)


def is_quiet() -> bool:
    return _QUIET


def _stream() -> TextIO:
    return sys.stderr  # looked up at each use: a redirected stderr is honoured


def _write(track: _Track | None, message: str, depth: int) -> None:
    """``message`` as a line of ``track``'s thread ``depth`` sections deep: indented, and after the thread's mark
    where it is inside the section it runs in the background."""
    with _LOCK:
        if track is not None:
            track.last = time.perf_counter()
        if _QUIET:
            return
        depth = max(depth, 0)
        if track is not None and track.mark is not None and depth > track.base:
            line = "  " * track.base + f"{track.mark} " + "  " * (depth - track.base - 1) + message
        else:
            line = "  " * depth + message
        stream = _stream()
        stream.write(line + "\n")
        stream.flush()


def log(message: str) -> None:
    """One line on stderr, indented under the open sections, flushed; nothing when quiet."""
    track = _track()
    _write(track, message, len(track.sections))


def current() -> str | None:
    """The name of the innermost open section (with its count), or None outside every section."""
    sections = _track().sections
    return sections[-1].label if sections else None


def _duration(seconds: float) -> str:
    if seconds < 60.0:
        return f"{seconds:.1f} s"
    minutes, rest = divmod(seconds, 60.0)
    return f"{int(minutes)} min {rest:04.1f} s"


@contextlib.contextmanager
def section(name: str, index: int | None = None, total: int | None = None, background: bool = False) -> Iterator[None]:
    """Log ``name`` as the block starts and, with the block's wall time, as it ends (or fails).

    ``index`` and ``total`` number the section among its siblings: ``[3/6] name``. ``background``: the block
    runs in a thread beside other work; its start line says so, its lines inside begin with its number
    (``[3/6]``, or ``[name]`` where it has none) and its end line says it ran in the background.
    """
    if index is not None and total is not None:
        mark = f"[{index}/{total}]"
    elif index is not None:
        mark = f"[{index}]"
    else:
        mark = ""
    label = f"{mark} {name}" if mark else name
    track = _track()
    with _LOCK:
        depth = len(track.sections)
        marked = background and track.mark is None  # a background section inside one is part of it
        start = f"{label} ..."
        if marked:
            track.mark, track.base = mark or f"[{name}]", depth
            start += f" (in the background: its lines begin {track.mark})"
        _write(track, start, depth)
        track.sections.append(_Open(label, name))
        if depth == 0:
            _TRACKS.append(track)
            _watch()
        _WAKE.notify_all()
    started = track.sections[-1].started
    try:
        yield
    except BaseException:
        _close(track, depth, marked, f"{label} failed after {_duration(time.perf_counter() - started)}")
        raise
    _close(track, depth, marked, f"{label} done in {_duration(time.perf_counter() - started)}")


def _close(track: _Track, depth: int, marked: bool, line: str) -> None:
    """Close ``track``'s sections from ``depth`` on and write their end ``line``."""
    with _LOCK:
        del track.sections[depth:]
        if marked:
            track.mark, track.base = None, 0
            line += " (in the background)"
        _write(track, line, depth)
        if depth == 0 and track in _TRACKS:
            _TRACKS.remove(track)


def _count(bar: Any) -> str:
    """A bar's label and count: ``sweep: 5/8 runs``."""
    label = getattr(bar, "label", None) or getattr(bar, "desc", "") or "progress"
    return f"{label.rsplit(': ', 1)[-1]}: {int(bar.n):,}/{int(bar.total or 0):,} {getattr(bar, 'unit', 'it')}s"


def still_running() -> list[str]:
    """A line for each section that another thread runs in the background and has not ended: its label, how far
    its first open bar has come and its time so far (``[1/8] gain-set study still running (sweep: 5/8 runs,
    2 min 10.0 s so far)``). Empty where there is none."""
    lines = []
    mine = _track()
    with _LOCK:
        for track in _TRACKS:
            root = track.in_background()
            if track is mine or root is None:
                continue
            bars = track.bars(track.base)
            count = f"{_count(bars[0])}, " if bars else ""
            lines.append(f"{root.label} still running ({count}{_duration(time.perf_counter() - root.started)} so far)")
    return lines


def _heartbeat(track: _Track, now: float) -> str:
    """The line of a thread silent for a while: its innermost section, its time so far and its first bar's count."""
    innermost = track.sections[-1]
    name = innermost.name if innermost is track.in_background() else innermost.label  # the mark says its number
    bars = track.bars()
    count = f"; {_count(bars[0])}" if bars else ""
    return f"still running: {name} ({_duration(now - innermost.started)}{count})"


def _watch() -> None:
    """Start the heartbeat's thread, where it is not running (called under the lock)."""
    global _WATCH
    if _WATCH is None or not _WATCH.is_alive():
        _WATCH = threading.Thread(target=_beat, name="mjsusp progress heartbeat", daemon=True)
        _WATCH.start()


def _beat() -> None:
    """Forever: each thread with open sections that has printed nothing for ``HEARTBEAT`` s prints a line."""
    with _WAKE:
        while True:
            now = time.perf_counter()
            due = None
            for track in list(_TRACKS):
                if not track.sections:
                    continue
                if any(not isinstance(b, _Lines) for b in track.bars()):
                    track.last = now  # a tqdm bar on a terminal shows the thread's progress itself
                elif now - track.last >= HEARTBEAT:
                    with contextlib.suppress(OSError, ValueError):  # a stderr closed meanwhile: the work goes on
                        _write(track, _heartbeat(track, now), len(track.sections))
                    track.last = now
                due = track.last + HEARTBEAT if due is None else min(due, track.last + HEARTBEAT)
            _WAKE.wait(None if due is None else max(due - time.perf_counter(), 0.01))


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


def _opened(bar: Any) -> Any:
    """``bar``, kept with this thread's innermost section until it closes (a tqdm bar is ``disable`` then) or the
    section does."""
    sections = _track().sections
    if sections:
        with _LOCK:
            sections[-1].bars.append(bar)
    return bar


def _closed(bar: Any) -> None:
    with _LOCK:
        for open_ in _track().sections:
            if bar in open_.bars:
                open_.bars.remove(bar)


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
        _closed(self)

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
    ``MIN_LINE_INTERVAL``; the line of the last tenth is never held back). Until it closes, its count is in the
    heartbeat's line and in :func:`still_running`'s.
    """
    if _QUIET or enabled is False or total <= 0:
        return _Silent()
    stream = _stream()
    if not _is_terminal(stream):
        interval = MIN_LINE_INTERVAL if min_interval is None else min_interval
        return _opened(_Lines(total, label, unit, initial, interval))
    from tqdm import tqdm

    labels = [s.label for s in _track().sections]
    description = f"{' › '.join(labels)}: {label}" if labels else label
    options = {"leave": False, "dynamic_ncols": True} | tqdm_options
    return _opened(tqdm(total=total, initial=initial, desc=description, unit=unit, file=stream, **options))


def _is_terminal(stream: TextIO) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):
        return False
