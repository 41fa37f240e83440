"""numba's cache for the package's compiled code is made stale by a change to any module that code could read
(mjsusp/model/numba_cache.py): a function kept from before an edit of a function it calls in another module is
compiled again, not loaded as it was."""

from __future__ import annotations

import importlib
import os
import pkgutil
import subprocess
import sys

import pytest
from numba.core.dispatcher import Dispatcher

import mjsusp
from mjsusp.model import numba_cache

CALLEE = "from numba import njit\n\n\n@njit(cache=True)\ndef value():\n    return {value}\n"
CALLER = (
    "from numba import njit\n\nfrom callee import value\n\n\n@njit(cache=True)\ndef total():\n"
    "    return value() + 1.0\n"
)


def _total(folder, watched: bool) -> float:
    """``caller.total()`` in a fresh interpreter (its cache beside it in ``folder``), the folder watched or not."""
    watch = f"numba_cache.WATCHED.append(Path(r'{folder}'))\n" if watched else ""
    script = (
        f"import sys\nfrom pathlib import Path\nsys.path.insert(0, r'{folder}')\n"
        f"from mjsusp.model import numba_cache\n{watch}import caller\nprint(caller.total())\n"
    )
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=env, timeout=300)
    assert result.returncode == 0, result.stderr
    return float(result.stdout.split()[-1])


@pytest.mark.parametrize("watched", [True, False])
def test_an_edit_of_a_called_module_compiles_the_caller_again_where_its_folder_is_watched(tmp_path, watched):
    """numba alone stamps the caller with its own file: after the callee's edit it loads the caller's old code
    (2.0 for 6.0); with the folder watched, every module there stamps it and the edit is seen."""
    (tmp_path / "callee.py").write_text(CALLEE.format(value=1.0))
    (tmp_path / "caller.py").write_text(CALLER)
    assert _total(tmp_path, watched) == 2.0
    callee = tmp_path / "callee.py"
    callee.write_text(CALLEE.format(value=5.0))
    later = callee.stat().st_mtime_ns + 2_000_000_000
    os.utime(callee, ns=(later, later))
    assert _total(tmp_path, watched) == (6.0 if watched else 2.0)


def _modules() -> list:
    """Every module of the watched layers, imported."""
    modules = []
    for layer in numba_cache.WATCHED_LAYERS:
        package = importlib.import_module(f"mjsusp.{layer}")
        modules.append(package)
        for info in pkgutil.iter_modules(package.__path__, f"mjsusp.{layer}."):
            modules.append(importlib.import_module(info.name))
    return modules


def test_every_cached_function_of_the_package_is_stamped_with_every_watched_module():
    cached = []
    for module in _modules():
        for value in vars(module).values():
            if isinstance(value, Dispatcher) and value.py_func.__module__ == module.__name__:
                cache = getattr(value, "_cache", None)
                locator = getattr(getattr(cache, "_impl", None), "_locator", None)
                if locator is not None:
                    cached.append((module.__name__, value.py_func.__name__, locator))
    assert len(cached) > 40 and len({name for name, _, _ in cached}) >= 12
    unstamped = [f"{m}.{f}" for m, f, locator in cached if not isinstance(locator, numba_cache._WatchedStamp)]
    assert unstamped == []
    assert cached[0][2].get_source_stamp() == numba_cache.source_stamp()
    from mjsusp.laws import registry

    for family in registry.FAMILIES[:4]:  # the shipped families' entry points, compiled as cfuncs
        assert isinstance(family.compiled_entry._cache._impl._locator, numba_cache._WatchedStamp)


def test_the_stamp_names_every_module_of_the_watched_layers_and_the_version():
    paths = [path for path, _, _ in numba_cache.source_stamp()]
    root = os.path.dirname(mjsusp.__file__)
    assert os.path.join(root, "__init__.py") in paths and os.path.join(root, "sim", "kernel.py") in paths
    assert not any(os.sep + "study" + os.sep in path or os.sep + "app" + os.sep in path for path in paths)
    assert numba_cache.watches(os.path.join(root, "model", "force_laws.py"))
    assert not numba_cache.watches(os.path.join(root, "study", "sweep.py"))
