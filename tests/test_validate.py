import json
import math

import numpy as np
import pytest

from mjsusp.analysis.validate import Check, linear_modes, mujoco_modes, nrmse


@pytest.mark.slow
def test_validate_quick_meets_every_bound(cli, tmp_path):
    result = cli("validate", "--quick", "--json", "--out", str(tmp_path / "v"))
    assert result.returncode == 0, result.stdout[-2000:] + result.stderr
    checks = json.loads(result.stdout)
    kinds = {c["kind"] for c in checks}
    assert kinds == {"time", "modes", "static", "cost", "convergence", "driving"}
    assert all(c["passed"] for c in checks)
    heave = [c for c in checks if c["kind"] == "time" and c["quantity"] == "zddot_cg"]
    assert len(heave) == 3 and max(c["error"] for c in heave) <= 0.03
    order = [c for c in checks if c["quantity"].startswith("order")]
    assert order and all(c["mujoco"] > 0.5 for c in order)  # the error falls as dt falls
    assert (tmp_path / "v" / "validation.csv").exists() and list((tmp_path / "v" / "plots").glob("*.png"))


def test_nrmse_of_a_hand_computed_signal():
    t = np.linspace(0, 1, 1001)
    reference = np.sin(2 * np.pi * t)
    assert nrmse(reference * 1.02, reference) == pytest.approx(0.02, rel=1e-9)
    assert nrmse(reference + 0.01, reference) == pytest.approx(0.01 / math.sqrt(np.mean(reference**2)), rel=1e-9)
    assert math.isnan(nrmse(reference, 0 * reference))


def test_check_verdict():
    assert Check("time", "c", "q", 0.029, 0.03).passed and not Check("time", "c", "q", -0.031, 0.03).passed


@pytest.mark.parametrize("controller", ["passive", "road_holding_quarter"])
def test_mujoco_modes_are_the_linear_models(controller):
    mine = mujoco_modes(controller, 0.0)
    reference = linear_modes(controller, 0.0)
    assert mine.size == reference.size == 8
    for eigenvalue in reference:
        assert np.min(np.abs(mine - eigenvalue)) < 0.01 * abs(eigenvalue)


def test_a_wrong_truck_is_caught():
    """Modes of the truck at 18 t against the linear model at 0 kg: the comparison must see the difference."""
    assert np.min(np.abs(mujoco_modes("passive", 18000.0)[:, None] - linear_modes("passive", 0.0)), axis=0).max() > 0.1


def test_driving_checks_leave_out_designs_that_sit_on_their_bushings():
    from mjsusp.analysis.validate import cruise_hold, driving_agreement, driving_geometry

    assert driving_geometry("passive", 9000.0) == 0.6
    assert driving_geometry("ride_quality_half", 9000.0) == 0.0  # 100 kN m/rad < 2 × 96 kN m/rad overturning
    assert (
        driving_geometry("ride_quality_quarter", 9000.0) is None
        and driving_agreement("ride_quality_quarter", 0.0) == []
    )
    (check,) = cruise_hold(0.0, duration=8.0)
    assert check.passed and check.mujoco == pytest.approx(20.0, abs=0.1)
