"""Road profiles: height along the road, sampled on a uniform grid (the heightfield's grid).

Coordinates: ``x`` is metres along the road; the truck starts with its rear wheel at the road's first sample
and its front wheel one wheelbase ahead, so a run of ``duration`` s at ``speed`` m/s needs a road of at least
``speed·duration + wheelbase`` m. Heights are metres, z up.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

DEFAULT_SPACING = 0.05  # m, grid spacing of generated roads and of the heightfield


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
    """

    name: str
    z: np.ndarray
    spacing: float = DEFAULT_SPACING
    x0: float = 0.0
    seed: int | None = None
    description: str = ""

    def __post_init__(self) -> None:
        z = np.asarray(self.z, dtype=float)
        if z.ndim != 1 or z.size < 2:
            raise ValueError(f"road {self.name}: needs at least two height samples")
        if not np.all(np.isfinite(z)):
            raise ValueError(f"road {self.name}: height is not finite at x = {self.x[np.argmax(~np.isfinite(z))]:g} m")
        if not (self.spacing > 0):
            raise ValueError(f"road {self.name}: spacing must be positive, got {self.spacing!r}")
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
            raise ValueError(f"road {self.name}: x outside {self.x0:g}..{self.x_end:g} m")
        return np.interp(x, self.x, self.z)
