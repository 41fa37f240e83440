"""The law families, one entry each (as dm_control's suite lists its tasks): a design file's ``approach`` names its
family, and the engine runs each truck's through the family's compiled step (:mod:`mjsusp.laws.family`).

A new family is a module of :mod:`mjsusp.laws` with a ``FAMILY`` and one entry in :data:`FAMILIES`; a script or a
test adds one of its own with :func:`register` (docs/design.md, "Adding a control law").
"""

from __future__ import annotations

from collections.abc import Collection

import numpy as np

from mjsusp.laws import lqr, mpc, passive, skyhook
from mjsusp.laws.family import LawFamily

#: The shipped families, in the order the engine numbers them.
FAMILIES: list[LawFamily] = [passive.FAMILY, lqr.FAMILY, skyhook.FAMILY, mpc.FAMILY]


def register(family: LawFamily) -> LawFamily:
    """Add ``family`` (its approaches must be new) and return it; registering the same family again does nothing."""
    if family in FAMILIES:
        return family
    taken = {approach for known in FAMILIES for approach in known.approaches}
    clash = sorted(taken & set(family.approaches))
    if clash:
        raise ValueError(f"approach {clash[0]!r} is already a family's ({family_for(clash[0]).name})")
    FAMILIES.append(family)
    return family


def approaches() -> tuple[str, ...]:
    """Every design-file ``approach`` some family takes."""
    return tuple(approach for family in FAMILIES for approach in family.approaches)


def family_for(approach: str) -> LawFamily:
    """The family whose designs have ``approach`` (ValueError for none)."""
    for family in FAMILIES:
        if approach in family.approaches:
            return family
    raise ValueError(f"no law family takes approach {approach!r}; known: {', '.join(approaches())}")


def file_keys() -> set[str]:
    """Every design-file key some family reads."""
    return {key for family in FAMILIES for key in family.keys}


def entries(used: Collection[LawFamily] | None = None) -> np.ndarray:
    """The addresses of the families' entry points (int64), in :data:`FAMILIES`' order: what the loops call each
    truck's family through (:func:`mjsusp.laws.family.apply_law`). Only the ``used`` families' (default: all) are
    compiled; the others' are 0, which no truck of the batch calls."""
    return np.array([family.address if used is None or family in used else 0 for family in FAMILIES], dtype=np.int64)


def index_of(family: LawFamily) -> int:
    """``family``'s place in :func:`entries`."""
    return FAMILIES.index(family)
