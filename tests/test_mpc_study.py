"""``mjsusp experiment mpc`` (mjsusp.study.mpc, mpc_report): its grid, a small study run end to end (its CSV's
columns, the clipped LQR's row beside the plans', resuming) and its section."""

from __future__ import annotations

import csv

import pytest

from mjsusp.study import mpc as study
from mjsusp.study.mpc_report import section, verdicts


def test_the_grid_has_the_clipped_lqr_then_the_horizons_then_the_rates():
    rows = study.grid((("custom", 18000.0),), 10.0, study.FAMILIES[:1])
    labels = [(r["horizon"], r["rate"]) for r in rows]
    assert labels[0] == (0, 0.0) and rows[0]["spec"].controller.name == "ride_quality_half"
    assert labels[1:6] == [(h, 200.0) for h in study.HORIZONS]
    assert labels[6:9] == [(20, 100.0), (20, 500.0), (20, 1000.0)]
    assert labels[9:] == [(250, 1000.0)] and rows[9]["moves"] == 18  # the shipped plan, off the grid's lines
    assert [r["moves"] for r in rows[1:9]] == [r["horizon"] for r in rows[1:9]] and rows[0]["moves"] is None
    assert rows[1]["spec"].controller.parameters.settings.horizon == 1 and rows[0]["spec"].duration == 130.0
    preview = study.grid((("custom", 18000.0),), 10.0, study.FAMILIES[2:3])
    assert len(preview) == 9 and (preview[5]["horizon"], preview[5]["rate"]) == (50, 200.0)  # shipped, on the grid
    assert study.grid((("iso-C", 0.0),), 10.0, study.FAMILIES[:1])[0]["spec"].duration == 10.0


@pytest.mark.slow
def test_a_small_study_runs_resumes_and_writes_its_rows(tmp_path, capsys):
    arguments = dict(cases=(("iso-C", 9000.0),), duration=3.0, families=study.FAMILIES[:1], horizons=(1, 20),
                     rates=(200.0, 1000.0), progress=None)  # fmt: skip
    rows = study.mpc_study(tmp_path, **arguments)
    with open(tmp_path / "mpc.csv", newline="") as stream:
        written = list(csv.DictReader(stream))
    assert tuple(written[0]) == study.COLUMNS and len(written) == len(rows) == 5
    assert written[0]["qp_failures"] == "" and written[1]["qp_failures"] == "0"
    assert (tmp_path / "mpc.png").stat().st_size > 10_000
    assert all(0.0 < r["peak_travel_f"] < 0.1 for r in rows) and rows[0]["solve_time_mean"] is None
    assert rows[1]["solve_time_mean"] > 0 and rows[1]["cost"] == pytest.approx(
        rows[2]["cost"], rel=0.01
    )  # the limits hardly bind
    (entry,) = verdicts(rows).values()
    assert entry["cases"] == 1
    text = section(rows, tmp_path, tmp_path / "mpc.png")
    assert text.startswith("## 3j. MPC within the actuators' limits") and "ride_quality_half_mpc" in text
    capsys.readouterr()
    again = study.mpc_study(tmp_path, **arguments)
    assert "resumed: 5 of 5 runs already done" in capsys.readouterr().err
    assert [r["cost"] for r in again] == [r["cost"] for r in rows]
