"""The small parts of preview and MPC, each against an independent statement: the sampled cost against a
quadrature, the heights' feedforward against its definition, the road a run needs, the table's percentages."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.integrate
import scipy.linalg

from mjsusp.design import preview as pv
from mjsusp.design.lqr import design_gains
from mjsusp.laws.designs import load_design
from mjsusp.sim.spec import preview_reach
from mjsusp.study.tables import signed_percent


def test_the_sampled_cost_is_the_integral_of_the_cost_over_a_held_sample():
    """Van Loan's Q_d, N_d, R_d against the quadrature of (x(t); u)ᵀ·W·(x(t); u) over Ts with u held, x(t) from the
    matrix exponential, for a random x₀ and u."""
    design = design_gains("half", "road_holding", 9000.0).designs[0]
    A, B, Ts = design.model.A, design.model.B, 0.005
    Q, N, R = pv.sampled_cost(A, B, design.Q, design.N, design.R, Ts)
    rng = np.random.default_rng(1)
    x0, u = rng.normal(size=8) * 1e-2, rng.normal(size=2) * 1e3
    block = np.zeros((10, 10))
    block[:8, :8], block[:8, 8:] = A, B

    def integrand(t: float) -> float:
        xu = scipy.linalg.expm(block * t) @ np.concatenate([x0, u])
        x = xu[:8]
        return x @ design.Q @ x + 2 * x @ design.N @ u + u @ design.R @ u

    exact, _ = scipy.integrate.quad(integrand, 0.0, Ts, epsabs=0, epsrel=1e-12)
    assert x0 @ Q @ x0 + 2 * x0 @ N @ u + u @ R @ u == pytest.approx(exact, rel=1e-9)
    Ad, Bd, Ed = pv.sampled_plant(A, B, design.model.L, Ts)
    np.testing.assert_allclose(Ad, scipy.linalg.expm(A * Ts), rtol=1e-12, atol=1e-15)
    assert Ed.shape == (8, 2)


def test_the_heights_feedforward_is_the_velocities_feedforward():
    """u_ff = −Σ_i K_i·w_i with w_i = (h_{i+1} − h_i)/Ts equals F·h for any heights: F_j = (K_j − K_{j−1})/Ts."""
    rng = np.random.default_rng(2)
    gains, Ts = rng.normal(size=(2, 7)), 0.004
    heights = rng.normal(size=8)
    direct = -gains @ (np.diff(heights) / Ts)
    np.testing.assert_allclose(pv.height_feedforward(gains, Ts) @ heights, direct, rtol=1e-12)


def test_a_run_needs_the_road_its_sensor_reads():
    assert preview_reach(load_design("ride_quality_half")) == 0.0
    assert preview_reach(load_design("ride_quality_half_preview")) == pytest.approx(6.1)
    assert preview_reach(load_design("ride_quality_half_wheelbase")) == pytest.approx(0.1)


def test_a_preview_summary_states_what_the_law_reads():
    design = load_design("road_holding_half_preview")
    truck = design_gains("half", "road_holding", 18000.0).designs[0].model.truck
    register = design.preview_register(truck)
    summary = pv.preview_summary(register, design.preview)
    assert summary["points"] == register.offsets.size == 98 and summary["time"] == pytest.approx(0.3, abs=0.003)
    assert summary["sample"] * 37 == pytest.approx(truck.wheelbase)


@pytest.mark.parametrize(("fraction", "text"), [(0.1234, "+12.3 %"), (-0.05, "-5.0 %"), (0.0, "+0.0 %")])
def test_a_change_reads_as_a_signed_percentage(fraction, text):
    assert signed_percent(fraction) == text
