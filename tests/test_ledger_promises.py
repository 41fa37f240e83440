"""The ledgers' residual is a fraction of an energy scale that cannot vanish, and a run's end checks what the
ledger promises (mjsusp/sim/ledger.py): every loss ≥ 0 and the residual within its bound, or the summary says
which promise broke."""

from __future__ import annotations

from dataclasses import replace

import pytest
from conftest import load_script, pothole_road

from mjsusp.rollout import RunSpec, simulate
from mjsusp.sim.ledger import ENERGY_FLOOR, RESIDUAL_BOUND, checked, energy_scale


def test_the_energy_scale_is_the_largest_flow_and_never_below_its_floor():
    assert energy_scale(5.0, -7.0, 2.0) == 7.0 and energy_scale(9.0, 3.0, -4.0) == 9.0
    assert energy_scale(1e-25, 0.0, -3e-20) == ENERGY_FLOOR == 1.0
    assert energy_scale(1.0, 2.0, -30.0) == 30.0


@pytest.mark.parametrize("mode", ["linear", "limited", "nonlinear"])
def test_a_run_that_dissipates_nothing_has_a_residual_that_means_something(mode):
    """Passive on a flat road: nothing moves at constant speed (the residual was ~1e15 of 1e-16 J before the scale);
    in the complex model the engine's work against drag is the scale."""
    energy = simulate(RunSpec(controller="passive", cargo=1.0, road="flat", duration=2.0, mode=mode)).summary["energy"]
    assert energy["energy_scale"] >= ENERGY_FLOOR and energy["ledger_holds"] and energy["ledger_violations"] == []
    assert abs(energy["balance_residual"]) < 1e-6
    if mode != "nonlinear":
        assert energy["energy_scale"] == ENERGY_FLOOR and energy["dissipated"] < 1e-12


def test_an_active_run_s_residual_is_its_balance_error_over_the_largest_flow():
    energy = simulate(RunSpec(controller="ride_quality_half", cargo=9000.0, road="iso-C", duration=3.0,
                              mode="limited")).summary["energy"]  # fmt: skip
    stored = energy["mechanical_end"] - energy["mechanical_start"]
    stored += energy["tire_spring_end"] - energy["tire_spring_start"]
    stored += energy["half_step_end"] - energy["half_step_start"]
    supplied = energy["road_f"] + energy["road_r"] + energy["actuator_f"] + energy["actuator_r"]
    scale = max(energy["dissipated"], abs(supplied), abs(stored))
    assert energy["energy_scale"] == scale > 1000.0
    assert energy["balance_residual"] == pytest.approx((stored - (supplied - energy["dissipated"])) / scale)
    assert energy["ledger_holds"]


def test_a_broken_promise_is_named():
    ledger = {"energy_scale": 1000.0, "balance_residual": 1e-4, "slip_r": -12154.0, "drag": 3.0}
    result = checked(dict(ledger), ("drag", "slip_r"))
    assert not result["ledger_holds"] and result["ledger_violations"] == [
        "slip_r is -12154 J: a loss below 0 (negative dissipation)"
    ]
    rounding = checked({**ledger, "slip_r": -1e-7}, ("drag", "slip_r"))  # −1e-10 of the scale: rounding
    assert rounding["ledger_holds"]
    broken = checked({**ledger, "slip_r": 1.0, "balance_residual": 2 * RESIDUAL_BOUND}, ("drag", "slip_r"))
    assert broken["ledger_violations"] == [
        "the energy balance does not close: residual 0.002 of 1000 J (bound 0.001); beyond the bound is most often the "
        "time step's own error over fast contact events (a tire lifting off or crossing a rough road's kinks), which a "
        "smaller step shows (--dt, --step-halvings)"
    ]
    assert not checked({**ledger, "slip_r": 1.0, "balance_residual": float("nan")}, ("slip_r",))["ledger_holds"]


def test_a_pothole_the_tire_strikes_within_a_step_is_flagged_and_a_finer_step_closes_it(tmp_path):
    """A 0.3 m deep, 0.5 m long pothole (enveloped), empty, ``limited``: the tire lifts off into it and strikes its far
    edge within a step, and at 1 ms the step's own error leaves the balance open (measured -6.9e-3: 17 J of 2.4 kJ);
    the summary of a run held at its step says so rather than passing it off, and a finer step closes it (-6.6e-4 at
    0.25 ms). The same road in ``linear`` mode, with no lift-off, closes to rounding (measured 4e-7)."""
    road = pothole_road(tmp_path)

    def energy(mode: str, dt: float) -> dict:
        spec = RunSpec(controller="passive", cargo=0.0, road=road, duration=17.0, mode=mode, dt=dt, step_halvings=0)
        return simulate(spec, progress=False).summary["energy"]

    coarse = energy("limited", 1e-3)
    assert not coarse["ledger_holds"] and abs(coarse["balance_residual"]) > RESIDUAL_BOUND
    assert coarse["ledger_violations"][-1].startswith("the energy balance does not close")
    fine = energy("limited", 2.5e-4)
    assert fine["ledger_holds"] and abs(fine["balance_residual"]) < abs(coarse["balance_residual"]) / 5
    assert abs(energy("linear", 1e-3)["balance_residual"]) < 1e-5


@pytest.mark.parametrize("mode", ["linear", "limited"])
@pytest.mark.parametrize("controller", ["passive", "ride_quality_half"])
def test_the_constant_speed_ledger_closes_on_a_rough_road(mode, controller):
    """ISO D, 9 000 kg, 20 s: the road works on the tire damper with the damper's force held over its step, as every
    other force works; with the trapezoid rule for the whole tire force it put ½(F_td,k+1 − F_td,k)·Δz_r into the road
    and left 2.7e-3 to 5.3e-3 open (measured 1.5e-6 to 2.7e-5 now)."""
    spec = RunSpec(controller=controller, cargo=9000.0, road="iso-D", duration=20.0, mode=mode)
    energy = simulate(spec, progress=False).summary["energy"]
    assert energy["ledger_holds"] and abs(energy["balance_residual"]) < 1e-4


def test_simulate_warns_in_one_line_where_the_ledger_does_not_hold(cli, tmp_path):
    """Held at its step (``--step-halvings 0``), the pothole's run warns; by default it halves its step twice, says
    so in one line and does not warn."""
    args = ["--cargo", "0", "--road", pothole_road(tmp_path), "--mode", "limited", "--duration", "17"]
    result = cli("simulate", "--controller", "passive", *args, "--step-halvings", "0", "--out", str(tmp_path / "r"))
    assert result.returncode == 0
    warned = [line for line in result.stderr.splitlines() if "energy ledger does not hold" in line]
    assert len(warned) == 1 and "residual" in warned[0]
    halved = cli("simulate", "--controller", "passive", *args, "--out", str(tmp_path / "h"))
    assert halved.returncode == 0 and "does not hold" not in halved.stderr
    noted = [line for line in halved.stderr.splitlines() if "missed its bound" in line]
    assert noted == [
        "mjsusp: the energy ledger missed its bound at dt 0.001 s (residual -0.00695) and 0.0005 s (residual "
        "-0.00319): the run is the one at 0.00025 s (residual -0.000662; --step-halvings 0 keeps --dt)"
    ]
    flat = cli("simulate", "--controller", "passive", "--cargo", "0", "--road", "flat", "--duration", "1", "--mode",
               "limited", "--out", str(tmp_path / "flat"))  # fmt: skip
    assert flat.returncode == 0 and "ledger" not in flat.stderr


def test_the_residual_table_s_script_runs_every_feature_in_every_mode(tmp_path):
    """``scripts/ledger_residuals.py --quick`` (docs/design.md, section 9.4): a row per feature kind, ISO C-E and
    the pothole's three steps; every ``linear`` residual over a feature within 1e-4 (measured ≤ 2.4e-5 over 7 s) and
    on ISO C-E within the bound (1.7e-4 over 14 s: the last step's half-step term, bounded, on a smaller scale), the
    pothole's shrinking with the step."""
    script = load_script("ledger_residuals")
    table = script.residuals(tmp_path, quick=True)
    assert list(table)[:5] == ["steps up", "steps down", "potholes", "bump", "ISO C-E"]
    for row in list(table)[:5]:
        assert set(table[row]) == set(script.MODES) and table[row]["linear"] < (1e-4 if row != "ISO C-E" else 1e-3)
    pothole = [table[row]["limited"] for row in list(table)[5:]]
    assert len(pothole) == 3 and pothole[0] > RESIDUAL_BOUND > pothole[2]
    text = script.markdown(table)
    assert text.count("\n") == 2 + len(table) and "| pothole 0.3 x 0.5 m, empty, 0.25 ms | – |" in text
    halving = script.halving(tmp_path, quick=True)  # the two potholes (README quotes the first's three steps)
    assert list(halving) == [row for row, *_ in script.HALVING_CASES[:2]]
    for cells in halving.values():
        assert cells["1 ms"] > RESIDUAL_BOUND > cells["0.25 ms"] > cells["0.125 ms"] and cells["ends at"] == 2.5e-4
    quoted = "| pothole 0.3 x 1 m, empty, limited, 10 s | 4.4e-03 | 1.3e-03 | 4.8e-04 |"  # README's figures
    assert quoted in script.halving_markdown(halving)


def test_the_complex_model_s_ledger_misses_on_a_rough_road_at_1_ms_and_its_run_halves_its_step():
    """ride_quality_half on ISO C at 9 000 kg for 5 s: the complex model's tire crossing the road's vertices leaves
    1.5e-3 at 1 ms (beyond the bound, 1e-3, as in every mode), flagged at that step; the run by default halves its
    step once and closes (1.9e-4 at 0.5 ms)."""
    spec = RunSpec(controller="ride_quality_half", cargo=9000.0, road="iso-C", duration=5.0, mode="nonlinear")
    coarse = simulate(replace(spec, step_halvings=0), progress=False).summary["energy"]
    assert RESIDUAL_BOUND < abs(coarse["balance_residual"]) and not coarse["ledger_holds"]
    halved = simulate(spec, progress=False).summary
    assert halved["dt"] == 5e-4 and halved["step"]["halvings"] == 1 and halved["energy"]["ledger_holds"]
    assert halved["step"]["missed"] == [{"dt": 1e-3, "balance_residual": coarse["balance_residual"]}]
    assert abs(halved["energy"]["balance_residual"]) < abs(coarse["balance_residual"]) / 5


def test_the_step_error_script_compares_a_design_with_passive_at_three_steps():
    """``scripts/step_error.py`` (README's achievable paragraph): each step a row; the design's cost against passive
    converges with the step (road_holding_half_levelled, ISO C, 18 000 kg, 3 s: within 5 % of each other), each
    figure the difference of the two runs' own per-km figures."""
    script = load_script("step_error")
    table = script.rows("road_holding_half_levelled", 18000.0, "iso-C", 3.0, 0)
    assert [row["dt"] for row in table] == list(script.STEPS)
    costs = [row["vs_passive"] for row in table]
    assert min(costs) > 0.0 and max(costs) - min(costs) < 0.05 * max(costs)
    residuals = [max(abs(row["residual_passive"]), abs(row["residual_design"])) for row in table]
    assert residuals[0] > RESIDUAL_BOUND > residuals[-1]  # each at its own step: 1.7e-3 at 1 ms, 2.3e-4 at 0.25 ms
    assert all(row["vs_passive_regenerative"] != row["vs_passive"] for row in table)
