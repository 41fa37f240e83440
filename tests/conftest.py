"""Shared test helpers."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from mjsusp.gl import choose_backend

choose_backend()  # MUJOCO_GL for off-screen rendering (EGL, else OSMesa), before any test module imports mujoco

DATA = Path(__file__).parent / "data"


def run_cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    """Run ``mjsusp`` as a user would, in a fresh interpreter."""
    return subprocess.run(
        [sys.executable, "-m", "mjsusp.cli", *args], capture_output=True, text=True, cwd=cwd, timeout=600
    )


@pytest.fixture
def cli():
    return run_cli
