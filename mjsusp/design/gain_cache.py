"""Gains kept on disk, so that ``mjsusp gains`` answers a question it has answered before without loading
python-control (whose import alone takes ~1.1 s: scipy.signal, scipy.stats, matplotlib).

The gains themselves always come from :func:`mjsusp.design.lqr.design_gains` (python-control's ``lqr``); this module
only remembers them. The key covers everything a gain depends on: the package version, the source of the modules
that compute gains, the approach, weights, design cargo and variant, and every number of the vehicle. The cache
lives in ``$MJSUSP_CACHE`` (default ``$XDG_CACHE_HOME/mjsusp``, else ``~/.cache/mjsusp``); a cache that cannot
be read or written is skipped, never trusted: the gains are then computed.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
from pathlib import Path
from typing import Any

from mjsusp import __version__
from mjsusp.core.errors import InputError
from mjsusp.core.files import write_atomically
from mjsusp.model.vehicle import Vehicle

#: The modules the gains depend on, relative to the package: a change to any of them is a new key. The driving
#: plant's matrices take the complex model's drag and rolling resistance (model/driving.py, model/force_laws.py).
SOURCES = (
    "design/lqr.py",
    "design/linear.py",
    "design/weights.py",
    "design/errata.py",
    "model/vehicle.py",
    "model/driving.py",
    "model/force_laws.py",
    "design/gain_cache.py",
)


def cache_dir() -> Path:
    """Where the cached gains lie."""
    if os.environ.get("MJSUSP_CACHE"):
        return Path(os.environ["MJSUSP_CACHE"])
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "mjsusp"


def gains_key(
    approach: str,
    weights: str,
    cargo: float,
    variant: str,
    vehicle: Vehicle | None,
    plant: str = "standard",
    integral: bool = False,
) -> str:
    """A hash of everything the gains depend on."""
    package = Path(__file__).resolve().parent.parent  # mjsusp/
    digest = hashlib.sha256(__version__.encode())
    for name in SOURCES:
        digest.update((package / name).read_bytes())
    question = [approach, weights, float(cargo), variant, dataclasses.asdict(vehicle or Vehicle()), plant, integral]
    digest.update(json.dumps(question, sort_keys=True, default=list).encode())
    return digest.hexdigest()


def cached_gains(
    approach: str,
    weights: str,
    cargo: float,
    variant: str,
    vehicle: Vehicle | None,
    plant: str = "standard",
    integral: bool = False,
) -> dict[str, Any]:
    """The ``mjsusp gains --json`` record, from the cache or else computed (and then kept).

    Parameters
    ----------
    approach, weights, cargo, variant, vehicle, plant, integral
        As :func:`mjsusp.design.lqr.design_gains` takes them (cargo in kg; ``vehicle`` None for the thesis's truck).
    """
    key = gains_key(approach, weights, cargo, variant, vehicle, plant, integral)
    path = cache_dir() / f"gains-{key}.json"
    try:
        record = json.loads(path.read_text(encoding="utf-8"))
        if isinstance(record, dict) and {"front", "rear"} <= set(record):
            return record
    except (OSError, ValueError):
        pass
    from mjsusp.design.lqr import design_gains

    record = design_gains(approach, weights, cargo, variant, vehicle, plant=plant, integral=integral).as_dict()
    _keep(path, json.dumps(record))
    return record


def _keep(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` atomically; give up quietly where the cache folder is not writable."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        write_atomically(path, text)
    except (OSError, InputError):  # not writable, or not a regular file: the cache is skipped
        return
