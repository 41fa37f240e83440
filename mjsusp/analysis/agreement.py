"""One comparison of the MuJoCo truck against a reference (:class:`Check`) and the error measure most take
(:func:`nrmse`): what :mod:`mjsusp.analysis.validate` and :mod:`mjsusp.analysis.validate_levelled` report."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Check:
    """One comparison: ``error`` against ``bound`` (both fractions unless the kind says otherwise)."""

    kind: str
    case: str
    quantity: str
    error: float
    bound: float
    mujoco: float = math.nan
    reference: float = math.nan

    @property
    def passed(self) -> bool:
        return bool(abs(self.error) <= self.bound)


def nrmse(measured: np.ndarray, reference: np.ndarray) -> float:
    """RMS(measured − reference) / RMS(reference); NaN when the reference is zero."""
    scale = math.sqrt(float(np.mean(reference**2)))
    return math.sqrt(float(np.mean((measured - reference) ** 2))) / scale if scale > 0 else math.nan
