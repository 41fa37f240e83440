"""Small results kept on disk between commands, each under a key that hashes everything it depends on (the gains of
:mod:`mjsusp.design.gain_cache`, the Wk filter of :mod:`mjsusp.model.iso2631`), so that a command asks again without
loading the library that computed it.

The folder is ``$MJSUSP_CACHE`` (default ``$XDG_CACHE_HOME/mjsusp``, else ``~/.cache/mjsusp``). An entry is a JSON
file written whole or not at all; one that cannot be read is None to the reader (which checks what it reads and
computes it again), and a folder that cannot be written is skipped quietly.
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from mjsusp.core.errors import InputError
from mjsusp.core.files import write_atomically


def cache_dir() -> Path:
    """Where the cached results lie."""
    if os.environ.get("MJSUSP_CACHE"):
        return Path(os.environ["MJSUSP_CACHE"])
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "mjsusp"


def entry_key(package: Path, sources: Iterable[str], *parts: str) -> str:
    """A key: the SHA-256 (hex) of ``parts`` and of the files ``sources`` (paths relative to ``package``)."""
    digest = hashlib.sha256()
    for part in parts:
        digest.update(part.encode())
    for name in sources:
        digest.update((package / name).read_bytes())
    return digest.hexdigest()


def entry_path(kind: str, key: str) -> Path:
    """The file of the entry ``key`` of ``kind`` (``gains``, ``wk``)."""
    return cache_dir() / f"{kind}-{key}.json"


def read_entry(kind: str, key: str) -> Any:
    """The JSON value kept under ``key``, or None where there is none or it cannot be read."""
    try:
        return json.loads(entry_path(kind, key).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None


def keep_entry(kind: str, key: str, value: Any) -> None:
    """Keep ``value`` (JSON: floats keep every digit) under ``key``; give up quietly where the folder is not
    writable."""
    path = entry_path(kind, key)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        write_atomically(path, json.dumps(value))
    except (OSError, InputError):  # not writable, or not a regular file: the cache is skipped
        return
