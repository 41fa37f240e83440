"""The ledgers' residual is a fraction of an energy scale that cannot vanish, and a run's end checks what the
ledger promises (mjsusp/sim/ledger.py): every loss ≥ 0 and the residual within its bound, or the summary says
which promise broke."""

from __future__ import annotations

import numpy as np
import pytest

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
    assert broken["ledger_violations"] == ["the energy balance does not close: residual 0.02 of 1000 J (bound 0.01)"]
    assert not checked({**ledger, "slip_r": 1.0, "balance_residual": float("nan")}, ("slip_r",))["ledger_holds"]


def test_a_pothole_the_point_contact_cannot_follow_is_flagged(tmp_path):
    """A 0.3 m deep, 0.5 m long pothole: the tire's point contact falls into it and strikes its far edge within a
    step, and the balance does not close; the summary says so rather than passing it off."""
    x = np.arange(0.0, 800.0, 0.05)
    z = np.where((x > 300.0) & (x < 300.5), -0.3, 0.0)
    road = tmp_path / "pothole.csv"
    road.write_text("x,z\n" + "\n".join(f"{a:.2f},{b:.3f}" for a, b in zip(x, z)), encoding="utf-8")
    energy = simulate(RunSpec(controller="passive", cargo=0.0, road=str(road), duration=17.0, mode="limited")).summary[
        "energy"
    ]
    assert not energy["ledger_holds"] and abs(energy["balance_residual"]) > RESIDUAL_BOUND
    assert energy["ledger_violations"][-1].startswith("the energy balance does not close")


def test_simulate_warns_in_one_line_where_the_ledger_does_not_hold(cli, tmp_path):
    x = np.arange(0.0, 800.0, 0.05)
    road = tmp_path / "pothole.csv"
    road.write_text("x,z\n" + "\n".join(f"{a:.2f},{-0.3 if 300.0 < a < 300.5 else 0.0:.3f}" for a in x),
                    encoding="utf-8")  # fmt: skip
    args = ["--cargo", "0", "--road", str(road), "--mode", "limited", "--duration", "17", "--out", str(tmp_path / "r")]
    result = cli("simulate", "--controller", "passive", *args)
    assert result.returncode == 0
    warned = [line for line in result.stderr.splitlines() if "energy ledger does not hold" in line]
    assert len(warned) == 1 and "residual" in warned[0]
    flat = cli("simulate", "--controller", "passive", "--cargo", "0", "--road", "flat", "--duration", "1", "--mode",
               "limited", "--out", str(tmp_path / "flat"))  # fmt: skip
    assert flat.returncode == 0 and "ledger" not in flat.stderr
