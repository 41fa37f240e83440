"""A chunk of a run's per-step snapshots, as the engine hands it to the recorders and the ledgers."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from mjsusp.sim.prepare import PreparedRun


@dataclass
class Chunk:
    """Snapshots ``start`` … ``start + n`` of one run (n + 1 rows; the first is the previous chunk's last).

    ``sensordata`` (n + 1, ...) is the state at each step's start with its accelerations and actuator forces: at
    constant speed each row is the step's ``sensordata`` and then its ``qacc`` (``nsensordata + nv`` columns), in
    the complex model a row of :data:`mjsusp.model.driving.COLUMNS`; steps ``start`` … ``start + n − 1`` lie between
    them. ``columns`` are the trace's quantities at every snapshot (:func:`snapshot_columns`). ``damping`` (n + 1,
    2) is a semi-active run's damper coefficients (front, rear; N·s/m) over each snapshot's step, None for the
    others.
    """

    start: int
    sensordata: np.ndarray
    columns: dict[str, np.ndarray] = field(default_factory=dict)
    damping: np.ndarray | None = None

    @property
    def size(self) -> int:
        """Number of snapshots (steps + 1)."""
        return self.sensordata.shape[0]


class ChunkRecorder(Protocol):
    """Receives every chunk of a run's physics steps."""

    def record(self, run: PreparedRun, chunk: Chunk) -> None:
        """Take one chunk (its ``columns`` are filled in)."""
