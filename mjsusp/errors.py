"""Exceptions of the package that callers catch (kept free of heavy imports, for the command line)."""


class SimulationDiverged(RuntimeError):
    """The simulation blew up; the message names the time and the quantity."""
