"""mjsusp: active suspension of a heavy truck in MuJoCo, LQR design from the linear model, energy analysis.

The names below load on first use, so that ``import mjsusp`` (and the command line's start) stays light.
"""

from __future__ import annotations

import importlib
from typing import Any

__version__ = "0.6.0"

_LAZY = {
    "Gains": "mjsusp.design.lqr",
    "design_gains": "mjsusp.design.lqr",
    "LoadedTruck": "mjsusp.model.vehicle",
    "Vehicle": "mjsusp.model.vehicle",
    "load_vehicle": "mjsusp.model.vehicle",
}
__all__ = ["Gains", "LoadedTruck", "Vehicle", "design_gains", "load_vehicle", "__version__"]


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'mjsusp' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))
