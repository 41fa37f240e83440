from mjsusp.experiments import energy_verdicts, gain_set_verdicts, markdown_table, ride_index_crossover


def test_reproduce_quick_writes_its_report(cli, tmp_path):
    result = cli("reproduce", "--quick", "--out", str(tmp_path / "study"))
    assert result.returncode == 0, result.stderr
    report = (tmp_path / "study" / "report.md").read_text()
    for heading in ("3a. Gain-set study", "3b. Ride indices", "3c. Energy with realistic limits", "3d. Figures",
                    "Table 6.2", "Errata"):
        assert heading in report
    for name in ("gain_set_study/gain_set_study.csv", "ride_indices.csv", "energy_by_event.csv",
                 "figures/event_single_bump.png"):
        assert (tmp_path / "study" / name).exists(), name


def test_gain_set_verdict_finds_the_best_set():
    rows = [
        {"variant": "physical", "approach": "half", "weights": "ride_quality", "model_cargo": 0.0,
         "gains_cargo": g, "EI_R_hp2s": r, "EI_F_hp2s": f}
        for g, r, f in ((0.0, 5.0, 1.0), (18000.0, 2.0, 3.0))
    ]
    (verdict,) = gain_set_verdicts(rows)
    assert verdict["lowest_EI_R_gains"] == 18000.0 and verdict["lowest_EI_F_gains"] == 0.0
    assert not verdict["max_cargo_gains_best"]


def test_ride_index_crossover_and_energy_verdicts():
    rows = [{"controller": c, "cargo": m, "ZI": z, "TI": t} for c, m, z, t in (
        ("ride_quality_quarter", 0.0, 1.0, 1.0), ("ride_quality_half", 0.0, 2.0, 2.0),
        ("ride_quality_quarter", 18000.0, 1.0, 3.0), ("ride_quality_half", 18000.0, 2.0, 1.0))]
    assert ride_index_crossover(rows) == {"TI_half_better_at": [18000.0], "ZI_quarter_better_everywhere": True}
    energy = [{"damper_J passive": 10.0, "saved_J quarter": 1.0, "saved_J half": 2.0, "net_cost_J quarter": 5.0,
               "net_cost_J half": -1.0}]
    verdict = energy_verdicts(energy)
    assert verdict["half_saves_more_than_quarter"] and verdict["active_saves_damper_energy"]
    assert not verdict["active_costs_less_than_it_saves"]
    assert markdown_table(energy).count("|") > 10


def test_experiment_subcommand(cli, tmp_path):
    result = cli("experiment", "energy", "--quick", "--out", str(tmp_path / "e"))
    assert result.returncode == 0, result.stderr
    section = (tmp_path / "e" / "energy.md").read_text()
    assert "3c. Energy" in section and (tmp_path / "e" / "energy_by_event.csv").exists()
    assert cli("experiment", "tea", "--out", str(tmp_path / "e")).returncode == 2
