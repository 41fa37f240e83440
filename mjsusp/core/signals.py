"""SIGTERM and SIGHUP as exceptions, so that a command ended by ``kill`` or a closed terminal removes what it was
writing, as Ctrl-C (KeyboardInterrupt) does; and held back over a block that must not be interrupted."""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator

#: The signals that end a command and leave it time to clean up (SIGKILL leaves none).
TERMINATING = (signal.SIGTERM, signal.SIGHUP)


def terminated(signum: int, frame: object) -> None:
    """A terminating signal's handler: SystemExit with the shell's code for it, 128 + the signal's number."""
    raise SystemExit(128 + signum)


@contextlib.contextmanager
def terminations_exit() -> Iterator[None]:
    """Over the block, each terminating signal that has no handler of its own raises SystemExit (:func:`terminated`)
    in the main thread; elsewhere (no handlers there) the block runs as it is."""
    previous = {}
    if threading.current_thread() is threading.main_thread():
        for number in TERMINATING:
            if signal.getsignal(number) == signal.SIG_DFL:
                previous[number] = signal.signal(number, terminated)
    try:
        yield
    finally:
        for number, handler in previous.items():
            signal.signal(number, handler)


@contextlib.contextmanager
def termination_deferred() -> Iterator[None]:
    """Terminating signals held back until the block ends, then delivered to the handlers they had.

    For a block that cleans up after ``Exception`` only: mediapy's ``VideoWriter.__enter__`` starts ffmpeg, and a
    SystemExit before it stores the process would leave ffmpeg running, writing its file after the file was
    removed. Off the main thread the block runs as it is.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    received: list[int] = []
    previous = {number: signal.signal(number, lambda signum, frame: received.append(signum)) for number in TERMINATING}
    try:
        yield
    finally:
        for number, handler in previous.items():
            signal.signal(number, handler)
        if received:
            signal.raise_signal(received[0])
