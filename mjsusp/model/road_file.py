"""Road files: an ``x,z`` CSV (m) read, checked line by line and resampled to the road grid
(:func:`load_road_csv`), within the bounds on a file's size, rows and heights.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from mjsusp.core import defaults
from mjsusp.core.errors import InputError, shown
from mjsusp.core.files import read_input_text
from mjsusp.core.parse import PLAIN_NUMBER
from mjsusp.model.road_grid import CSV_HEADER, DEFAULT_SPACING, MAX_ROAD_LENGTH, Road

# Bounds on a road file (the reasons beside the values in mjsusp.core.defaults, where --help reads them).
MAX_ROAD_POINTS = defaults.MAX_ROAD_POINTS  # data rows of a road file
MAX_ROAD_FILE_BYTES = 64 * MAX_ROAD_POINTS  # a road file's size: 64 bytes a row (``Road.to_csv`` writes ~40)
MAX_ROAD_HEIGHT = 10_000.0  # m: |z| of a road file (the heightfield's float32 heights keep ~1 mm over it)


def load_road_csv(path: str | Path, spacing: float = DEFAULT_SPACING) -> Road:
    """Read an ``x,z`` CSV road file (m) and resample it linearly to a uniform grid.

    Parameters
    ----------
    path : str or Path
        The file: header ``x,z``, then one ``x,z`` row a line, x strictly increasing, at least two rows.
    spacing : float
        Grid spacing, m. The grid starts at the first x and ends at or before the last x.

    Raises
    ------
    ValueError
        With a one-line message naming the file and the bad line or x.
    """
    path = Path(path)
    x, z = _read_xz(path)
    span = x[-1] - x[0]
    if span > MAX_ROAD_LENGTH:
        raise InputError(
            f"road file {path}: spans {shown(span)} m (x {shown(x[0])}..{shown(x[-1])} m), more than a road may: "
            f"{MAX_ROAD_LENGTH / 1e3:g} km"
        )
    if abs(x[0]) > MAX_ROAD_LENGTH:
        raise InputError(
            f"road file {path}: starts at x = {shown(x[0])} m, beyond ±{MAX_ROAD_LENGTH / 1e3:g} km (the grid would "
            "lose its precision)"
        )
    n = int(math.floor(span / spacing + 1e-9)) + 1
    if n < 2:
        raise InputError(f"road file {path}: spans {x[-1] - x[0]:g} m, less than one grid spacing of {spacing:g} m")
    grid = x[0] + spacing * np.arange(n)
    description = f"road file {path.name}: {x.size} points, x {x[0]:g}..{x[-1]:g} m, resampled every {spacing:g} m"
    return Road(path.name, np.interp(grid, x, z), spacing, float(x[0]), None, description)


def _read_xz(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """The validated x and z columns of a road file, m."""
    try:
        size = path.stat().st_size
        if size > MAX_ROAD_FILE_BYTES:
            raise InputError(
                f"road file {path} is {size / 2**20:.4g} MiB, more than a road file may be "
                f"({MAX_ROAD_FILE_BYTES / 2**20:g} MiB: {MAX_ROAD_POINTS:,} rows)"
            )
        text = read_input_text(path, "road file", MAX_ROAD_FILE_BYTES, "utf-8-sig")
    except FileNotFoundError:
        raise InputError(f"road file {path} does not exist") from None
    except UnicodeDecodeError as error:
        raise InputError(f"road file {path} is not UTF-8 text (byte {error.start}: {error.reason})") from None
    except OSError as error:
        raise InputError(f"road file {path} cannot be read: {error.strerror or error}") from None
    lines = text.splitlines()
    if len(lines) - 1 > MAX_ROAD_POINTS and sum(1 for line in lines[1:] if line.strip()) > MAX_ROAD_POINTS:
        raise InputError(f"road file {path} has more than {MAX_ROAD_POINTS:,} data rows, the most a road file may have")
    header = tuple(cell.strip() for cell in lines[0].split(",")) if lines else ()
    if header != CSV_HEADER:
        raise InputError(f"road file {path} line 1: header must be 'x,z', got {lines[0] if lines else ''!r}")
    xs: list[float] = []
    zs: list[float] = []
    for number, line in enumerate(lines[1:], start=2):
        if not line.strip():
            continue
        x, z = _parse_row(path, number, line)
        if xs and not x > xs[-1]:
            raise InputError(
                f"road file {path} line {number}: x = {x:g} m is not greater than the previous x = {xs[-1]:g} m "
                "(x must be strictly increasing)"
            )
        xs.append(x)
        zs.append(z)
    if len(xs) < 2:
        raise InputError(f"road file {path}: has {len(xs)} data rows, needs at least 2")
    return np.array(xs), np.array(zs)


def _parse_row(path: Path, number: int, line: str) -> tuple[float, float]:
    """x and z of one data line, m, both finite."""
    cells = [cell.strip() for cell in line.split(",")]
    if len(cells) != 2:
        raise InputError(f"road file {path} line {number}: expected 2 values 'x,z', got {len(cells)}: {line.strip()!r}")
    values = []
    for name, cell in zip(CSV_HEADER, cells):
        if not PLAIN_NUMBER.fullmatch(cell):  # float() would also take '1_0' (10), '١٠' and the like
            raise InputError(f"road file {path} line {number}: {name} = {cell!r} is not a number")
        values.append(float(cell))
    x, z = values
    if not math.isfinite(x):
        raise InputError(f"road file {path} line {number}: x is {x} (not finite)")
    if not math.isfinite(z):
        raise InputError(f"road file {path} line {number}: z is {z} at x = {x:g} m (not finite)")
    if abs(z) > MAX_ROAD_HEIGHT:
        raise InputError(
            f"road file {path} line {number}: z = {shown(z)} m is beyond ±{MAX_ROAD_HEIGHT / 1e3:g} km at x = {x:g} m"
        )
    return x, z
