"""Exceptions of the package that callers catch (kept free of heavy imports, for the command line)."""

import math


class InputError(ValueError):
    """A user mistake: a bad value, file or option. The message is one line naming the bad value.

    The command line turns exactly these into exit code 2; any other exception is a bug and shows as one.
    """


class UsageError(InputError):
    """A user mistake on the command line: an unknown option, a missing or malformed value."""


class SimulationDiverged(RuntimeError):
    """The simulation blew up or left its validity envelope; the message names the time and the quantity."""


def is_finite_number(value: object) -> bool:
    """Whether ``value`` is an int or float (not a bool) and finite: what a number in an input file must be."""
    return not isinstance(value, bool) and isinstance(value, (int, float)) and math.isfinite(value)


def shown(value: object) -> str:
    """A number as a message shows it: short (``1e+09``) where that is exact, else every digit the value has
    (``18000.0000001``, not the ``18000`` of ``:g``), so that a message shows the value as it was given."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return repr(value)
    short = f"{value:g}"
    return short if float(short) == value else repr(float(value))
