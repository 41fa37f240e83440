"""Road profiles: height along the road, sampled on a uniform grid (the heightfield's grid).

Coordinates: ``x`` is metres along the road; the truck starts with its rear wheel at the road's first sample
and its front wheel one wheelbase ahead, so a run of ``duration`` s at ``speed`` m/s needs a road of at least
``speed·duration + wheelbase`` m. Heights are metres, z up.

Roads (``make_road`` specs)
---------------------------
Each is an entry of the road registry, :data:`mjsusp.model.road_registry.ROADS` (its names, its line in
``--help``, its maker); the generated ones are made in :mod:`mjsusp.model.road_profiles`, files read in
:mod:`mjsusp.model.road_file`.

``rough``
    The thesis's "rough terrain with Gaussian noise" (§4.2.7.1). The thesis gives neither amplitude nor
    bandwidth; this package uses band-limited white Gaussian noise: white Gaussian noise, ideal (brick-wall,
    zero-phase) low-pass filtered in space at ``ROUGH_CUTOFF`` = 1 cycle/m (wavelengths ≥ 1 m, i.e. up to
    20 Hz at 20 m/s, above both wheel-hop modes at 13.6 and 16.1 Hz), with zero mean and an RMS height of
    ``ROUGH_RMS`` = 3.8 mm. Its one-sided PSD is flat, ``ROUGH_RMS² / ROUGH_CUTOFF`` m³, from 0 to 1 cycle/m
    and zero above. The RMS was calibrated with the linear passive half car (``scripts/calibrate_rough_road.py``:
    eqs 6-19…6-22, rear wheel delayed by wheelbase/speed) so that the empty truck at 20 m/s sees about
    1.5 m/s² RMS heave acceleration of the CG; measured over 180 s, mean of seeds 0…4: 1.51 m/s² at
    cargo 0 (Ms 7257.4 kg) and 0.42 m/s² at 18 000 kg cargo (Ms 25 257.4 kg, J 55 698.84 kg m², a 3.0939 m).
``custom``
    The thesis's combined profile (§4.2.7.2); dimensions in :class:`CustomLayout`, positions from
    :func:`custom_events`. With the defaults (x of the road, m):

    ======================  ===============  =================================================================
    event                   x, m             shape
    ======================  ===============  =================================================================
    lead-in (flat)          0 … 400          the front wheel (3.73 m ahead of x = 0) reaches 400 m after 19.8 s
                                             at 20 m/s
    ``single_bump``         400 … 403        one raised-cosine bump, 0.1 m high, 3 m long
    flat                    403 … 503        100 m
    ``double_bump``         503 … 516        two bumps, starts 10 m apart (7 m flat between them)
    flat                    516 … 616
    ``triple_bump``         616 … 639        three bumps, starts 10 m apart
    flat                    639 … 739
    ``ramp``                739 … 1339       parabolic vertical curve 739…789 (grade 0 → 7 %), constant 7 %
                                             grade 789…1289 (500 m), parabolic curve 1289…1339 (7 % → 0);
                                             rises 38.5 m; the road stays level at the top
    flat (level top)        1339 … 1439
    ``rough``               1439 … 2239      "symmetric noise": 400 m of the rough road's noise (same RMS and
                                             cutoff, zero mean, tapered in and out over 10 m) followed by its
                                             mirror image (the same 400 m backwards), added to the top level
    run-out (flat)          2239 … 2400      and further if the run needs a longer road
    ======================  ===============  =================================================================

    A vertical curve of 50 m at 20 m/s gives 0.56 m/s² of vertical acceleration (v²·0.07/50).
``iso-A`` … ``iso-H``
    ISO 8608 roads: displacement PSD Gd(n) = Gd(n0)·(n/n0)⁻², n0 = 0.1 cycles/m, Gd(n0) the class's geometric
    mean (``ISO_8608_GD``), by spectral synthesis (a sum of cosines with the PSD's amplitudes and uniformly
    random phases) over ISO 8608's band, 0.011 … 2.83 cycles/m, its top raised to 3 cycles/m (``ISO_BAND``).
    Shorter wavelengths are left out: the tire's contact patch (~0.3 m) filters them, and at 20 m/s they reach
    60 Hz and beyond, which a 1 ms step resolves with only a few steps a period.
a path to a ``.csv`` file
    Header ``x,z``, x strictly increasing; resampled linearly to the grid (:func:`load_road_csv`).

Every generated road starts at height 0 with zero slope: its noise is multiplied by a raised-cosine window over
the first ``TAPER_LENGTH`` = 10 m, so a truck at static equilibrium at x = 0 gets no step. A seed of ``None``
means seed 0, so that every run is reproducible; the same seed gives the same road, bit for bit.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from mjsusp.model.road_file import (  # noqa: F401 (the road files' names stay importable from here)
    MAX_ROAD_FILE_BYTES,
    MAX_ROAD_HEIGHT,
    MAX_ROAD_POINTS,
    load_road_csv,
)
from mjsusp.model.road_grid import (  # noqa: F401 (the grid's names stay importable from here)
    CSV_HEADER,
    DEFAULT_SPACING,
    MAX_ROAD_LENGTH,
    Road,
    grid_size,
)
from mjsusp.model.road_profiles import (  # noqa: F401 (the generated roads' names stay importable from here)
    CUSTOM_MIN_LENGTH,
    ISO_8608_GD,
    ISO_8608_N0,
    ISO_BAND,
    ROUGH_CUTOFF,
    ROUGH_RMS,
    SINES,
    TAPER_LENGTH,
    CustomLayout,
    custom_events,
    custom_road,
    flat_road,
    iso8608_psd,
    iso_road,
    rough_road,
    sines_road,
)
from mjsusp.model.road_registry import ROAD_SPECS, ROADS, road_kind  # noqa: F401 (the registry, importable here)

# ----------------------------------------------------------------------------------------------- dispatch


def make_road(spec: str | Path, length: float, seed: int | None = None, spacing: float = DEFAULT_SPACING) -> Road:
    """The road a run asks for, made by its kind in the registry (:data:`mjsusp.model.road_registry.ROADS`).

    Parameters
    ----------
    spec : str or Path
        ``rough``, ``custom``, ``sines``, ``flat``, ``iso-A`` … ``iso-H`` (upper-case class letter), or a path to a
        ``.csv`` file.
    length : float
        Length the run needs, m (speed × duration + wheelbase). Generated roads are that long, rounded up to
        the grid (the custom road at least 2400 m); a file must be at least that long.
    seed : int or None
        Seed of a generated road; ``None`` means 0 (reproducible). Ignored for a file.
    spacing : float
        Grid spacing, m.

    Raises
    ------
    ValueError
        An unknown spec (the message lists the valid ones), a bad file, or a file shorter than ``length``.
    """
    return road_kind(spec).make(str(spec), length, seed, spacing)


def check_road_spec(spec: str | Path) -> None:
    """Raise InputError unless ``spec`` names a road :func:`make_road` makes or a ``.csv`` file (not read here)."""
    road_kind(spec)


def welch_psd(road: Road, nperseg: int = 4096) -> tuple[np.ndarray, np.ndarray]:
    """One-sided displacement PSD of ``road`` by Welch's method (Hann window, 50 % overlap).

    Returns
    -------
    n : numpy.ndarray
        Spatial frequency, cycles/m.
    psd : numpy.ndarray
        One-sided PSD, m³ (m² per cycle/m).
    """
    import scipy.signal  # on first use: its import takes ~1.5 s

    n, psd = scipy.signal.welch(road.z, fs=1.0 / road.spacing, nperseg=min(nperseg, road.z.size))
    return n, psd
