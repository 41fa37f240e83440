import json
import math

import numpy as np
import pytest
from conftest import assert_quoted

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


def test_the_mid_step_velocities_bring_the_heave_error_to_readmes_figure():
    """README, how the MuJoCo truck is built (and docs/design.md, section 8): with the velocities at the middle of
    each step, ride_quality_half at 9 t on ISO C, 20 s at 1 ms, has a heave-acceleration NRMSE against the linear
    model of 0.24 % (``mjsusp validate``'s case and seed)."""
    from mjsusp.analysis.validate import Case, time_domain

    (heave,) = [
        c for c in time_domain(Case("ride_quality_half", 9000.0, "iso-C", duration=20.0)) if c.quantity == "zddot_cg"
    ]
    assert heave.passed and 0.0 < heave.error < 0.01
    assert_quoted((100.0 * heave.error, "0.24", "ride_quality_half's heave-acceleration NRMSE (%) at 1 ms"))


def test_validate_runs_readmes_48_time_domain_cases():
    """README: ``mjsusp validate``'s full run has 48 time-domain cases (every shipped constant-speed design at 0,
    9000 and 18 000 kg on ISO C and the sines road; counted from its suite, not run)."""
    from mjsusp.analysis.validate import suite

    labels = [label for label, _ in suite(quick=False)]
    cases = [label for label in labels if label.endswith(" dt 1 ms") and (" iso-C " in label or " sines " in label)]
    assert len(cases) == len(set(cases)) == 48


@pytest.mark.slow
def test_the_levelled_designs_agree_with_the_driving_plant_within_readmes_range():
    """README, how the MuJoCo truck is built: the levelled designs against the driving plant's linear response
    within 1.3–4.6 % (heave-acceleration NRMSE, every levelled design at 0, 9000 and 18 000 kg)."""
    from mjsusp.analysis.validate_levelled import LEVELLED, levelled_agreement

    errors = [c.error for d in LEVELLED for m in (0.0, 9000.0, 18000.0) for c in levelled_agreement(d, m)]
    assert len(errors) == 21
    assert_quoted(
        (100.0 * min(errors), "1.3", "the levelled designs' smallest NRMSE (%)"),
        (100.0 * max(errors), "4.6", "the levelled designs' largest NRMSE (%)"),
    )
