"""What a design search covers (:class:`Settings`) and the searches the studies run: :data:`FULL` and :data:`QUICK`
(``mjsusp experiment pareto``), :data:`REPRODUCE` (report section 3h's own, :mod:`mjsusp.study.achievable`).

Plain values that import nothing, so that the study registry (:mod:`mjsusp.study.registry`) holds them and the
command line's parser stays light.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Settings:
    """What a search runs: ``designs`` searched designs per family at each cargo, on each road, ``duration`` s."""

    duration: float = 30.0
    cargos: tuple[float, ...] = (0.0, 9000.0, 18000.0)
    roads: tuple[str, ...] = ("iso-C", "rough")
    designs: int = 16
    families: tuple[str, ...] | None = None  # None: every family there is
    thesis: bool = True  # evaluate the shipped designs too
    dt: float = 0.001


FULL = Settings()
QUICK = Settings(duration=8.0, cargos=(0.0, 18000.0), designs=3)
#: The search reproduce runs when no rows of ``mjsusp experiment pareto`` are there: three cargos, both roads
REPRODUCE = Settings(duration=15.0, cargos=(0.0, 9000.0, 18000.0), designs=8)
