"""numba's disk cache for the package's compiled code, made stale by a change to any module that code could read.

numba keys each cached function on its own source file alone, so that a compiled loop kept from before a change to
a function it calls in another module (a force law, a law's step) or to a constant it read from one would be
loaded as it was: a silent wrong answer after an edit or a checkout. Here each cached function of the package is
stamped with every module of the layers that compiled code lives in or reads (``WATCHED_LAYERS``: the layers
below the studies, which import-linter keeps from importing upward): their paths, modification times and sizes.
A change to any of them makes every cached function of the package compile again on its next first use (once,
~15 s), as after an install. numba's own locators keep their places (``NUMBA_CACHE_DIR`` or the source's
``__pycache__``); only the stamp is wider. Functions outside the package keep numba's own stamp.

Every module that compiles with ``cache=True`` imports this one before its first decorator
(``tests/test_numba_cache.py`` holds them to it).
"""

from __future__ import annotations

import functools
from pathlib import Path
from typing import Any

from numba.core import caching

# numba 0.61-0.6x name them with a leading underscore, later ones without
_CACHE_IMPL = getattr(caching, "CacheImpl", None) or caching._CacheImpl
_USER_PROVIDED = getattr(caching, "UserProvidedCacheLocator", None) or caching._UserProvidedCacheLocator
_IN_TREE = getattr(caching, "InTreeCacheLocator", None) or caching._InTreeCacheLocator

PACKAGE = Path(__file__).resolve().parents[1]
#: The package's layers whose modules compiled code is made of or reads (docs/design.md, section 2)
WATCHED_LAYERS = ("core", "model", "design", "laws", "sim")
#: The folders whose modules stamp the package's compiled code: the package's watched layers (a test adds its own)
WATCHED: list[Path] = [PACKAGE / layer for layer in WATCHED_LAYERS]


@functools.lru_cache(maxsize=4)
def _stamp(folders: tuple[Path, ...]) -> tuple:
    modules = sorted(path for folder in folders for path in folder.rglob("*.py"))
    modules.append(PACKAGE / "__init__.py")  # the version
    stats = [path.stat() for path in modules]
    return tuple((str(path), stat.st_mtime_ns, stat.st_size) for path, stat in zip(modules, stats))


def source_stamp() -> tuple:
    """Each watched module's path, modification time (ns) and size, as a cached function's index stores them."""
    return _stamp(tuple(WATCHED))


def watches(path: str) -> bool:
    """Whether the source file ``path`` is one of the watched modules."""
    return _watches(path, tuple(WATCHED))


@functools.lru_cache(maxsize=256)
def _watches(path: str, folders: tuple[Path, ...]) -> bool:
    source = Path(path).resolve()  # once a file: every decorator of a module asks
    return any(source.is_relative_to(folder) for folder in folders)


class _WatchedStamp:
    """A numba cache locator's stamp widened to every watched module, for the watched modules' functions alone."""

    def get_source_stamp(self) -> Any:
        return source_stamp()

    @classmethod
    def from_function(cls, py_func: Any, py_file: str) -> Any:
        if not watches(py_file):
            return None
        return super().from_function(py_func, py_file)  # type: ignore[misc]


class WatchedUserProvidedCacheLocator(_WatchedStamp, _USER_PROVIDED):
    """numba's ``NUMBA_CACHE_DIR`` locator with the watched stamp."""


class WatchedInTreeCacheLocator(_WatchedStamp, _IN_TREE):
    """numba's ``__pycache__`` locator with the watched stamp."""


def install() -> None:
    """Put the watched locators first in numba's list (numba tries each in turn; an explicit
    ``NUMBA_CACHE_LOCATOR_CLASSES`` still overrides the list)."""
    classes = _CACHE_IMPL._locator_classes
    for locator in (WatchedInTreeCacheLocator, WatchedUserProvidedCacheLocator):
        if locator not in classes:
            classes.insert(0, locator)


install()
