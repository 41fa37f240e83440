"""The ``mjsusp`` command line. Exit 0 on success, 2 on bad input with one line on stderr.

:func:`main` parses the arguments (:mod:`mjsusp.app.parser`) and runs the subcommand (:mod:`mjsusp.app.commands`).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence

from mjsusp.app.parser import build_parser
from mjsusp.core.errors import InputError, SimulationDiverged

__all__ = ["build_parser", "main"]


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit code (0 done, 1 a validation bound broken, 2 bad input, 3 diverged).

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
    except OSError as error:  # a file the user named cannot be read or written
        print(f"mjsusp: {error.strerror}: {error.filename}", file=sys.stderr)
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


if __name__ == "__main__":
    sys.exit(main())
