"""ISO 2631-1:1997's frequency weighting Wk (vertical whole-body vibration, seated): its transfer function, the
digital filter that applies it, and the weighted signal (the summary's ``comfort``; :mod:`mjsusp.analysis.metrics`
computes the indices of a trace from it).

The filter's second-order sections are designed with :func:`scipy.signal.bilinear` and kept on disk per sampling
rate (:mod:`mjsusp.core.cache`), and the weighted signal is :func:`sosfilt`, scipy's ``sosfilt`` recurrence
compiled with numba: importing ``scipy.signal`` takes ~0.7 s, more than the rest of a short run, so a run at a rate
filtered before never loads it.
"""

from __future__ import annotations

import functools
import json
import math
from dataclasses import astuple, dataclass
from pathlib import Path

import numpy as np
from numba import njit
from numpy.typing import ArrayLike

from mjsusp import __version__
from mjsusp.core.cache import entry_key, keep_entry, read_entry
from mjsusp.core.errors import InputError
from mjsusp.model import numba_cache  # noqa: F401 (the package's cache stamp, before any decorator)

#: Sampling rate below which the Wk filter leaves out its 100 Hz band-limiting low-pass, Hz.
WK_LOWPASS_MIN_RATE = 250.0


@dataclass(frozen=True)
class FrequencyWeighting:
    """Parameters of an ISO 2631-1 (Annex A) / ISO 8041 frequency weighting; frequencies in Hz.

    Band limiting: high-pass f1 and low-pass f2 (2nd-order Butterworth, Q = 1/√2); acceleration-velocity
    transition f3, f4, Q4; upward step f5, Q5, f6, Q6; gain K.
    """

    f1: float
    f2: float
    f3: float
    f4: float
    q4: float
    f5: float
    q5: float
    f6: float
    q6: float
    gain: float = 1.0


#: Wk: vertical (z) acceleration, seated, standing or recumbent (ISO 2631-1:1997 Table A.2).
WK = FrequencyWeighting(f1=0.4, f2=100.0, f3=12.5, f4=12.5, q4=0.63, f5=2.37, q5=0.91, f6=3.35, q6=0.91)
BUTTERWORTH_Q = 1.0 / math.sqrt(2.0)


def _second_order(omega: float, q: float) -> np.ndarray:
    """Coefficients of 1 + s/(Q·ω) + s²/ω², in descending powers of s."""
    return np.array([1.0 / omega**2, 1.0 / (q * omega), 1.0])


def _analog_sections(
    weighting: FrequencyWeighting, lowpass: bool = True, warp: float | None = None
) -> list[tuple[np.ndarray, np.ndarray]]:
    """The weighting's analog sections (numerator, denominator in descending powers of s), H = Π b/a.

    Hh = (s²/ω1²)/(1 + s/(Q·ω1) + s²/ω1²), Hl = 1/(1 + s/(Q·ω2) + s²/ω2²),
    Ht = (1 + s/ω3)/(1 + s/(Q4·ω4) + s²/ω4²), Hs = K·(ω5/ω6)²·(1 + s/(Q5·ω5) + s²/ω5²)/(1 + s/(Q6·ω6) + s²/ω6²).

    ``warp`` (a sampling rate, Hz) prewarps every corner ω to 2·fs·tan(ω/(2·fs)), so that the bilinear
    transform at fs puts it back at ω; the gain factor K·(ω5/ω6)² keeps its unwarped value, so that the
    plateau between f1 and f5 keeps its level.
    """

    def omega(f: float) -> float:
        w = 2.0 * math.pi * f
        return w if warp is None else 2.0 * warp * math.tan(w / (2.0 * warp))

    p = weighting
    w1, w2, w3, w4, w5, w6 = (omega(f) for f in (p.f1, p.f2, p.f3, p.f4, p.f5, p.f6))
    step_gain = p.gain * (p.f5 / p.f6) ** 2
    sections = [(np.array([1.0 / w1**2, 0.0, 0.0]), _second_order(w1, BUTTERWORTH_Q))]
    if lowpass:
        sections.append((np.array([1.0]), _second_order(w2, BUTTERWORTH_Q)))
    sections.append((np.array([1.0 / w3, 1.0]), _second_order(w4, p.q4)))
    sections.append((step_gain * _second_order(w5, p.q5), _second_order(w6, p.q6)))
    return sections


def wk_response(frequency: ArrayLike, weighting: FrequencyWeighting = WK) -> np.ndarray:
    """The analog weighting H(j·2πf) of ISO 2631-1 Annex A (complex, dimensionless).

    Parameters
    ----------
    frequency : array_like
        Frequencies, Hz.
    """
    s = 2j * math.pi * np.asarray(frequency, dtype=float)
    response = np.ones_like(s)
    for numerator, denominator in _analog_sections(weighting):
        response = response * np.polyval(numerator, s) / np.polyval(denominator, s)
    return response


def wk_sos(fs: float, prewarp: bool = True, weighting: FrequencyWeighting = WK) -> np.ndarray:
    """The weighting as a digital filter at sampling rate ``fs``: second-order sections (scipy ``sos``).

    Each analog section is discretised by the bilinear transform (:func:`scipy.signal.bilinear`). With
    ``prewarp`` (the default) each corner frequency is prewarped so that it lands where the standard puts it:
    at fs = 100 Hz (the trace's log rate) the response stays within 1 % of the analog one up to 12.5 Hz and
    is −2.5 % at 16 Hz, against −3 % at 12.5 Hz and −7 % at 16 Hz without. Above that the bilinear
    transform's compression towards Nyquist dominates either way (−8 % with, −13 % without, at 20 Hz): log at
    ≥ 500 Hz where the weighted value above 15 Hz matters. At fs ≥ 1 kHz both agree with the analog weighting
    within 0.5 % up to 50 Hz.

    The 100 Hz band-limiting low-pass is left out when fs < ``WK_LOWPASS_MIN_RATE`` (250 Hz): its corner then
    lies at or near Nyquist, where it cannot be represented, and a signal sampled at fs has nothing above
    fs/2 to limit; it changes the analog weighting by less than 0.1 % below 20 Hz.

    Parameters
    ----------
    fs : float
        Sampling rate, Hz; must exceed twice every corner frequency kept (25 Hz for Wk).
    prewarp : bool
        Prewarp the corner frequencies.

    Returns
    -------
    numpy.ndarray
        (sections, 6) second-order sections.
    """
    return _sos(float(fs), prewarp, weighting).copy()


@functools.lru_cache(maxsize=16)
def _sos(fs: float, prewarp: bool, weighting: FrequencyWeighting) -> np.ndarray:
    """:func:`wk_sos`, once per rate in a process (every run of a batch asks for it), from the disk cache where it
    was designed before (:func:`_designed_sos` the same, digit for digit)."""
    lowpass = fs >= WK_LOWPASS_MIN_RATE
    corners = [weighting.f1, weighting.f3, weighting.f4, weighting.f5, weighting.f6] + ([weighting.f2] * lowpass)
    if not (math.isfinite(fs) and fs > 2.0 * max(corners)):
        raise InputError(f"sampling rate {fs!r} Hz is too low for the weighting (need > {2 * max(corners):g} Hz)")
    sections = 3 + lowpass
    key = _sos_key(fs, prewarp, weighting)
    kept = read_entry("wk", key)
    if _whole_sos(kept, sections):
        return np.array(kept, dtype=float)
    sos = _designed_sos(fs, prewarp, weighting, lowpass)
    keep_entry("wk", key, sos.tolist())
    return sos


def _sos_key(fs: float, prewarp: bool, weighting: FrequencyWeighting) -> str:
    """The disk cache's key of the sections at ``fs``: this module's source, the versions of the package, numpy
    and scipy (whose ``bilinear`` designs them), the rate (every digit), prewarp and the weighting's numbers."""
    import scipy  # light: the package, not scipy.signal

    asked = json.dumps([fs, prewarp, astuple(weighting)])
    versions = f"{__version__} {np.__version__} {scipy.__version__}"
    return entry_key(Path(__file__).resolve().parent, ["iso2631.py"], versions, asked)


def _whole_sos(kept: object, sections: int) -> bool:
    """Whether ``kept`` is ``sections`` rows of 6 finite numbers, each row's a0 = 1 (scipy's ``sos`` form)."""
    if not (isinstance(kept, list) and len(kept) == sections):
        return False
    for row in kept:
        if not (isinstance(row, list) and len(row) == 6):
            return False
        if not all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in row):
            return False
        if row[3] != 1.0:
            return False
    return True


def _designed_sos(fs: float, prewarp: bool, weighting: FrequencyWeighting, lowpass: bool) -> np.ndarray:
    """The sections designed with scipy (:func:`wk_sos` says how; ~5 ms once scipy.signal is loaded)."""
    from scipy import signal

    rows = []
    for numerator, denominator in _analog_sections(weighting, lowpass, warp=fs if prewarp else None):
        b, a = signal.bilinear(numerator, denominator, fs)
        b = np.concatenate([np.zeros(3 - len(b)), b])
        a = np.concatenate([np.zeros(3 - len(a)), a])
        rows.append(np.concatenate([b, a]) / a[0])
    return np.array(rows)


def wk_filter(acceleration: ArrayLike, fs: float, prewarp: bool = True) -> np.ndarray:
    """Frequency-weighted acceleration a_w (ISO 2631-1 §6.4, weighting Wk), m/s².

    A causal IIR filter (:func:`wk_sos`), started at rest, as a measuring instrument applies it; its slowest
    transient (the 0.4 Hz high-pass) dies out in about 2 s.

    Parameters
    ----------
    acceleration : array_like
        Vertical acceleration (1-D) sampled uniformly at ``fs``, m/s².
    fs : float
        Sampling rate, Hz (see :func:`wk_sos` about rates below 250 Hz).
    """
    return sosfilt(wk_sos(fs, prewarp), np.asarray(acceleration, dtype=float))[0]


def sosfilt(sos: np.ndarray, x: ArrayLike, zi: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``x`` (1-D) through the second-order sections ``sos``, started from the state ``zi`` (sections × 2; at rest
    by default): ``scipy.signal.sosfilt(sos, x, zi=zi)`` for a 1-D signal, the same recurrence in the same order
    (direct form II transposed), compiled with numba.

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        The filtered signal and the final state (a new array; ``zi`` is not changed).
    """
    sos = np.ascontiguousarray(sos, dtype=float)
    if sos.ndim != 2 or sos.shape[1] != 6 or np.any(sos[:, 3] != 1.0):
        raise ValueError("sos must be (sections, 6) second-order sections with a0 = 1")
    y = np.array(x, dtype=float, order="C")  # a copy, filtered in place
    if y.ndim != 1:
        raise ValueError(f"sosfilt filters a 1-D signal, got shape {y.shape}")
    state = np.zeros((sos.shape[0], 2)) if zi is None else np.array(zi, dtype=float, order="C")
    if state.shape != (sos.shape[0], 2):
        raise ValueError(f"zi must be (sections, 2) = {(sos.shape[0], 2)}, got {state.shape}")
    _cascade(sos, y, state)
    return y, state


@njit(cache=True)
def _cascade(sos: np.ndarray, x: np.ndarray, zi: np.ndarray) -> None:
    """scipy's ``_sosfilt`` on one signal: ``x`` and ``zi`` filtered in place."""
    for n in range(x.shape[0]):
        x_cur = x[n]
        for s in range(sos.shape[0]):
            x_new = sos[s, 0] * x_cur + zi[s, 0]
            zi[s, 0] = sos[s, 1] * x_cur - sos[s, 4] * x_new + zi[s, 1]
            zi[s, 1] = sos[s, 2] * x_cur - sos[s, 5] * x_new
            x_cur = x_new
        x[n] = x_cur
