import dataclasses

import control as ct
import numpy as np
import pytest

from mjsusp.design.gain_table import matches_printed
from mjsusp.design.linear import LinearModel, half_car, quarter_car
from mjsusp.design.lqr import cost_output, design_gains, lqr_gain
from mjsusp.design.thesis_tables import CARGOS, MISPRINTS, TABLES
from mjsusp.design.weights import WeightSet, weight_names, weight_set
from mjsusp.model.vehicle import Vehicle


@pytest.mark.parametrize("weights", ["ride_quality", "road_holding", "heavily_road_holding"])
@pytest.mark.parametrize("axle", ["front", "rear"])
def test_cost_output_gives_the_thesis_q_n_r(weights, axle):
    """Q = CᵀC, N = CᵀD, R = DᵀD equal eqs 5-29…5-31 term by term."""
    truck = Vehicle().loaded(4500)
    model = quarter_car(truck, axle)
    rho = weight_set("quarter", weights).states
    ms = truck.sprung_mass_front if axle == "front" else truck.sprung_mass_rear
    p = truck.front if axle == "front" else truck.rear
    ks, bs = p.suspension_stiffness, p.suspension_damping
    q_thesis = np.array(
        [
            [rho[0] + ks**2 / ms**2, bs * ks / ms**2, 0, -bs * ks / ms**2],
            [bs * ks / ms**2, rho[1] + bs**2 / ms**2, 0, -(bs**2) / ms**2],
            [0, 0, rho[2], 0],
            [-bs * ks / ms**2, -(bs**2) / ms**2, 0, rho[3] + bs**2 / ms**2],
        ]
    )
    n_thesis = np.array([[-ks], [-bs], [0], [bs]]) / ms**2
    r_thesis = np.array([[1 / ms**2]])
    c, d = cost_output(model, weight_set("quarter", weights))
    np.testing.assert_allclose(c.T @ c, q_thesis, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(c.T @ d, n_thesis, rtol=1e-12)
    np.testing.assert_allclose(d.T @ d, r_thesis, rtol=1e-12)
    design = lqr_gain(model, weight_set("quarter", weights))
    # R⁻¹Nᵀ cancels the passive spring and damper (§5.5)
    np.testing.assert_allclose(np.linalg.solve(design.R, design.N.T)[0], [-ks, -bs, 0, bs], rtol=1e-12)


def printed_cases() -> list:
    return [pytest.param(t, c, id=f"table{t.number}-{c:g}kg") for t in TABLES for c in CARGOS]


@pytest.mark.parametrize("table, cargo", printed_cases())
def test_thesis_variant_reproduces_printed_tables(table, cargo):
    gains = design_gains(table.approach, table.weights, cargo, "thesis")
    printed_front, printed_rear = table.gains(cargo)
    for side, computed, printed in [("front", gains.front, printed_front), ("rear", gains.rear, printed_rear)]:
        for index, (value, reference) in enumerate(zip(computed, printed)):
            misprint = MISPRINTS.get((table.number, side, index + 1, cargo))
            if table.approach == "quarter":  # Tables 5.3/5.5: ±1 in the last printed digit
                ok = abs(value - reference) <= 1.0
            else:  # Tables 6.2/6.4: ±2 or 0.2 %
                ok = matches_printed(value, reference)
            if misprint is None:
                assert ok, f"Table {table.number} {side} G{index + 1} at {cargo:g} kg: {value:.1f} vs {reference}"
            else:
                # a misprint: the printed value is NOT reproduced, and the model's value is the corrected one
                assert not ok and abs(value - misprint) <= 2.0, (value, reference, misprint)


def test_table_6_2_misprint_is_the_only_one():
    assert MISPRINTS == {("6.2", "rear", 8, 0.0): 20390.0}


def test_physical_half_car_gains_differ_from_the_thesis_tables():
    physical = design_gains("half", "ride_quality", 0.0)
    thesis = design_gains("half", "ride_quality", 0.0, "thesis")
    assert abs(physical.front[1] - thesis.front[1]) > 5000  # G2 front: −12 7xx against −22 800


SHIPPED = [(a, w) for a in ("quarter", "half") for w in weight_names(a) if (a, w) != ("quarter", "ride_quality_pitch")]


@pytest.mark.parametrize("approach, weights", SHIPPED)
@pytest.mark.parametrize("cargo", [0.0, 9000.0, 18000.0])
def test_care_residual_and_stability(approach, weights, cargo):
    gains = design_gains(approach, weights, cargo)
    for design in gains.designs:
        assert design.care_residual() < 1e-9
        assert np.all(design.poles.real < 0)
        closed = design.model.A - design.model.B @ design.gain
        eigenvalues = np.linalg.eigvals(closed)
        for pole in design.poles:
            assert np.min(np.abs(eigenvalues - pole)) <= 1e-6 * abs(pole)
        # the stabilizing solution is symmetric positive semidefinite and gives the gain G = R⁻¹(BᵀP + Nᵀ)
        P = design.riccati
        np.testing.assert_allclose(P, P.T, rtol=1e-9, atol=1e-9 * np.abs(P).max())
        gain = np.linalg.solve(design.R, design.model.B.T @ P + design.N.T)
        np.testing.assert_allclose(gain, design.gain, rtol=1e-8, atol=1e-8 * np.abs(design.gain).max())


@pytest.mark.parametrize("cargo", [0.0, 18000.0])
def test_half_car_feedthrough_cancels_passive_forces(cargo):
    truck = Vehicle().loaded(cargo)
    design = lqr_gain(half_car(truck), weight_set("half", "ride_quality"))
    a, b = truck.cg_to_front, truck.cg_to_rear
    f, r = truck.front, truck.rear
    passive = np.array(
        [
            [
                -f.suspension_stiffness,
                -a * f.suspension_damping,
                0,
                f.suspension_damping,
                0,
                -f.suspension_damping,
                0,
                0,
            ],
            [
                0,
                b * r.suspension_damping,
                0,
                0,
                -r.suspension_stiffness,
                -r.suspension_damping,
                0,
                r.suspension_damping,
            ],
        ]
    )
    np.testing.assert_allclose(np.linalg.solve(design.R, design.N.T), passive, rtol=1e-9, atol=1e-6)
    # …and the thesis's cost (erratum heave_cost_pitch_rate) does not
    thesis = lqr_gain(half_car(truck, "thesis"), weight_set("half", "ride_quality"))
    assert not np.allclose(np.linalg.solve(thesis.R, thesis.N.T)[:, 1], passive[:, 1], rtol=1e-3)


def test_lqr_cost_matches_simulated_initial_condition_response():
    design = lqr_gain(half_car(Vehicle().loaded(9000)), weight_set("half", "ride_quality"))
    c, d = cost_output(design.model, design.weights)
    x0 = np.array([0.01, 0, 0.002, 0, -0.01, 0.05, 0, 0])
    closed = ct.ss(design.model.A - design.model.B @ design.gain, np.zeros((8, 1)), c - d @ design.gain, 0)
    t = np.linspace(0, 10, 200001)
    z = ct.initial_response(closed, t, x0).outputs
    cost = np.trapezoid(np.sum(np.atleast_2d(z) ** 2, axis=0), t)
    assert cost == pytest.approx(design.cost(x0), rel=1e-3)


def test_printed_quarter_car_a_is_not_stabilizable():
    """Eq 5-11 as printed (rows 1 and 3 wrong) has an uncontrollable mode at 0: the CARE has no solution."""
    model = quarter_car(Vehicle().loaded(0), "front")
    printed = model.A.copy()
    printed[0] = [0, 1, 0, 0]
    printed[2] = [0, 0, 0, 0]
    system = ct.ss(
        printed,
        model.system.B,
        model.system.C,
        model.system.D,
        states=list(model.state_names),
        inputs=list(model.system.input_labels),
        outputs=list(model.system.output_labels),
    )
    broken = LinearModel("quarter", "physical", model.truck, system, 1, "front")
    with pytest.raises(ValueError, match="not stabilizable"):
        lqr_gain(broken, weight_set("quarter", "ride_quality"))


def test_cost_blind_to_a_mode_is_refused():
    blind = WeightSet("blind", "quarter", (1.0,), (0.0, 0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="blind"):
        design_gains("quarter", blind, 0.0)


def test_unknown_names():
    with pytest.raises(ValueError, match="half car only"):
        design_gains("quarter", "ride_quality_pitch", 0.0)
    with pytest.raises(ValueError, match="comfort"):
        design_gains("half", "comfort", 0.0)
    with pytest.raises(ValueError, match="approach"):
        design_gains("full", "ride_quality", 0.0)
    with pytest.raises(ValueError, match="cargo"):
        design_gains("half", "ride_quality", -10.0)


def test_other_vehicle_changes_gains_as_it_should():
    """Stiffer front springs: the front quarter-car G1 moves by −Δk (the passive cancellation) and the
    rear controller, which never sees the front axle, does not change."""
    base = design_gains("quarter", "ride_quality", 0.0)
    vehicle = Vehicle(front=dataclasses.replace(Vehicle().front, suspension_stiffness=600000.0))
    stiffer = design_gains("quarter", "ride_quality", 0.0, vehicle=vehicle)
    np.testing.assert_array_equal(stiffer.rear, base.rear)
    assert stiffer.front[0] - base.front[0] == pytest.approx(-110000.0, rel=0.01)
    # a heavier empty body moves the half-car gains, and the identical vehicle reproduces them exactly
    heavy = Vehicle(body=dataclasses.replace(Vehicle().body, sprung_mass=9000.0))
    assert not np.allclose(
        design_gains("half", "ride_quality", 0.0, vehicle=heavy).front,
        design_gains("half", "ride_quality", 0.0).front,
        rtol=1e-3,
    )
    np.testing.assert_array_equal(
        design_gains("half", "ride_quality", 0.0, vehicle=Vehicle()).front,
        design_gains("half", "ride_quality", 0.0).front,
    )
