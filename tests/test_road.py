"""Road profiles: ISO 8608 spectra, the rough and custom roads, road files, and ``make_road``."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from mjsusp.model import road as roads
from mjsusp.model.road import (
    ISO_8608_GD,
    ROUGH_CUTOFF,
    ROUGH_RMS,
    SINES,
    TAPER_LENGTH,
    CustomLayout,
    Road,
    custom_events,
    custom_road,
    iso8608_psd,
    iso_road,
    load_road_csv,
    make_road,
    rough_road,
    welch_psd,
)

BAND_EDGES = np.geomspace(0.05, 3.0, 6)  # cycles/m, five log-spaced bins over 0.05–3 cycles/m
PSD_TOLERANCE = 0.15


def band_ratios(road: Road, road_class: str) -> np.ndarray:
    """Mean of Welch PSD / Gd(n) of ``road_class`` in each log-spaced bin of BAND_EDGES."""
    n, psd = welch_psd(road)
    ratios = []
    for low, high in zip(BAND_EDGES[:-1], BAND_EDGES[1:]):
        inside = (n >= low) & (n < high)
        assert inside.sum() >= 5
        ratios.append(np.mean(psd[inside] / iso8608_psd(road_class, n[inside])))
    return np.array(ratios)


def within_tolerance(ratios: np.ndarray) -> bool:
    return bool(np.all(np.abs(ratios - 1.0) <= PSD_TOLERANCE))


# ---------------------------------------------------------------------------------------------- ISO 8608


def test_iso8608_psd_values() -> None:
    assert ISO_8608_GD["A"] == pytest.approx(16e-6)
    assert ISO_8608_GD["C"] == pytest.approx(256e-6)
    assert ISO_8608_GD["H"] == pytest.approx(262144e-6)
    assert iso8608_psd("C", 0.1) == pytest.approx(256e-6)
    assert iso8608_psd("C", 0.2) == pytest.approx(64e-6)
    assert iso8608_psd("D", np.array([0.05, 1.0])) == pytest.approx([4096e-6, 10.24e-6])
    with pytest.raises(ValueError, match="'Z'"):
        iso8608_psd("Z", 0.1)


@pytest.mark.parametrize("road_class", ["B", "C", "D"])
@pytest.mark.parametrize("seed", [0, 7])
def test_iso_road_psd_matches_class(road_class: str, seed: int) -> None:
    road = iso_road(road_class, 2000.0, seed)
    assert road.length >= 2000.0
    ratios = band_ratios(road, road_class)
    assert within_tolerance(ratios), f"class {road_class}, seed {seed}: PSD/Gd in bins {np.round(ratios, 3)}"


def test_iso_psd_check_can_fail() -> None:
    """A class-C road is four times class B: the class-B bound rejects it (and class D's too)."""
    road = iso_road("C", 2000.0, 3)
    assert within_tolerance(band_ratios(road, "C"))
    assert not within_tolerance(band_ratios(road, "B"))
    assert not within_tolerance(band_ratios(road, "D"))


# ------------------------------------------------------------------------------------- seeds and start


GENERATORS = {
    "rough": lambda seed: rough_road(500.0, seed),
    "custom": lambda seed: custom_road(None, seed),
    "iso-C": lambda seed: iso_road("C", 500.0, seed),
}


@pytest.mark.parametrize("name", list(GENERATORS))
def test_same_seed_same_road_other_seed_other_road(name: str) -> None:
    make = GENERATORS[name]
    first, again, other = make(1), make(1), make(2)
    assert np.array_equal(first.z, again.z)
    assert first.z.size == other.z.size
    assert not np.allclose(first.z, other.z)
    assert first.seed == 1


@pytest.mark.parametrize("spec", ["rough", "custom", "iso-B"])
def test_seed_none_is_seed_zero(spec: str) -> None:
    assert np.array_equal(make_road(spec, 300.0).z, make_road(spec, 300.0, seed=0).z)


@pytest.mark.parametrize("spec", ["rough", "custom", "iso-A", "iso-C", "iso-H"])
def test_generated_roads_start_at_zero_with_zero_slope(spec: str) -> None:
    road = make_road(spec, 300.0, seed=4)
    scale = max(float(np.std(road.z[road.x > 2 * TAPER_LENGTH][:2000])), 1e-3)
    assert road.x0 == 0.0
    assert road.z[0] == 0.0
    # zero slope at the start: over the first 0.1 m the road rises far less than its own roughness
    assert np.all(np.abs(road.z[:3]) < 1e-3 * scale)


# -------------------------------------------------------------------------------------------- rough road


def test_rough_road_rms_and_bandwidth() -> None:
    road = rough_road(2000.0, 5)
    after_taper = road.z[road.x > TAPER_LENGTH]
    assert np.sqrt(np.mean(after_taper**2)) == pytest.approx(ROUGH_RMS, rel=0.01)
    assert abs(np.mean(after_taper)) < 0.05 * ROUGH_RMS
    n, psd = welch_psd(road)
    level = ROUGH_RMS**2 / ROUGH_CUTOFF  # m³, flat one-sided PSD of the documented noise
    passband = (n >= 0.05) & (n <= 0.8 * ROUGH_CUTOFF)
    stopband = n >= 1.2 * ROUGH_CUTOFF
    assert np.mean(psd[passband]) == pytest.approx(level, rel=0.1)
    assert np.max(psd[stopband]) < 1e-3 * level


def test_rough_road_options() -> None:
    road = rough_road(100.0, 0, spacing=0.1, rms=0.01, cutoff=0.5)
    assert road.spacing == 0.1
    assert np.sqrt(np.mean(road.z[road.x > TAPER_LENGTH] ** 2)) == pytest.approx(0.01, rel=0.1)
    with pytest.raises(ValueError, match="cutoff"):
        rough_road(100.0, 0, spacing=0.5, cutoff=2.0)
    with pytest.raises(ValueError, match="length"):
        rough_road(-1.0, 0)


# ------------------------------------------------------------------------------------------- custom road

DOCUMENTED_EVENTS = {
    "single_bump": (400.0, 403.0),
    "double_bump": (503.0, 516.0),
    "triple_bump": (616.0, 639.0),
    "ramp": (739.0, 1339.0),
    "rough": (1439.0, 2239.0),
}


def test_custom_events_at_documented_places() -> None:
    events = custom_events()
    assert events.keys() == DOCUMENTED_EVENTS.keys()
    for name, (start, end) in DOCUMENTED_EVENTS.items():
        assert events[name] == pytest.approx((start, end), abs=1e-9), name


@pytest.fixture(scope="module")
def custom() -> Road:
    return custom_road(seed=3)


def segment(road: Road, start: float, end: float) -> np.ndarray:
    return road.z[(road.x >= start - 1e-9) & (road.x <= end + 1e-9)]


def test_custom_road_length_and_flat_lead_in(custom: Road) -> None:
    assert custom.length >= 2400.0
    assert custom.name == "custom"
    assert np.all(segment(custom, 0.0, 400.0) == 0.0)
    assert custom_road(3000.0, 3).length >= 3000.0
    assert custom_road(100.0, 3).length >= 2400.0


@pytest.mark.parametrize("name, count", [("single_bump", 1), ("double_bump", 2), ("triple_bump", 3)])
def test_custom_road_bumps(custom: Road, name: str, count: int) -> None:
    layout = CustomLayout()
    start, end = DOCUMENTED_EVENTS[name]
    z = segment(custom, start, end)
    assert np.max(z) == pytest.approx(layout.bump_height, abs=1e-9)
    assert np.min(z) == pytest.approx(0.0, abs=1e-12)
    for i in range(count):  # each bump peaks at its middle; flat between bumps
        middle = start + i * layout.bump_pitch + layout.bump_length / 2
        assert custom.height(middle) == pytest.approx(layout.bump_height, abs=1e-9)
        if i:
            assert custom.height(middle - layout.bump_pitch / 2) == 0.0
    assert np.all(segment(custom, end + 1e-6, end + layout.gap - 1e-6) == 0.0)  # flat after the group


def test_custom_road_ramp(custom: Road) -> None:
    layout = CustomLayout()
    start, end = DOCUMENTED_EVENTS["ramp"]
    middle = segment(custom, start + layout.vertical_curve + 1.0, end - layout.vertical_curve - 1.0)
    slope = np.diff(middle) / custom.spacing
    assert np.all(np.abs(slope - 0.07) < 1e-6)
    rise = 0.07 * (500.0 + layout.vertical_curve)
    assert layout.ramp_rise == pytest.approx(rise)
    assert np.allclose(segment(custom, end, end + layout.gap), rise, atol=1e-9)  # level at the top
    # smooth vertical curves: the grade changes by at most 0.07·spacing/curve per sample
    grade = np.diff(segment(custom, start - 5.0, end + 5.0)) / custom.spacing
    assert np.max(np.abs(np.diff(grade))) < 0.07 * custom.spacing / layout.vertical_curve * 1.01
    assert grade.min() >= -1e-9 and grade.max() <= 0.07 + 1e-9


def test_custom_road_symmetric_rough_section(custom: Road) -> None:
    start, end = DOCUMENTED_EVENTS["rough"]
    top = CustomLayout().ramp_rise
    noise = segment(custom, start, end) - top
    assert np.allclose(noise, noise[::-1], atol=1e-12)  # the second half is the first read backwards
    assert noise[0] == pytest.approx(0.0, abs=1e-12) and noise[-1] == pytest.approx(0.0, abs=1e-12)
    assert np.sqrt(np.mean(noise**2)) == pytest.approx(ROUGH_RMS, rel=0.05)
    assert abs(np.mean(noise)) < 0.1 * ROUGH_RMS
    assert np.allclose(segment(custom, end, custom.x_end), top, atol=1e-12)  # flat run-out


# --------------------------------------------------------------------------------------------- CSV files


def test_csv_round_trip(tmp_path: Path) -> None:
    road = rough_road(100.0, 2)
    path = road.to_csv(tmp_path / "rough.csv")
    assert path.read_text().splitlines()[0] == "x,z"
    assert [p.name for p in tmp_path.iterdir()] == ["rough.csv"]  # no temporary file left behind
    back = load_road_csv(path, spacing=road.spacing)
    assert back.name == "rough.csv"
    assert back.x0 == road.x0 and back.z.size == road.z.size
    assert np.array_equal(back.z, road.z)


def test_csv_resampled_to_grid_from_first_x(tmp_path: Path) -> None:
    path = tmp_path / "tri.csv"
    path.write_text("x,z\n10,0\n11,1\n13,0\n")
    road = load_road_csv(path, spacing=0.5)
    assert road.x0 == 10.0 and road.x_end == pytest.approx(13.0)
    assert road.z == pytest.approx([0.0, 0.5, 1.0, 0.75, 0.5, 0.25, 0.0])


BAD_FILES = {
    "nan": ("x,z\n0,0\n1,0.01\n2,nan\n", ["line 4", "nan", "x = 2"]),
    "inf": ("x,z\n0,0\n1,inf\n2,0\n", ["line 3", "inf", "x = 1"]),
    "x nan": ("x,z\n0,0\nnan,0\n", ["line 3", "x is nan"]),
    "not increasing": ("x,z\n0,0\n1,0\n1,0.1\n", ["line 4", "strictly increasing", "x = 1"]),
    "decreasing": ("x,z\n0,0\n2,0\n1.5,0\n", ["line 4", "strictly increasing", "x = 1.5"]),
    "header": ("x,y\n0,0\n1,0\n", ["line 1", "header", "'x,z'"]),
    "no header": ("0,0\n1,0\n", ["line 1", "header"]),
    "empty": ("", ["header"]),
    "not a number": ("x,z\n0,0\n1,abc\n", ["line 3", "'abc' is not a number"]),
    "three cells": ("x,z\n0,0\n1,0,5\n", ["line 3", "expected 2 values"]),
    "one row": ("x,z\n0,0\n", ["1 data rows", "at least 2"]),
}


@pytest.mark.parametrize("case", list(BAD_FILES))
def test_bad_csv_raises_one_line_value_error(tmp_path: Path, case: str) -> None:
    text, fragments = BAD_FILES[case]
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(ValueError) as error:
        load_road_csv(path)
    message = str(error.value)
    assert "\n" not in message
    assert str(path) in message
    for fragment in fragments:
        assert fragment in message, f"{fragment!r} not in {message!r}"


def test_missing_csv(tmp_path: Path) -> None:
    path = tmp_path / "nowhere.csv"
    with pytest.raises(ValueError, match="does not exist") as error:
        load_road_csv(path)
    assert str(path) in str(error.value)
    with pytest.raises(ValueError, match="does not exist"):
        make_road(str(path), 10.0)


def test_make_road_file_too_short(tmp_path: Path) -> None:
    path = tmp_path / "short.csv"
    path.write_text("x,z\n0,0\n100,0\n")
    assert make_road(path, 100.0).length == pytest.approx(100.0)
    with pytest.raises(ValueError) as error:
        make_road(str(path), 203.73)
    message = str(error.value)
    assert "short.csv is 100 m long, the run needs 203.73 m" in message
    assert "speed × duration + wheelbase" in message


# -------------------------------------------------------------------------------------------- make_road


@pytest.mark.parametrize("spec", ["rough", "iso-A", "iso-E"])
def test_make_road_generated_length(spec: str) -> None:
    road = make_road(spec, 123.456, seed=1)
    assert road.name == spec
    assert 123.456 <= road.length < 123.456 + road.spacing
    assert road.spacing == roads.DEFAULT_SPACING


def test_make_road_custom_is_at_least_its_profile() -> None:
    assert make_road("custom", 100.0).length >= 2400.0
    assert make_road("custom", 2600.0).length >= 2600.0


@pytest.mark.parametrize("spec", ["iso-Z", "iso-c", "ISO-C", "Rough", "bumpy", "road.txt"])
def test_make_road_rejects_unknown_spec(spec: str) -> None:
    with pytest.raises(ValueError) as error:
        make_road(spec, 100.0)
    message = str(error.value)
    assert repr(spec) in message
    assert "iso-A" in message and "iso-H" in message and "rough" in message and "custom" in message


def test_sines_road_has_its_wavelengths():
    road = make_road("sines", 2000.0, seed=3)
    assert road.z[0] == 0.0 and road.length >= 2000.0
    n, psd = welch_psd(road, nperseg=2**15)
    peaks = sorted(n[np.argsort(psd)[-40:]])
    for wavelength, _ in SINES:
        assert np.min(np.abs(np.asarray(peaks) - 1.0 / wavelength)) < 0.01
    assert np.std(road.z) == pytest.approx(np.sqrt(sum(a**2 / 2 for _, a in SINES)), rel=0.05)


def test_flat_road_is_level_and_long_enough():
    road = make_road("flat", 123.4)
    assert road.name == "flat" and road.length >= 123.4 and np.all(road.z == 0.0)
    assert "flat" in roads.ROAD_SPECS
