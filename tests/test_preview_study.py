"""``mjsusp experiment preview`` (mjsusp.study.preview, preview_report): its grid, the road spectra it predicts on, a
small study run end to end (its CSV's columns, the prediction against the runs, the noise rows, resuming) and the
section."""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest

from mjsusp.model.road import make_road
from mjsusp.study import preview as study
from mjsusp.study.preview_report import agreement, curves, noise_table, section


def test_the_grid_has_every_preview_time_then_the_noise_rows():
    rows = study.grid((0.0, 9000.0), ("iso-C",), 5.0, study.FAMILIES[:1])
    assert len(rows) == 2 * len(study.PREVIEW_TIMES) + len(study.NOISES) - 1
    times = [r["time"] for r in rows[: len(study.PREVIEW_TIMES)]]
    assert times == list(study.PREVIEW_TIMES)
    plain, wheelbase = rows[0]["design"], rows[1]["design"]
    assert plain.preview is None and plain.name == "ride_quality_half"
    assert wheelbase.preview.distance == 0.0 and rows[2]["design"].preview.distance == pytest.approx(1.0)
    noisy = rows[-1]
    assert noisy["noise"] == 0.01 and noisy["cargo"] == 9000.0 and noisy["design"].preview.distance == 6.0


@pytest.mark.parametrize("road", ["iso-C", "rough"])
def test_the_road_spectra_are_the_generated_roads(road):
    """The velocity PSD the prediction takes, integrated over its band, is the variance of the generated road's
    velocity at 20 m/s (the roads' heights' differences over the grid, v·Δz/Δx) within 6 %."""
    psd, band = study.road_velocity_psd(road, 20.0)
    f = np.geomspace(*band, 20000)
    variance = np.trapezoid(psd(f) * np.sinc(f / 20.0 * 0.05) ** 2, f)  # sampled at the grid: one sinc² of the hold
    generated = make_road(road, 4000.0, seed=3)
    velocity = 20.0 * np.diff(generated.z[400:]) / generated.spacing
    assert np.var(velocity) == pytest.approx(variance, rel=0.06)
    assert study.road_velocity_psd("custom", 20.0) is None


@pytest.mark.slow
def test_a_small_study_runs_resumes_and_writes_its_rows(tmp_path, capsys):
    rows = study.preview_study(tmp_path, cargos=(9000.0,), roads=("iso-C",), duration=20.0, progress=False,
                               families=study.FAMILIES[:1])  # fmt: skip
    with open(tmp_path / "preview.csv", newline="") as stream:
        written = list(csv.DictReader(stream))
    assert tuple(written[0]) == study.COLUMNS and len(written) == len(rows) == 11
    assert (tmp_path / "preview.png").stat().st_size > 10_000
    worst, count = agreement(rows)
    assert count == len(study.PREVIEW_TIMES) and worst < 0.05
    (curve,) = curves(rows).values()
    costs = [r["cost"] for r in curve]
    # falling with the preview time to 0.2 s; beyond it the gain has saturated (the prediction falls by 0.3 % from
    # 0.2 to 1 s) and a 20 s run's own scatter, about 1 %, is larger than what is left to gain
    assert all(b < a for a, b in zip(costs[:5], costs[1:5])) and max(costs[5:]) < costs[4] * 1.01
    shipped = next(r for r in curve if r["distance"] != "" and math.isclose(float(r["distance"]), 6.0, abs_tol=0.06))
    noisy = [r for r in rows if r["noise"] > 0]
    assert [r["noise"] for r in noisy] == [0.001, 0.003, 0.01]
    assert all(r["cost"] >= shipped["cost"] for r in noisy) and noisy[0]["cost"] <= noisy[-1]["cost"]
    assert "gain kept" in noise_table(rows)
    text = section(rows, tmp_path, tmp_path / "preview.png", 20.0)
    assert text.startswith("## 3i. What preview buys") and "(preview.png)" in text
    again = study.preview_study(tmp_path, cargos=(9000.0,), roads=("iso-C",), duration=20.0, progress=None,
                                families=study.FAMILIES[:1])  # fmt: skip
    assert "resumed: 11 of 11 runs already done" in capsys.readouterr().err
    assert [r["cost"] for r in again] == [r["cost"] for r in rows]
