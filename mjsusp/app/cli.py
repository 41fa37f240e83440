"""The ``mjsusp`` command line. Exit 0 on success, 2 on bad input with one line on stderr.

:func:`main` parses the arguments (:mod:`mjsusp.app.parser`) and runs the subcommand (:mod:`mjsusp.app.commands`).
:func:`run`, the ``mjsusp`` executable, ends the process as soon as the command is done (:func:`exit_now`).
"""

from __future__ import annotations

import argparse
import atexit
import os
import sys
import threading
from collections.abc import Callable, Sequence
from typing import NoReturn

from mjsusp.app.parser import build_parser
from mjsusp.core.errors import InputError, SimulationDiverged

__all__ = ["build_parser", "exit_now", "main", "run"]

#: The exit code when the output's reader went away (``mjsusp designs | head -1``): a process that SIGPIPE ended's
BROKEN_PIPE = 128 + 13


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit code (0 done, 1 a validation bound broken, 2 bad input, 3 diverged,
    130 interrupted, 141 the output's reader gone).

    Only :class:`mjsusp.core.errors.InputError` (a user mistake) and an ``OSError`` on a file the user named become
    exit code 2 with one line; any other exception is a bug and propagates with its traceback.
    """
    from mjsusp.core.signals import terminations_exit

    with terminations_exit():  # SIGTERM and SIGHUP as SystemExit: files being written are removed (kill included)
        return _main(argv)


def _main(argv: Sequence[str] | None) -> int:
    try:
        args = build_parser().parse_args(argv)
        if args.quiet:
            from mjsusp.core import progress

            progress.configure(quiet=True)
        run: Callable[[argparse.Namespace], int] = args.run
        return run(args)
    except SimulationDiverged as error:  # a numerical failure: exit code 3
        print(f"mjsusp: {error}", file=sys.stderr)
        return 3
    except BrokenPipeError:  # the reader of the output went away (``mjsusp designs | head``): nothing to say
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())  # what is still buffered goes nowhere, not into another error at exit
        return BROKEN_PIPE
    except OSError as error:  # a file the user named cannot be read or written, or the output (no file name)
        if error.filename is None:
            return _output_failed(error, 0)
        print(f"mjsusp: {error.strerror or error}: {error.filename}", file=sys.stderr)
        return 2
    except InputError as error:  # a user mistake; any other exception is a bug and shows as one
        message = str(error).splitlines()[0] if str(error) else type(error).__name__
        if not message.startswith("mjsusp"):
            message = f"mjsusp: {message}"
        print(message, file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("mjsusp: interrupted", file=sys.stderr)
        return 130


def run() -> NoReturn:
    """The ``mjsusp`` executable: :func:`main` on ``sys.argv``, then the process ends with its exit code at once
    (:func:`exit_now`). A bug's exception propagates with its traceback, through Python's own exit."""
    exit_now(main())


def exit_now(code: int) -> NoReturn:
    """End the process with ``code``: the atexit handlers run and stdout and stderr are flushed, then ``os._exit``,
    without Python's finalisation of every module and object, which for numba's and LLVM's took ~0.2 s of a
    0.01 s ``simulate``'s 1.1 s (``python scripts/bench.py --startup``). Every file the package writes is whole and
    closed by then (:mod:`mjsusp.core.files`). While a thread other than the main one is still running (none
    should be), Python's own exit waits for it instead."""
    if any(
        thread.is_alive() and not thread.daemon
        for thread in threading.enumerate()
        if thread is not threading.main_thread()
    ):
        sys.exit(code)
    atexit._run_exitfuncs()  # what Python's exit would run first: logging's flush, finalizers (temporary folders)
    try:
        sys.stdout.flush()
    except OSError as error:  # the last of the output could not be written: as main says it
        code = _output_failed(error, code)
    except ValueError:  # stdout closed
        pass
    try:
        sys.stderr.flush()
    except (OSError, ValueError):
        pass
    os._exit(code)


def _output_failed(error: OSError, code: int) -> int:
    """The exit code where writing the output failed with ``error`` (``code`` where the command had failed already):
    141, quietly, where its reader went away (``BrokenPipeError``); else 2, with one line (a full disk)."""
    if isinstance(error, BrokenPipeError):
        return code or BROKEN_PIPE
    print(f"mjsusp: {error.strerror or error} (the output)", file=sys.stderr)
    return code or 2


if __name__ == "__main__":
    run()
