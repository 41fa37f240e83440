"""The road profile on a uniform grid (:class:`Road`: heights, interpolation, ``to_csv``) and a grid's size.

:mod:`mjsusp.model.road` makes the roads a run names and reads road files (docs/design.md, section 2).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from mjsusp.core import defaults
from mjsusp.core.errors import InputError, shown
from mjsusp.core.files import write_atomically

DEFAULT_SPACING = 0.05  # m, grid spacing of generated roads and of the heightfield
MAX_ROAD_LENGTH = defaults.MAX_ROAD_LENGTH  # m, of a generated road and of a road file's span
CSV_HEADER = ("x", "z")  # a road file's header


@dataclass(frozen=True, eq=False)
class Road:
    """A road profile on a uniform grid.

    Attributes
    ----------
    name : str
        What made it (``rough``, ``custom``, ``iso-C``, a file name).
    z : numpy.ndarray
        Heights, m, at ``x0 + i·spacing``.
    spacing : float
        Grid spacing, m.
    x0 : float
        Position of the first sample, m.
    seed : int or None
        Seed of a generated road.
    description : str
        One line saying what the road is, with its dimensions.
    enveloped : bool
        Whether the heights are already the road as the tire's point contact sees it, to be taken as they are
        (:func:`mjsusp.model.road_envelope.tire_envelope` makes such a road); False (the default): a run envelops
        the road by its wheels where they cannot follow it. True turns the envelope off for a road of one's own.
    """

    name: str
    z: np.ndarray
    spacing: float = DEFAULT_SPACING
    x0: float = 0.0
    seed: int | None = None
    description: str = ""
    enveloped: bool = False

    def __post_init__(self) -> None:
        z = np.asarray(self.z, dtype=float)
        if z.ndim != 1 or z.size < 2:
            raise InputError(f"road {self.name}: needs at least two height samples")
        if not np.all(np.isfinite(z)):
            raise InputError(f"road {self.name}: height is not finite at x = {self.x[np.argmax(~np.isfinite(z))]:g} m")
        if not (self.spacing > 0):
            raise InputError(f"road {self.name}: spacing must be positive, got {self.spacing!r}")
        z.flags.writeable = False
        object.__setattr__(self, "z", z)

    @property
    def x(self) -> np.ndarray:
        """Sample positions, m."""
        return self.x0 + self.spacing * np.arange(self.z.size)

    @property
    def x_end(self) -> float:
        """Position of the last sample, m."""
        return self.x0 + self.spacing * (self.z.size - 1)

    @property
    def length(self) -> float:
        """m."""
        return self.x_end - self.x0

    def height(self, x: np.ndarray | float) -> np.ndarray:
        """Road height at ``x`` (linear between samples: the heightfield's own interpolation along x), m."""
        x = np.asarray(x, dtype=float)
        if np.any(x < self.x0 - 1e-9) or np.any(x > self.x_end + 1e-9):
            raise InputError(f"road {self.name}: x outside {self.x0:g}..{self.x_end:g} m")
        return np.interp(x, self.x, self.z)

    def to_csv(self, path: str | Path) -> Path:
        """Write the road as an ``x,z`` CSV (m), atomically (a temporary file in the same folder, then a rename).

        Values are written with 17 significant digits, so :func:`load_road_csv` with the same spacing gives the
        same heights back. Returns the path written.
        """
        lines = [",".join(CSV_HEADER)]
        lines += [f"{x:.17g},{z:.17g}" for x, z in zip(self.x.tolist(), self.z.tolist())]
        write_atomically(path, "\n".join(lines) + "\n")  # never in place of a folder or a device
        return Path(path)


def grid_size(length: float, spacing: float) -> int:
    """Number of samples of a grid from 0 that reaches at least ``length`` m."""
    if not (math.isfinite(length) and length > 0):
        raise InputError(f"road length must be a positive number of metres, got {length!r}")
    if length > MAX_ROAD_LENGTH:
        raise InputError(f"road length {shown(length)} m is too long (at most {MAX_ROAD_LENGTH / 1e3:g} km)")
    if not (math.isfinite(spacing) and spacing > 0):
        raise InputError(f"road spacing must be a positive number of metres, got {spacing!r}")
    return int(math.ceil(length / spacing - 1e-9)) + 1
