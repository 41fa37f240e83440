import re

import numpy as np
import pytest

from mjsusp.study.experiments import (
    drive_energy_study,
    energy_verdicts,
    gain_set_verdicts,
    markdown_table,
    ride_index_crossover,
    speed_drop_study,
)
from mjsusp.study.registry import report_studies


@pytest.mark.slow
def test_reproduce_quick_writes_its_report(cli, tmp_path):
    result = cli("reproduce", "--quick", "--out", str(tmp_path / "study"))
    assert result.returncode == 0, result.stderr
    log = result.stderr.splitlines()  # not a terminal: each section named as it starts and ends, with its time
    assert log[0] == "[1/9] gain-set study ... (in the background: its lines begin [1/9])"
    titles = dict(enumerate((s.title for s in report_studies()), start=1))
    starts = [n for line in log for n, t in titles.items() if line.startswith(f"[{n}/9] {t} ...")]
    ends = [n for line in log for n, t in titles.items() if re.match(rf"\[{n}/9\] {re.escape(t)} done in ", line)]
    assert starts == list(range(1, 10)) and [n for n in ends if n != 1] == list(range(2, 10))  # the report's order
    assert any(re.fullmatch(r"\[1/9\] gain-set study done in \d+\.\d s \(in the background\)", line) for line in log)
    assert any(line.startswith("[1/9]   sweep: ") for line in log)  # the gain-set study's own lines say whose
    for number, title in enumerate(("ride indices", "energy by event"), start=2):
        assert any(re.fullmatch(rf"\[{number}/9\] {title} done in \d+\.\d s", line) for line in log), title
    assert any(re.fullmatch(r"\[6/9\] engine energy by event done in \d+\.\d s", line) for line in log)
    assert any(line.startswith("[7/9] Table 6.5 and chapter 7 as the truck drives") for line in log)
    assert any(re.fullmatch(r"\[8/9\] what active suspension can achieve done in \d+\.\d s", line) for line in log)
    assert any(re.fullmatch(r"\[9/9\] what preview buys done in \d+\.\d s", line) for line in log)
    assert any(re.match(r"    simulate: [\d,]+/[\d,]+ steps \(\d+ %\)", line) for line in log)  # a bar, as lines
    report = (tmp_path / "study" / "report.md").read_text()
    for heading in (
        "3a. Gain-set study",
        "3b. Ride indices",
        "3c. Energy with realistic limits",
        "3d. Figures",
        "3e. Forward-speed drop",
        "3f. Chapter 7 in the complex model",
        "3g. Table 6.5 and chapter 7 for the truck as it drives",
        "3h. What active suspension can achieve",
        "3i. What preview buys",
        "Table 6.2",
        "Errata",
    ):
        assert heading in report
    for name in (
        "gain_set_study/gain_set_study.csv",
        "ride_indices.csv",
        "energy_by_event.csv",
        "figures/event_single_bump.png",
        "speed_drop/speed_drop.csv",
        "speed_drop/speed_drop.png",
        "drive_energy/drive_energy_by_event.csv",
        "drive_energy/drive_energy_by_event.png",
        "drive_energy/custom_road_speed.png",
        "levelled/ride_indices_driving.csv",
        "levelled/energy_by_event_driving.csv",
        "levelled/engine_by_event_driving.csv",
        "achievable/targets.csv",
        "achievable/search/pareto.png",
        "preview/preview.csv",
        "preview/preview.png",
    ):
        assert (tmp_path / "study" / name).exists(), name


def test_gain_set_verdict_finds_the_best_set():
    rows = [
        {
            "variant": "physical",
            "approach": "half",
            "weights": "ride_quality",
            "model_cargo": 0.0,
            "gains_cargo": g,
            "EI_R_hp2s": r,
            "EI_F_hp2s": f,
        }
        for g, r, f in ((0.0, 5.0, 1.0), (18000.0, 2.0, 3.0))
    ]
    (verdict,) = gain_set_verdicts(rows)
    assert verdict["lowest_EI_R_gains"] == 18000.0 and verdict["lowest_EI_F_gains"] == 0.0
    assert not verdict["max_cargo_gains_best"]


def test_ride_index_crossover_and_energy_verdicts():
    rows = [
        {"controller": c, "cargo": m, "ZI": z, "TI": t}
        for c, m, z, t in (
            ("ride_quality_quarter", 0.0, 1.0, 1.0),
            ("ride_quality_half", 0.0, 2.0, 2.0),
            ("ride_quality_quarter", 18000.0, 1.0, 3.0),
            ("ride_quality_half", 18000.0, 2.0, 1.0),
        )
    ]
    assert ride_index_crossover(rows) == {"TI_half_better_at": [18000.0], "ZI_quarter_better_everywhere": True}
    energy = [
        {
            "damper_J passive": 10.0,
            "saved_J quarter": 1.0,
            "saved_J half": 2.0,
            "net_cost_J quarter": 5.0,
            "net_cost_J half": -1.0,
        }
    ]
    verdict = energy_verdicts(energy)
    assert verdict["half_saves_more_than_quarter"] and verdict["active_saves_damper_energy"]
    assert not verdict["active_costs_less_than_it_saves"]
    assert markdown_table(energy).count("|") > 10


@pytest.mark.slow
def test_experiment_subcommand(cli, tmp_path):
    result = cli("experiment", "energy", "--quick", "--out", str(tmp_path / "e"))
    assert result.returncode == 0, result.stderr
    section = (tmp_path / "e" / "energy.md").read_text()
    assert "3c. Energy" in section and (tmp_path / "e" / "energy_by_event.csv").exists()
    assert cli("experiment", "tea", "--out", str(tmp_path / "e")).returncode == 2


@pytest.mark.slow
def test_speed_drop_study_rough_against_flat(tmp_path):
    table, results = speed_drop_study(tmp_path, duration=8.0, controllers=("passive", "ride_quality_half"))
    assert len(table) == 2 * 2 * 2 and (tmp_path / "speed_drop.png").stat().st_size > 10_000
    by = {(r["controller"], r["road"], r["drive"]): r for r in table}
    for controller in ("passive", "ride_quality_half"):
        flat_held, rough_held = by[(controller, "flat", "throttle held")], by[(controller, "rough", "throttle held")]
        assert flat_held["speed_drop"] == 0.0 and abs(flat_held["speed_end"] - 20.0) < 0.1  # the held torque holds it
        assert rough_held["speed_drop"] > 0.05  # the rough road takes the energy the dampers dissipate
        assert rough_held["engine_J_per_km"] == pytest.approx(flat_held["engine_J_per_km"], rel=0.01)
        cruise = by[(controller, "rough", "cruise")]
        assert (
            abs(cruise["speed_end"] - 20.0) < 0.1 and cruise["extra_engine_J_per_km"] > 0.5 * cruise["dampers_J_per_km"]
        )
        assert all(abs(r["balance_residual"]) < 0.005 for r in table)
    assert by[("passive", "rough", "cruise")]["actuator_positive_J_per_km"] == 0.0
    assert by[("ride_quality_half", "rough", "cruise")]["actuator_positive_J_per_km"] > 0.0


@pytest.mark.slow
def test_drive_energy_by_event_adds_up(tmp_path):
    table, results = drive_energy_study(tmp_path, controllers=("passive", "ride_quality_half"))
    assert {r["event"] for r in table} == {"single_bump", "double_bump", "triple_bump", "ramp", "rough"}
    for row in table:
        # at cruise the engine's energy is lost, all but the little the truck's speed changes (height, on the ramp)
        lost = row["drag_J"] + row["rolling_J"] + row["slip_J"] + row["dampers_J"] + row["tire dampers_J"]
        assert lost > 0
        if row["event"] != "ramp":
            assert abs(row["stored_J"]) < 0.05 * row["engine_J"]
    ramp = {r["controller"]: r for r in table if r["event"] == "ramp"}
    mass = sum(
        (lambda t: (t.sprung_mass, t.front.unsprung_mass, t.rear.unsprung_mass))(
            results["passive"].spec.vehicle.loaded(0.0)
        )
    )
    assert ramp["passive"]["stored_J"] == pytest.approx(mass * 9.81 * 38.5, rel=0.02)  # the climb
    rough = {r["controller"]: r for r in table if r["event"] == "rough"}
    assert rough["passive"]["actuator_positive_J"] == 0.0 < rough["ride_quality_half"]["actuator_positive_J"]
    for result in results.values():  # the trace's cumulative work ends at the ledger's totals
        for name in ("engine", "drag", "damper_f", "actuator_positive_r"):
            assert result.column(f"work_{name}")[-1] == pytest.approx(
                result.summary["energy"][name], rel=1e-12, abs=1e-9
            )
        assert np.all(np.diff(result.column("work_drag")) >= 0) and np.all(
            np.diff(result.column("work_damper_r")) >= -1e-9
        )


def test_a_failure_in_the_main_sections_stops_the_gain_study_beside_them(tmp_path, monkeypatch):
    """reproduce runs the gain-set study in a thread beside sections 2-8: when those fail, the study stops before
    its next chunk of steps (it writes no table), the failure is what the caller sees, and STOP is clear again."""
    from mjsusp.sim.lockstep import STOP
    from mjsusp.study import reproduce as module

    def fail(*args, **kwargs):
        raise RuntimeError("a section failed")

    monkeypatch.setattr(module, "_the_rest", fail)
    with pytest.raises(RuntimeError, match="a section failed"):
        module.reproduce(tmp_path, quick=True, progress=False)
    assert not (tmp_path / "gain_set_study" / "gain_set_study.csv").exists()
    assert not STOP.is_set()
