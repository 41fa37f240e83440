"""The roads the package generates: rough, custom, ISO 8608, sines and flat (described in :mod:`mjsusp.model.road`).

Each is a :class:`~mjsusp.model.road_grid.Road` starting at x = 0 and at height 0 with zero slope; the same seed gives
the same road, bit for bit.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from mjsusp.core.errors import InputError
from mjsusp.model.iso8608 import ISO_8608_GD, ISO_8608_N0
from mjsusp.model.road_grid import DEFAULT_SPACING, Road, grid_size

ROUGH_RMS = 0.0038  # m, RMS height of the rough road's noise (calibrated: ~1.5 m/s² heave, empty, 20 m/s)
ROUGH_CUTOFF = 1.0  # cycles/m, cutoff wavenumber of the rough road's low-pass (wavelengths ≥ 1 m)
TAPER_LENGTH = 10.0  # m, length of the raised-cosine window that starts (and ends) noise at height 0
CUSTOM_MIN_LENGTH = 2400.0  # m, shortest custom road (120 s at 20 m/s)
ISO_BAND = (0.011, 3.0)  # cycles/m: ISO 8608's 0.011…2.83, the top raised to 3 (see iso_road)


# ---------------------------------------------------------------------------------------- shared helpers


def _taper(z: np.ndarray, spacing: float, length: float = TAPER_LENGTH, end: bool = False) -> np.ndarray:
    """``z`` with a raised-cosine window over its first (and, with ``end``, its last) ``length`` m.

    The window ½(1 − cos(π·s/length)) is 0 with zero slope at s = 0 and 1 with zero slope at s = length, so
    the tapered profile starts (ends) at height 0 with zero slope.
    """
    s = spacing * np.arange(z.size)
    window = _raised_cosine_ramp(s, length)
    if end:
        window = window * _raised_cosine_ramp(s[-1] - s, length)
    return z * window


def _raised_cosine_ramp(s: np.ndarray, length: float) -> np.ndarray:
    """0 at s ≤ 0, ½(1 − cos(π·s/length)) between, 1 at s ≥ length."""
    return 0.5 * (1.0 - np.cos(np.pi * np.clip(s / length, 0.0, 1.0)))


def _spectral_profile(
    n_samples: int,
    spacing: float,
    psd: Callable[[np.ndarray], np.ndarray],
    rng: np.random.Generator,
    gaussian: bool,
) -> np.ndarray:
    """A zero-mean profile, m, with one-sided PSD ``psd(n)`` (m³, n in cycles/m), by inverse FFT.

    The profile is Σ A_k·cos(2π·n_k·x + φ_k) on the FFT grid n_k = k/(N·spacing), 0 < n_k < Nyquist, with
    A_k = √(2·psd(n_k)·Δn). With ``gaussian`` the complex amplitudes are complex-normal (the same as filtering
    white Gaussian noise: Rayleigh amplitudes, uniform phases), otherwise the amplitudes are exact and only the
    phases are random (uniform).
    """
    n = np.fft.rfftfreq(n_samples, spacing)
    band = (n > 0) & (n < 0.5 / spacing)
    amplitude = np.zeros(n.size)
    amplitude[band] = np.sqrt(2.0 * psd(n[band]) * (n[1] - n[0]))
    if gaussian:
        unit = (rng.standard_normal(n.size) + 1j * rng.standard_normal(n.size)) / math.sqrt(2.0)
    else:
        unit = np.exp(2j * np.pi * rng.random(n.size))
    return np.fft.irfft(0.5 * n_samples * amplitude * unit, n=n_samples)


def _band_limited_noise(
    n_samples: int,
    spacing: float,
    rng: np.random.Generator,
    rms: float = ROUGH_RMS,
    cutoff: float = ROUGH_CUTOFF,
) -> np.ndarray:
    """White Gaussian noise, ideal zero-phase low-pass at ``cutoff`` cycles/m, zero mean, RMS exactly ``rms`` m.

    The one-sided PSD is flat, rms²/cutoff m³, from 0 to ``cutoff`` cycles/m and zero above (the noise is
    scaled to the exact RMS over its ``n_samples`` samples of ``spacing`` m).
    """
    if not (rms >= 0 and math.isfinite(rms)):
        raise InputError(f"noise RMS must be a non-negative number of metres, got {rms!r}")
    if not (0 < cutoff < 0.5 / spacing):
        raise InputError(f"noise cutoff must lie in (0, {0.5 / spacing:g}) cycles/m (Nyquist), got {cutoff!r}")
    profile = _spectral_profile(n_samples, spacing, lambda n: (n <= cutoff).astype(float), rng, gaussian=True)
    norm = float(np.sqrt(np.mean(profile**2)))
    return profile * (rms / norm) if norm > 0 else profile


def _seed(seed: int | None) -> int:
    """The seed of a generated road: ``None`` means 0."""
    return 0 if seed is None else int(seed)


# -------------------------------------------------------------------------------------------- rough road


def rough_road(
    length: float,
    seed: int | None = 0,
    spacing: float = DEFAULT_SPACING,
    rms: float = ROUGH_RMS,
    cutoff: float = ROUGH_CUTOFF,
    taper: float = TAPER_LENGTH,
) -> Road:
    """The thesis's rough terrain (§4.2.7.1): band-limited white Gaussian noise.

    Parameters
    ----------
    length : float
        Road length, m (rounded up to the grid).
    seed : int or None
        Seed of ``numpy.random.default_rng``; ``None`` means 0.
    spacing : float
        Grid spacing, m.
    rms : float
        RMS height of the noise before the taper, m (default 3.8 mm: ~1.5 m/s² RMS heave acceleration of the
        empty passive truck at 20 m/s, 0.42 m/s² with 18 t of cargo).
    cutoff : float
        Cutoff wavenumber of the ideal zero-phase low-pass, cycles/m (default 1: wavelengths ≥ 1 m).
    taper : float
        Length of the raised-cosine window at the start, m: the road starts at height 0 with zero slope.
    """
    seed = _seed(seed)
    n = grid_size(length, spacing)
    z = _taper(_band_limited_noise(n, spacing, np.random.default_rng(seed), rms, cutoff), spacing, taper)
    description = (
        f"rough road: band-limited white Gaussian noise, RMS {rms * 1e3:g} mm, 0..{cutoff:g} cycles/m, "
        f"{(n - 1) * spacing:g} m, seed {seed}"
    )
    return Road("rough", z, spacing, 0.0, seed, description)


# ------------------------------------------------------------------------------------------- custom road


@dataclass(frozen=True)
class CustomLayout:
    """Dimensions of the custom road (thesis §4.2.7.2 gives only the ramp's 7 % over 500 m), m unless noted.

    Attributes
    ----------
    lead_in : float
        Flat road before the first bump, m.
    bump_height : float
        Height of each raised-cosine bump, m.
    bump_length : float
        Length of each bump along the road, m.
    bump_pitch : float
        Distance from the start of one bump of a group to the start of the next, m.
    gap : float
        Flat road between the end of one event and the start of the next, m.
    ramp_grade : float
        Grade of the ramp's constant-slope part (0.07 = 7 %).
    ramp_length : float
        Length of the constant-slope part, m.
    vertical_curve : float
        Length of each parabolic vertical curve (grade 0 → ramp_grade at the foot, back to 0 at the top), m.
    rough_half_length : float
        Length of the noise that, followed by its mirror image, makes the symmetric rough section, m.
    rough_rms : float
        RMS height of that noise, m.
    rough_cutoff : float
        Its cutoff wavenumber, cycles/m.
    """

    lead_in: float = 400.0
    bump_height: float = 0.1
    bump_length: float = 3.0
    bump_pitch: float = 10.0
    gap: float = 100.0
    ramp_grade: float = 0.07
    ramp_length: float = 500.0
    vertical_curve: float = 50.0
    rough_half_length: float = 400.0
    rough_rms: float = ROUGH_RMS
    rough_cutoff: float = ROUGH_CUTOFF

    @property
    def ramp_rise(self) -> float:
        """Height of the level road above the ramp, m."""
        return self.ramp_grade * (self.ramp_length + self.vertical_curve)


def custom_events(layout: CustomLayout = CustomLayout()) -> dict[str, tuple[float, float]]:
    """Where the custom road's events lie: name → (x_start, x_end), m of road x.

    Names: ``single_bump``, ``double_bump``, ``triple_bump`` (first bump's start to last bump's end), ``ramp``
    (foot of the lower vertical curve to the end of the upper one; constant grade from ``x_start +
    vertical_curve`` to ``x_end − vertical_curve``), ``rough`` (the symmetric noise section). Flat road of
    ``layout.gap`` m lies between events.
    """
    events: dict[str, tuple[float, float]] = {}
    start = layout.lead_in
    for name, count in (("single_bump", 1), ("double_bump", 2), ("triple_bump", 3)):
        end = start + (count - 1) * layout.bump_pitch + layout.bump_length
        events[name] = (start, end)
        start = end + layout.gap
    end = start + layout.ramp_length + 2.0 * layout.vertical_curve
    events["ramp"] = (start, end)
    start = end + layout.gap
    events["rough"] = (start, start + 2.0 * layout.rough_half_length)
    return events


def custom_road(
    length: float | None = None,
    seed: int | None = 0,
    spacing: float = DEFAULT_SPACING,
    layout: CustomLayout = CustomLayout(),
) -> Road:
    """The thesis's combined profile (§4.2.7.2): single, double and triple bump, a 7 % ramp, symmetric noise.

    Parameters
    ----------
    length : float or None
        Road length, m (rounded up to the grid); at least ``CUSTOM_MIN_LENGTH`` = 2400 m and at least the end
        of the rough section plus ``layout.gap``, whatever is asked; the extra is flat road at the top level.
    seed : int or None
        Seed of the rough section's noise (``numpy.random.default_rng``); ``None`` means 0.
    spacing : float
        Grid spacing, m.
    layout : CustomLayout
        Dimensions; the defaults and the event positions they give are in the module docstring.
    """
    seed = _seed(seed)
    events = custom_events(layout)
    shortest = max(CUSTOM_MIN_LENGTH, events["rough"][1] + layout.gap)
    n = grid_size(shortest if length is None else max(length, shortest), spacing)
    x = spacing * np.arange(n)
    z = _bumps(x, events, layout) + _ramp(x, events["ramp"][0], layout)
    z += _symmetric_noise(x, events["rough"][0], layout, spacing, np.random.default_rng(seed))
    description = (
        f"custom road: {layout.bump_height:g} m × {layout.bump_length:g} m raised-cosine bumps (1, 2, 3, "
        f"starts {layout.bump_pitch:g} m apart), {layout.ramp_grade:.0%} ramp over {layout.ramp_length:g} m with "
        f"{layout.vertical_curve:g} m vertical curves, symmetric noise RMS {layout.rough_rms * 1e3:g} mm over "
        f"{2 * layout.rough_half_length:g} m; {(n - 1) * spacing:g} m, seed {seed}"
    )
    return Road("custom", z, spacing, 0.0, seed, description)


def _bumps(x: np.ndarray, events: dict[str, tuple[float, float]], layout: CustomLayout) -> np.ndarray:
    """Heights of the bump groups at ``x``, m: raised cosines h/2·(1 − cos(2π·s/L)) for 0 ≤ s ≤ L."""
    z = np.zeros_like(x)
    for name, count in (("single_bump", 1), ("double_bump", 2), ("triple_bump", 3)):
        for i in range(count):
            s = (x - events[name][0] - i * layout.bump_pitch) / layout.bump_length
            inside = (s >= 0.0) & (s <= 1.0)
            z[inside] += 0.5 * layout.bump_height * (1.0 - np.cos(2.0 * np.pi * s[inside]))
    return z


def _ramp(x: np.ndarray, start: float, layout: CustomLayout) -> np.ndarray:
    """Heights of the ramp at ``x``, m: grade 0 → g over the curve length c (parabola), g over r, g → 0.

    z = g/(2c)·(q(u) − q(u − c) − q(u − c − r) + q(u − 2c − r)), u = x − start, q(t) = max(t, 0)².
    """
    g, c, r = layout.ramp_grade, layout.vertical_curve, layout.ramp_length
    u = x - start
    q = lambda t: np.maximum(t, 0.0) ** 2  # noqa: E731
    return g / (2.0 * c) * (q(u) - q(u - c) - q(u - c - r) + q(u - 2.0 * c - r))


def _symmetric_noise(
    x: np.ndarray, start: float, layout: CustomLayout, spacing: float, rng: np.random.Generator
) -> np.ndarray:
    """The rough section's heights at ``x``, m: noise tapered in and out, then its mirror image.

    Half of it, ``layout.rough_half_length`` m of band-limited noise (``_band_limited_noise``), runs from
    ``start``; the second half is the first read backwards, so the section is symmetric about its middle and
    starts, meets in the middle and ends at height 0 with zero slope. Zero outside the section.
    """
    half = layout.rough_half_length
    n = grid_size(half, spacing)
    noise = _band_limited_noise(n, spacing, rng, layout.rough_rms, layout.rough_cutoff)
    noise = _taper(noise, spacing, min(TAPER_LENGTH, half / 2), end=True)
    s = x - start
    inside = (s >= 0.0) & (s <= 2.0 * half)
    z = np.zeros_like(x)
    z[inside] = np.interp(half - np.abs(s[inside] - half), spacing * np.arange(n), noise)
    return z


# ---------------------------------------------------------------------------------------------- ISO 8608


def iso8608_psd(road_class: str, n: np.ndarray | float) -> np.ndarray:
    """ISO 8608 displacement PSD Gd(n) = Gd(n0)·(n/n0)⁻² of ``road_class`` ('A'…'H'), m³; n in cycles/m."""
    gd0 = _iso_gd0(road_class)
    n = np.asarray(n, dtype=float)
    with np.errstate(divide="ignore"):
        return gd0 * (n / ISO_8608_N0) ** -2.0


def _iso_gd0(road_class: str) -> float:
    """Gd(n0) of an ISO 8608 class, m³."""
    if road_class not in ISO_8608_GD:
        raise InputError(f"unknown ISO 8608 road class {road_class!r} (expected one of {', '.join(ISO_8608_GD)})")
    return ISO_8608_GD[road_class]


def iso_road(road_class: str, length: float, seed: int | None = 0, spacing: float = DEFAULT_SPACING) -> Road:
    """An ISO 8608 road of class ``road_class`` ('A'…'H') by spectral synthesis.

    Parameters
    ----------
    road_class : str
        'A' … 'H'.
    length : float
        Road length, m (rounded up to the grid).
    seed : int or None
        Seed of the random phases (``numpy.random.default_rng``); ``None`` means 0.
    spacing : float
        Grid spacing, m.

    Notes
    -----
    A sum of cosines on the FFT grid of the road (Δn = 1/(N·spacing)) with amplitudes √(2·Gd(n)·Δn) and
    uniformly random phases, for n in ``ISO_BAND`` (ISO 8608's 0.011…2.83 cycles/m, the top raised to 3 so that
    the class holds over 0.05…3 cycles/m; capped at the grid's Nyquist); its one-sided PSD is Gd(n) in that band.
    Tapered in over the first 10 m like the rough road.
    """
    gd0 = _iso_gd0(road_class)
    seed = _seed(seed)
    n_samples = grid_size(length, spacing)
    low, high = ISO_BAND

    def psd(n: np.ndarray) -> np.ndarray:
        return np.where((n >= low) & (n <= high), iso8608_psd(road_class, n), 0.0)

    z = _spectral_profile(n_samples, spacing, psd, np.random.default_rng(seed), gaussian=False)
    z = _taper(z, spacing)
    description = (
        f"ISO 8608 class {road_class} road: Gd(0.1) = {gd0 * 1e6:g}e-6 m³, n^-2, "
        f"{low:g}..{min(high, 0.5 / spacing):g} cycles/m, {(n_samples - 1) * spacing:g} m, seed {seed}"
    )
    return Road(f"iso-{road_class}", z, spacing, 0.0, seed, description)


# ------------------------------------------------------------------------------------------- sines road

#: The ``sines`` road: (wavelength m, amplitude m) of its sinusoids, 0.5 … 10 Hz at 20 m/s.
SINES: tuple[tuple[float, float], ...] = ((40.0, 0.025), (13.0, 0.012), (5.0, 0.006), (2.0, 0.003))


def sines_road(length: float, seed: int | None = 0, spacing: float = DEFAULT_SPACING) -> Road:
    """A smooth road of a few sinusoids (``SINES``: 2…40 m wavelengths), phases from ``seed``, tapered in.

    For comparisons with the linear model: every wavelength is many grid cells long and the spectrum is a few
    lines well inside what a 1 ms step resolves.
    """
    seed = _seed(seed)
    x = spacing * np.arange(grid_size(length, spacing))
    phases = np.random.default_rng(seed).uniform(0.0, 2.0 * np.pi, len(SINES))
    z = sum(
        amplitude * np.sin(2.0 * np.pi * x / wavelength + phase)
        for (wavelength, amplitude), phase in zip(SINES, phases)
    )
    description = (
        "sines road: " + ", ".join(f"{w:g} m × {a * 1e3:g} mm" for w, a in SINES) + (f", {x[-1]:g} m, seed {seed}")
    )
    return Road("sines", _taper(np.asarray(z), spacing), spacing, 0.0, seed, description)


# --------------------------------------------------------------------------------------------- flat road


def flat_road(length: float, spacing: float = DEFAULT_SPACING) -> Road:
    """A level road at height 0, ``length`` m (rounded up to the grid): the reference of the speed-drop study."""
    n = grid_size(length, spacing)
    return Road("flat", np.zeros(n), spacing, 0.0, None, f"flat road, {(n - 1) * spacing:g} m")
