"""The comfort-energy design search (mjsusp/study/pareto.py) and the summary's ``comfort``."""

from __future__ import annotations

import math
import tomllib
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from conftest import simulate_row

from mjsusp.laws.designs import design_from_dict, load_design
from mjsusp.model.vehicle import Vehicle
from mjsusp.sim.recorders import STATISTICS, Chunk, StatisticsRecorder
from mjsusp.study import pareto, sweep

# a tiny search: passive and three quarter-car designs at 0 kg on ISO C, 2 s runs; and a design with all weights 0,
# which has no stabilising LQR solution
TINY = pareto.Settings(duration=2.0, cargos=(0.0,), roads=("iso-C",), designs=3, families=("quarter",), thesis=False)
ZERO = pareto.Candidate(
    {"approach": "quarter", "weights": {"accelerations": [0.0], "states": [0.0, 0.0, 0.0, 0.0]}, "design_cargo": 0.0},
    "zero_weights",
    "quarter",
    "search",
    0.0,
)


def dominated(row, rows):
    return any(
        o["feasible"]
        and o["comfort"] <= row["comfort"]
        and o["energy_drawn"] <= row["energy_drawn"]
        and (o["comfort"] < row["comfort"] or o["energy_drawn"] < row["energy_drawn"])
        for o in rows
        if o is not row
    )


def check_front(rows):
    """on_front is exactly the feasible rows no feasible row of the same cargo and road dominates."""
    groups = {}
    for row in rows:
        groups.setdefault((row["cargo"], row["road"]), []).append(row)
    for group in groups.values():
        for row in group:
            assert row["on_front"] == (row["feasible"] and not dominated(row, group)), row["design"]
        assert any(r["on_front"] for r in group)


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    out = tmp_path_factory.mktemp("pareto")
    rows = pareto.run(out, TINY, progress=False, extra=[ZERO])
    return out, rows


def test_front_of_made_up_points_is_the_non_dominated_feasible_set():
    points = [(1.0, 5.0, True), (2.0, 1.0, True), (1.5, 3.0, True), (1.6, 3.0, True), (0.5, 0.5, False)]
    points += [(2.0, 2.0, True), (1.0, 5.0, True), (3.0, -1.0, True)]
    assert pareto.front(points) == [True, True, True, False, False, False, True, True]
    generator = np.random.default_rng(7)
    rows = [
        {
            "design": f"d{i}",
            "source": "search",
            "cargo": c,
            "road": "iso-C",
            "comfort": float(x),
            "energy_drawn": float(e),
        }
        | {"dtlc_f": float(f), "dtlc_r": 0.1, "reason": "" if f < 0.9 else "sws_f beyond travel"}
        for i, (c, x, e, f) in enumerate(
            zip(
                generator.choice([0.0, 9000.0], 60),
                generator.random(60),
                generator.normal(size=60),
                generator.random(60),
            )
        )
    ]
    rows += [
        {"design": "passive", "source": "passive", "cargo": c, "road": "iso-C", "comfort": 1.0, "energy_drawn": 0.0}
        | {"dtlc_f": 0.7, "dtlc_r": 0.1, "reason": ""}
        for c in (0.0, 9000.0)
    ]
    pareto.mark(rows)
    check_front(rows)
    for row in rows:  # the tire-load constraint against passive's, and the reasons given
        assert row["feasible"] == (row["dtlc_f"] <= 0.7 and row["dtlc_f"] < 0.9)
        assert row["comfort_vs_passive"] == row["comfort"]


def test_rows_are_grouped_by_cargo_and_road_in_their_order():
    places = [(0.0, "rough"), (9000.0, "iso-C"), (0.0, "rough"), (0.0, "iso-C")]
    rows = [{"cargo": c, "road": r, "design": i} for i, (c, r) in enumerate(places)]
    found = pareto.groups(rows)
    assert list(found) == [(0.0, "rough"), (9000.0, "iso-C"), (0.0, "iso-C")]
    assert [r["design"] for r in found[(0.0, "rough")]] == [0, 2]


def test_comfort_of_a_sinusoid_is_its_rms_times_wk():
    """The summary's comfort (the recorder's Wk filter, its state carried over chunks) of a 4 Hz sinusoid at 1 kHz:
    0.967 × its RMS (ISO 2631-1 Table 3)."""
    dt, amplitude, frequency = 0.001, 2.0, 4.0
    t = np.arange(0, 60.0 + dt / 2, dt)
    signal = amplitude * np.sin(2 * math.pi * frequency * t)
    recorder = StatisticsRecorder()
    truck_model = SimpleNamespace(truck=SimpleNamespace(vehicle=Vehicle()))  # its bushings' travel
    run = SimpleNamespace(spec=SimpleNamespace(dt=dt), design=SimpleNamespace(weights=None), truck_model=truck_model)
    for start in range(0, t.size - 1, 4096):  # chunks share their end snapshot, as the engine's do
        stop = min(start + 4096, t.size - 1)
        n = stop - start + 1
        columns = {name: np.zeros(n) for name in STATISTICS + ("tire_force_f", "tire_force_r")}
        columns["zddot_sf"] = signal[start : stop + 1]
        recorder.record(run, Chunk(start, np.zeros((n, 1)), columns))
    assert recorder.comfort() == pytest.approx(0.967 * amplitude / math.sqrt(2), rel=0.01)


def test_search_grid_goes_outward_from_the_thesis_sets():
    for approach in ("quarter", "half"):
        points = pareto.search_points(approach, 8)
        assert points[:3] == pareto.search_points(approach, 3)  # a quick search's designs are the full one's first
        thesis = [pareto.thesis_point(a, n) for a, n in pareto.WEIGHT_SETS if a == approach]
        distances = [min(math.dist(p, q) for q in thesis) for p in points]
        assert min(distances) >= pareto.SPACING and distances[0] <= distances[-1]
    assert pareto.thesis_point("half", "ride_quality_pitch")[2] == pytest.approx(math.log10(20))
    weights = pareto.weights_at("half", (0.0, 0.0, 0.0))
    ride = pareto.RIDE_QUALITY["half"]
    assert weights == {"accelerations": [1.0, 1.0], "states": list(ride.states)}


def test_the_front_is_a_true_front_and_infeasible_designs_are_recorded(tiny):
    out, rows = tiny
    table = pareto.read_csv(out / "pareto.csv")
    assert len(table) == len(rows) == 5  # passive, three searched designs, the zero-weight design
    check_front(table)
    (zero,) = [r for r in table if r["design"] == "zero_weights"]
    assert not zero["feasible"] and not zero["on_front"] and "LQR" in zero["reason"] and math.isnan(zero["comfort"])
    (passive,) = [r for r in table if r["source"] == "passive"]
    bushings = Vehicle().bushings
    assert passive["feasible"] and passive["energy_drawn"] == 0.0 and passive["comfort_vs_passive"] == 1.0
    for row in table:
        assert set(pareto.COLUMNS) <= set(row)
        if row["feasible"]:
            assert row["dtlc_f"] <= passive["dtlc_f"] and row["dtlc_r"] <= passive["dtlc_r"]
            assert row["sws_f"] <= bushings.travel_front and row["sws_r"] <= bushings.travel_rear
    written = sorted(p.stem for p in (out / "designs").glob("*.toml"))
    assert written == sorted(r["design"] for r in table if r["on_front"])
    assert (out / "pareto.png").stat().st_size > 10_000


def test_a_front_design_file_reproduces_its_row_through_the_cli(tiny, cli, tmp_path):
    out, _ = tiny
    table = pareto.read_csv(out / "pareto.csv")
    row = next(r for r in sorted(table, key=lambda r: r["source"] != "search") if r["on_front"])
    path = out / "designs" / f"{row['design']}.toml"
    design = load_design(path)
    candidate = next(c for c in pareto.candidates(TINY) if c.name == row["design"])
    assert design == candidate.design() == design_from_dict(tomllib.loads(path.read_text()), row["design"])
    summary = simulate_row(cli, path, row, tmp_path / "run")
    assert summary["comfort"] == pytest.approx(row["comfort"], rel=1e-9)
    assert summary["energy"]["actuator_drawn"] == pytest.approx(row["energy_drawn"], rel=1e-9, abs=1e-9)


def test_a_rerun_resumes_from_the_stored_runs(tiny, monkeypatch):
    out, rows = tiny
    runs = sorted((out / "sweep" / "runs").glob("*.json"))
    assert len(runs) == sum(1 for r in rows if not r["reason"].startswith(("no stabilising", "unstable")))
    simulated = []
    batch = sweep.prepare_batch
    monkeypatch.setattr(sweep, "prepare_batch", lambda specs: simulated.extend(specs) or batch(specs))
    before = {p: p.stat().st_mtime_ns for p in runs}
    again = pareto.run(out, TINY, progress=False, extra=[ZERO])
    assert simulated == []
    assert {p: p.stat().st_mtime_ns for p in sorted((out / "sweep" / "runs").glob("*.json"))} == before
    assert [(r["design"], r["comfort"], r["on_front"]) for r in again] == [
        (r["design"], r["comfort"], r["on_front"]) for r in rows
    ]


@pytest.mark.slow
def test_quick_experiment_writes_a_true_front(tmp_path):
    from mjsusp.study.reproduce import run_experiment

    text = run_experiment("pareto", tmp_path, quick=True, progress=False)
    table = pareto.read_csv(tmp_path / "pareto.csv")
    check_front(table)
    assert {r["cargo"] for r in table} == set(pareto.QUICK.cargos) and len({r["road"] for r in table}) == 2
    per_cargo = {c: {r["design"] for r in table if r["cargo"] == c} for c in pareto.QUICK.cargos}
    assert all(len(names) >= 10 for names in per_cargo.values())
    assert "## Comfort against energy" in text and "pareto.png" in text
    for row in table:
        if row["on_front"]:
            assert Path(tmp_path / "designs" / f"{row['design']}.toml").is_file()
