"""Where the package's data folders are: ``assets/`` (MJCF) and ``controllers/`` (controller TOML files).

In an installed wheel they lie inside the package (``mjsusp/assets``, ``mjsusp/controllers``: pyproject's hatch
``force-include``); in a source checkout they lie beside the package, at the repository root.
"""

from __future__ import annotations

from pathlib import Path

PACKAGE_DIR = Path(__file__).resolve().parent.parent  # mjsusp/, above this module's layer


def data_dir(name: str) -> Path:
    """The package's data folder ``name``, inside the installed package or else at the checkout's root.

    Parameters
    ----------
    name : str
        Folder name, e.g. ``"assets"`` or ``"controllers"``.

    Raises
    ------
    FileNotFoundError
        When neither place holds the folder.
    """
    candidates = (PACKAGE_DIR / name, PACKAGE_DIR.parent / name)
    for candidate in candidates:
        if candidate.is_dir():
            return candidate
    looked = ", ".join(str(c) for c in candidates)
    raise FileNotFoundError(f"mjsusp data folder {name!r} not found (looked in {looked})")


def assets_dir() -> Path:
    """The ``assets/`` folder (``assets/mjcf/scene.xml`` and ``truck.xml``)."""
    return data_dir("assets")


def controllers_dir() -> Path:
    """The ``controllers/`` folder (one TOML file a controller design)."""
    return data_dir("controllers")
