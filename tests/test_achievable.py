"""What active suspension can achieve (mjsusp/study/achievable.py), and the actuators' supply at η = 0.5/0 and 1/1."""

from __future__ import annotations

import csv
import math
import shutil

import numpy as np
import pytest
from conftest import load_script

from mjsusp.laws.designs import load_design
from mjsusp.model.vehicle import load_vehicle
from mjsusp.rollout import RunSpec, simulate_many
from mjsusp.study import achievable, achievable_report, pareto, sweep

NAN = math.nan


def row(design, comfort, energy, cargo=0.0, road="iso-C", approach="quarter", source="search", feasible=True):
    return {
        "design": design,
        "approach": approach,
        "source": source,
        "cargo": cargo,
        "road": road,
        "comfort": comfort,
        "energy_drawn": energy,
        "feasible": feasible,
        "reason": "" if feasible else "dtlc_f above passive's",
    }


def passive(cargo=0.0, road="iso-C", comfort=1.0):
    return row("passive", comfort, 0.0, cargo, road, approach="passive", source="passive")


# Passive at 1.0 m/s²: 20, 40 and 60 % better are comfort ≤ 0.8, 0.6 and 0.4.
ROWS = [
    passive(),
    row("a", 0.9, -5.0),  # cheapest, but only 10 % better
    row("b", 0.8, 10.0),  # exactly 20 % better: it counts
    row("c", 0.7, 10.0),  # the same energy as b with better comfort: c wins the tie
    row("d", 0.5, 30.0),
    row("e", 0.5, 30.0),  # the same as d in both: the name decides (d)
    row("f", 0.3, 1.0, feasible=False),  # would win every target, but infeasible
    row("g", 0.35, NAN, feasible=False),
    row("h", 0.2, NAN),  # no energy: not usable
    row("levelled", 0.58, 25.0, approach="quarter_levelled"),  # 42 % better for 25: beats d for 40 %
    row("thesis", 0.45, 40.0, approach="half", source="thesis"),  # 55 % better: the best, and only one under 0.6
    row("sky", 0.3, 0.0, approach="skyhook"),  # semi-active: never chosen for a target
    row("sky_worse", 0.5, 2.0, approach="skyhook"),  # dominated by sky: not placed
    # a second cargo: passive at 2.0; the best active design is 25 % better, so 40 and 60 % are out of reach
    passive(9000.0, comfort=2.0),
    row("p", 1.5, 5.0, 9000.0),
    row("q", 1.9, 1.0, 9000.0),
    row("sky", 1.4, 0.5, 9000.0, approach="skyhook"),  # better than every active design
    # a road where no feasible active design beats passive, and skyhook is infeasible
    passive(0.0, "rough", 1.0),
    row("r", 1.2, -1.0, 0.0, "rough"),
    row("s", 0.1, 1.0, 0.0, "rough", feasible=False),
    row("sky", 0.9, 0.0, 0.0, "rough", approach="skyhook", feasible=False),
    row("sky_rough", 0.8, 0.0, 0.0, "rough", approach="skyhook", feasible=False),  # the most comfortable of them
]


def test_least_energy_meets_each_target_with_ties_and_infeasible_rows():
    found = {(s["cargo"], s["road"], s["target"]): s for s in achievable.least_energy(ROWS)}
    assert len(found) == 9
    assert [found[(0.0, "iso-C", t)]["design"] for t in (0.2, 0.4, 0.6)] == ["c", "levelled", None]
    twenty = found[(0.0, "iso-C", 0.2)]
    assert twenty["energy_drawn"] == 10.0 and twenty["improvement"] == pytest.approx(0.3)
    assert twenty["passive_comfort"] == 1.0 and twenty["row"]["design"] == "c"
    none = found[(0.0, "iso-C", 0.6)]
    assert math.isnan(none["energy_drawn"]) and none["row"] is None
    assert none["best_design"] == "thesis" and none["best"] == pytest.approx(0.55)  # not f, h or sky
    assert [found[(9000.0, "iso-C", t)]["design"] for t in (0.2, 0.4, 0.6)] == ["p", None, None]
    assert found[(9000.0, "iso-C", 0.4)]["best"] == pytest.approx(0.25)
    rough = found[(0.0, "rough", 0.2)]
    assert rough["design"] is None and rough["best_design"] == "r" and rough["best"] == pytest.approx(-0.2)


def test_ties_in_energy_go_to_comfort_then_to_the_name():
    rows = [passive(), row("z", 0.5, 30.0), row("y", 0.5, 30.0), row("x", 0.55, 30.0)]
    (found,) = achievable.least_energy(rows, targets=(0.4,))
    assert found["design"] == "y"
    flags = pareto.front([(r["comfort"], r["energy_drawn"], r["feasible"]) for r in rows])
    assert dict(zip([r["design"] for r in rows], flags))["y"]  # the one chosen is on the front


def test_chosen_lists_each_design_once_with_its_targets():
    rows = [passive(), row("a", 0.3, 5.0), row("b", 0.7, 1.0)]
    picked = achievable.chosen(achievable.least_energy(rows))
    assert [(p["row"]["design"], p["targets"]) for p in picked] == [("b", [0.2]), ("a", [0.4, 0.6])]


def test_skyhook_is_placed_against_the_active_designs():
    places = {(p["cargo"], p["road"], p["design"]): p for p in achievable.skyhook_places(ROWS)}
    assert set(places) == {(0.0, "iso-C", "sky"), (9000.0, "iso-C", "sky"), (0.0, "rough", "sky_rough")}
    sky = places[(0.0, "iso-C", "sky")]
    # active designs of comfort ≤ 0.3: none usable (f is infeasible, h has no energy)
    assert sky["improvement"] == pytest.approx(0.7) and sky["active_design"] is None
    assert sky["verdict"] == "no active design rides as well" and not sky["dominated"]
    heavy = places[(9000.0, "iso-C", "sky")]
    assert heavy["improvement"] == pytest.approx(0.3) and heavy["active_design"] is None
    rows = [passive(), row("a", 0.6, 8.0), row("b", 0.4, 20.0), row("c", 0.2, 2.0, feasible=False)]
    rows += [row("sky", 0.6, 3.0, approach="skyhook"), row("sky2", 0.59, 9.0, approach="skyhook")]
    (first, second) = achievable.skyhook_places(rows)  # sky2 is not dominated by sky: both placed
    assert (first["active_design"], first["active_energy"], first["verdict"]) == ("a", 8.0, "active needs more")
    assert (second["active_design"], second["active_energy"], second["verdict"]) == ("b", 20.0, "active needs more")
    rows[1] = row("a", 0.55, 1.0)  # now an active design rides better for less: it dominates skyhook
    first = achievable.skyhook_places(rows)[0]
    assert first["verdict"] == "active needs less" and first["dominated"] and first["active_energy"] == 1.0
    rough = places[(0.0, "rough", "sky_rough")]
    assert not rough["feasible"] and rough["verdict"] == "infeasible" and "dtlc" in rough["reason"]
    assert rough["skyhook_designs"] == 2 and rough["improvement"] == pytest.approx(0.2)


def test_skyhook_lines_say_so_when_the_search_has_none():
    assert "no rows of the semi-active `skyhook`" in achievable_report._skyhook_lines([])[0]
    lines = "\n".join(achievable_report._skyhook_lines(achievable.skyhook_places(ROWS)))
    assert "sky rides 70.0 % better than passive for 0.00 kJ" in lines
    assert "no skyhook design is feasible (2 evaluated); the most comfortable, sky_rough (20.0 % better)" in lines


def test_a_levelled_design_runs_at_constant_speed_as_its_plain_family_design():
    """The levelled family's grid point on the thesis's plant, designed at the cargo, is the plain family's
    design at the same point (the same weights, limits and cargo; the power limits as the levelled files round
    them)."""
    levelled = {c.name: c for c in pareto.candidates(pareto.Settings(cargos=(9000.0,), designs=3))}
    design = levelled["quarter_levelled_002"].design()
    assert design.integral is not None and design.plant == "driving"
    constant = achievable.constant_speed_design(design, 9000.0)
    plain = levelled["quarter_002_9000kg"].design()
    assert constant.name == "quarter_levelled_002_unlevelled" and constant.integral is None
    same = ("approach", "design_cargo", "variant", "force_limit", "plant", "integral", "schedule")
    assert [getattr(constant, k) for k in same] == [getattr(plain, k) for k in same]
    assert constant.weights.states == plain.weights.states
    assert constant.weights.accelerations == plain.weights.accelerations
    assert constant.power_limits == pytest.approx(plain.power_limits, abs=0.01)  # the levelled file's, to 0.01 W
    constant.check_mode("limited")
    assert achievable.constant_speed_design(plain, 0.0) is plain


def test_a_searched_design_is_read_back_or_made_again(tmp_path):
    candidates = {c.name: c for c in pareto.candidates(pareto.Settings(cargos=(0.0,), designs=3))}
    rows = [row(f"half_levelled_00{i}", 1.0, 1.0, approach="half_levelled") for i in range(3)]
    assert achievable.resolve_design(rows[2], rows, tmp_path) == candidates["half_levelled_002"].design()
    assert achievable.resolve_design(passive(), rows, tmp_path) == load_design("passive")
    thesis = row("ride_quality_half", 1.0, 1.0, approach="half", source="thesis")
    assert achievable.resolve_design(thesis, rows, tmp_path) == load_design("ride_quality_half")


# ----------------------------------------------------------------------------------------- a real run

# passive and three levelled quarter-car designs at 0 kg on ISO C, 2 s runs: one meets the 20 % target
TINY = pareto.Settings(
    duration=2.0, cargos=(0.0,), roads=("iso-C",), designs=3, families=("quarter_levelled",), thesis=False
)


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    out = tmp_path_factory.mktemp("achievable")
    return out, achievable.study(out, TINY, progress=False, reuse=False)


def _summary(folder, spec):
    return sweep.Store(folder).get(sweep.run_key(spec))["summary"]


def test_the_section_is_written_with_its_numbers(tiny):
    out, result = tiny
    text = achievable_report.section(result)
    assert text.startswith("## 3h. What active suspension can achieve")
    met = [s for s in result["targets"] if s["design"]]
    assert met and any(s["design"] is None for s in result["targets"])  # at 2 s: 20 % met, 60 % not
    for s in met:
        assert f"{s['energy_drawn'] / 1e3:,.2f}" in text and s["design"] in text
    assert "none reaches it" in text and "up to 3 searched a family at each cargo" in text
    assert "at 0 kg on iso-C at 20 m/s, 2 s each, complex model" in text
    assert "achievable/search/pareto.png" in text and (out / "achievable" / "search" / "pareto.png").is_file()
    for name in ("targets", "constant_speed", "complex_model"):
        assert (out / "achievable" / f"{name}.csv").is_file()
    for line in text.splitlines():
        if line.startswith("|"):
            assert line.count("|") <= 9  # at most 8 columns


def test_the_chosen_designs_figures_are_their_runs_summaries(tiny):
    out, result = tiny
    rows, here = result["rows"], out / "achievable"
    picked = {s["design"]: s["row"] for s in result["targets"] if s["design"]}
    constant = {r["design"]: r for r in result["constant_speed"]}
    driving = {r["design"]: r for r in result["complex_model"]}
    assert set(constant) == set(driving) == set(picked) | {"passive"}
    specs = {}
    for name, source in list(picked.items()) + [("passive", achievable.passive_of(rows))]:
        design = achievable.resolve_design(source, rows, result["search"])
        fields = dict(cargo=source["cargo"], road=source["road"], speed=20.0, duration=2.0, seed=0)
        specs[name] = (
            RunSpec(controller=achievable.constant_speed_design(design, source["cargo"]), mode="limited", **fields),
            RunSpec(controller=design, mode="nonlinear", **fields),
        )
    base = _summary(here / "constant_speed", specs["passive"][0])
    base_drive = _summary(here / "complex_model", specs["passive"][1])
    passive_per_m = base_drive["energy"]["engine"] / base_drive["driving"]["distance"]
    assert base["energy"]["actuator_drawn"] == 0.0 and base["energy"]["damper_recoverable"] > 0
    for name, (constant_spec, driving_spec) in specs.items():
        summary, drive = (
            _summary(here / "constant_speed", constant_spec),
            _summary(here / "complex_model", driving_spec),
        )
        assert summary["mode"] == "limited" and drive["mode"] == "nonlinear"
        energy = summary["energy"]
        assert constant[name]["drawn_J"] == energy["actuator_drawn"]
        assert constant[name]["recoverable_J"] == pytest.approx(0.4 * (energy["damper_f"] + energy["damper_r"]))
        vs = energy["actuator_drawn"] - energy["damper_recoverable"] + base["energy"]["damper_recoverable"]
        assert constant[name]["vs_passive_J"] == pytest.approx(vs, rel=1e-12, abs=1e-9)
        assert constant[name]["comfort_vs_passive"] == pytest.approx(summary["comfort"] / base["comfort"])
        per_m = (drive["energy"]["engine"] + drive["energy"]["actuator_drawn"]) / drive["driving"]["distance"]
        assert driving[name]["total_J_per_m"] == pytest.approx(per_m, rel=1e-12)
        assert driving[name]["vs_passive_J_per_m"] == pytest.approx(per_m - passive_per_m, rel=1e-9, abs=1e-9)
        regenerative = per_m - drive["energy"]["damper_recoverable"] / drive["driving"]["distance"]
        passive_regenerative = (
            passive_per_m - base_drive["energy"]["damper_recoverable"] / base_drive["driving"]["distance"]
        )
        assert driving[name]["vs_passive_regenerative_J_per_m"] == pytest.approx(
            regenerative - passive_regenerative, rel=1e-9, abs=1e-9
        )
        assert 35.0 < drive["driving"]["distance"] < 45.0  # 2 s at 20 m/s under cruise control
        search = picked.get(name) or achievable.passive_of(rows)  # the complex-model run repeats the search's
        assert drive["comfort"] == pytest.approx(search["comfort"], rel=1e-9)
        assert drive["energy"]["actuator_drawn"] == pytest.approx(search["energy_drawn"], rel=1e-9, abs=1e-9)


def test_rows_of_the_pareto_experiment_are_reused(tiny, tmp_path, monkeypatch):
    out, result = tiny
    shutil.copytree(result["search"], tmp_path / "pareto", ignore=shutil.ignore_patterns("sweep"))
    shutil.rmtree(tmp_path / "pareto" / "designs")  # the chosen designs are made again from their grid points

    def refuse(*args, **kwargs):
        raise AssertionError("the search ran again")

    monkeypatch.setattr(pareto, "run", refuse)
    again = achievable.study(tmp_path, TINY, progress=False)
    assert again["reused"] and again["search"] == tmp_path / "pareto"
    assert "`pareto/pareto.csv` (reused, not run again)" in achievable_report.section(again)
    for first, second in zip(result["constant_speed"], again["constant_speed"]):
        assert first == second
    assert [r["total_J_per_m"] for r in result["complex_model"]] == [r["total_J_per_m"] for r in again["complex_model"]]


# --------------------------------------------------------------- the supply: η = 0.5/0 and 1/1, every mode


@pytest.fixture(scope="module")
def supplies(tmp_path_factory):
    """ride_quality_half at 9 t on the rough road, 2 s, a trace row every physics step, in every mode, with the
    vehicle files' ``[actuator]`` at η_m/η_g = 0.5/0 and 1/1."""
    folder = tmp_path_factory.mktemp("vehicles")
    vehicles = {}
    for name, (motoring, regenerating) in {"half": (0.5, 0.0), "ideal": (1.0, 1.0)}.items():
        path = folder / f"{name}.toml"
        path.write_text(f"[actuator]\nmotoring_efficiency = {motoring}\nregenerating_efficiency = {regenerating}\n")
        vehicles[name] = load_vehicle(path)
    keys = [(mode, name) for mode in ("linear", "limited", "nonlinear") for name in vehicles]
    specs = [
        RunSpec(
            controller="ride_quality_half",
            cargo=9000.0,
            road="rough",
            speed=20.0,
            duration=2.0,
            mode=mode,
            vehicle=vehicles[name],
            log_rate=1000.0,
        )
        for mode, name in keys
    ]
    return dict(zip(keys, simulate_many(specs, progress=False)))


def _trace_work(result) -> tuple[float, float]:
    """Both actuators' positive and net work from the trace: W_k = F_k·(v_k + v_k+1)/2·dt (docs/design.md,
    section 8), each step's sign on its own for the positive part."""
    dt = result.spec.dt
    positive = net = 0.0
    for axle in "fr":
        force, velocity = result.column(f"act_force_{axle}"), result.column(f"susp_vel_{axle}")
        assert np.allclose(result.column(f"act_power_{axle}"), force * velocity, rtol=1e-6, atol=1e-3)
        work = force[:-1] * 0.5 * (velocity[:-1] + velocity[1:]) * dt
        positive += float(np.sum(np.maximum(work, 0.0)))
        net += float(np.sum(work))
    return positive, net


@pytest.mark.parametrize("mode", ["linear", "limited", "nonlinear"])
def test_half_efficiency_draws_twice_the_positive_work_and_an_ideal_supply_the_net_work(supplies, mode):
    """η = 0.5/0: drawn = 2 × the actuators' positive work; η = 1/1: drawn = their net work. Checked against the
    summary's work keys and against the work made from the trace (a row every physics step, written to about 10
    significant digits: each step's work carries a relative error of ~1e-9, so 1e-6 of the positive work bounds
    the sums' error with room, while the positive and the net work differ by tens of per cent)."""
    lossy, ideal = supplies[(mode, "half")], supplies[(mode, "ideal")]
    assert lossy.summary["vehicle"]["actuator"] == {"motoring_efficiency": 0.5, "regenerating_efficiency": 0.0}
    for result in (lossy, ideal):
        energy = result.summary["energy"]
        positive, net = _trace_work(result)
        assert positive > 1e3 and net < 0.9 * positive  # the actuators both give and take back
        summary_positive = energy["actuator_positive_f"] + energy["actuator_positive_r"]
        assert summary_positive == pytest.approx(positive, rel=1e-6)
        assert energy["actuator_f"] + energy["actuator_r"] == pytest.approx(net, abs=1e-6 * positive)
    half = lossy.summary["energy"]
    assert half["actuator_drawn"] == pytest.approx(2.0 * _trace_work(lossy)[0], rel=1e-6)
    assert half["actuator_drawn"] == pytest.approx(2.0 * (half["actuator_positive_f"] + half["actuator_positive_r"]))
    assert half["actuator_regenerated"] == 0.0
    energy = ideal.summary["energy"]
    positive, net = _trace_work(ideal)
    assert energy["actuator_drawn"] == pytest.approx(net, abs=1e-6 * positive)
    assert energy["actuator_drawn"] == pytest.approx(energy["actuator_f"] + energy["actuator_r"], abs=1e-9 * positive)
    assert energy["actuator_regenerated"] == pytest.approx(positive - net, rel=1e-6)
    if mode == "nonlinear":  # the trace carries the supply too, cumulatively
        assert ideal.column("work_actuator_drawn")[-1] == pytest.approx(energy["actuator_drawn"], rel=1e-9)
        assert lossy.column("work_actuator_drawn")[-1] == pytest.approx(half["actuator_drawn"], rel=1e-9)


def test_the_section_is_an_experiment_of_its_own_and_of_reproduce():
    from mjsusp.app.cli import build_parser
    from mjsusp.study.registry import NAMES, STUDIES

    assert "achievable" in NAMES and STUDIES["achievable"].title == "what active suspension can achieve"
    assert STUDIES["achievable"].in_report
    args = build_parser().parse_args(["experiment", "achievable", "--quick", "--out", "study"])
    assert (args.name, args.quick) == ("achievable", True)


def test_a_complex_model_cost_within_the_step_s_error_of_passive_is_called_a_tie():
    """The full search's 18 000 kg design, +0.8 kJ/km against a regenerative passive truck at 1 ms, −0.1 at 0.25 ms
    (scripts/step_error.py): the report names it a tie; one 20 kJ/km off is not."""
    from mjsusp.study.achievable_report import STEP_ERROR_KJ_KM, _tied

    rows = [
        {"design": "quarter_levelled_002", "cargo": 18000.0, "road": "iso-C", "vs_passive_regenerative_J_per_m": 0.78},
        {"design": "quarter_levelled_008", "cargo": 9000.0, "road": "iso-C", "vs_passive_regenerative_J_per_m": 20.3},
    ]
    text = _tied(rows, "vs_passive_regenerative_J_per_m")
    assert text.startswith(f"; within the time step's error of passive (±{STEP_ERROR_KJ_KM:g} kJ/km at 1 ms), a tie")
    assert "quarter_levelled_002" in text and "quarter_levelled_008" not in text
    assert _tied(rows[1:], "vs_passive_regenerative_J_per_m") == ""


def test_the_step_error_script_reruns_the_search_s_design_closest_to_passive(tiny):
    """``scripts/step_error.py --search DIR`` (README's break-even within the step's error): of the chosen designs
    in the complex model, the one whose regenerative cost is nearest passive's, run at the search's settings; at
    1 ms its figure is the study's own (the same runs)."""
    out, _ = tiny
    script = load_script("step_error")
    row = script.closest_to_passive(out)
    with open(out / "achievable" / "complex_model.csv", encoding="utf-8", newline="") as stream:
        chosen = [r for r in csv.DictReader(stream) if r["design"] != "passive" and r["diverged"] == "False"]
    study = {(r["design"], float(r["cargo"]), r["road"]): float(r["vs_passive_regenerative_J_per_m"]) for r in chosen}
    key = (row["design"], row["cargo"], row["road"])
    assert key == min(study, key=lambda k: abs(study[k]))
    table = script.rows(row["ran"], row["cargo"], row["road"], row["duration"], row["seed"], row["speed"])
    assert table[0]["dt"] == 1e-3
    assert table[0]["vs_passive_regenerative"] == pytest.approx(study[key], rel=1e-9, abs=1e-9)
