import control as ct
import numpy as np
import pytest
import sympy as sp

from mjsusp.design.linear import (
    HALF_CAR_STATES,
    half_car,
    quarter_car,
    quarter_car_states,
    quarter_pair_on_half_car_state,
)
from mjsusp.model.vehicle import Vehicle


def half_car_by_lagrange(truck):
    """A, B, L of the half car from Lagrange's equations, derived independently with sympy."""
    t = sp.symbols("t")
    zcg, th, zuf, zur = (sp.Function(n)(t) for n in ("zcg", "th", "zuf", "zur"))
    zrf, zrr = (sp.Function(n)(t) for n in ("zrf", "zrr"))
    faf, far = sp.symbols("faf far")
    f, r = truck.front, truck.rear
    a, b, ms, j = (
        sp.nsimplify(v) for v in (truck.cg_to_front, truck.cg_to_rear, truck.sprung_mass, truck.pitch_inertia)
    )
    muf, mur = sp.nsimplify(f.unsprung_mass), sp.nsimplify(r.unsprung_mass)
    ksf, bsf, ktf, btf = (
        sp.nsimplify(v) for v in (f.suspension_stiffness, f.suspension_damping, f.tire_stiffness, f.tire_damping)
    )
    ksr, bsr, ktr, btr = (
        sp.nsimplify(v) for v in (r.suspension_stiffness, r.suspension_damping, r.tire_stiffness, r.tire_damping)
    )
    zsf, zsr = zcg + a * th, zcg - b * th
    d = lambda e: sp.diff(e, t)  # noqa: E731
    kinetic = (ms * d(zcg) ** 2 + j * d(th) ** 2 + muf * d(zuf) ** 2 + mur * d(zur) ** 2) / 2
    potential = (ksf * (zsf - zuf) ** 2 + ksr * (zsr - zur) ** 2 + ktf * (zuf - zrf) ** 2 + ktr * (zur - zrr) ** 2) / 2
    rayleigh = (
        bsf * d(zsf - zuf) ** 2 + bsr * d(zsr - zur) ** 2 + btf * d(zuf - zrf) ** 2 + btr * d(zur - zrr) ** 2
    ) / 2
    work = faf * (zsf - zuf) + far * (zsr - zur)  # actuators push the body up and the wheel down
    coords = [zcg, th, zuf, zur]
    equations = [
        d(sp.diff(kinetic, d(q)))
        - sp.diff(kinetic, q)
        + sp.diff(potential, q)
        + sp.diff(rayleigh, d(q))
        - sp.diff(work, q)
        for q in coords
    ]
    accelerations = sp.solve(equations, [d(d(q)) for q in coords], dict=True)[0]
    x = sp.symbols("x1:9")
    vrf, vrr = sp.symbols("vrf vrr")
    velocity = {d(zcg): x[5], d(th): x[1], d(zuf): x[3], d(zur): x[7], d(zrf): vrf, d(zrr): vrr}
    rates = [
        x[5] + a * x[1] - x[3],
        accelerations[d(d(th))],
        x[3] - vrf,
        accelerations[d(d(zuf))],
        x[5] - b * x[1] - x[7],
        accelerations[d(d(zcg))],
        x[7] - vrr,
        accelerations[d(d(zur))],
    ]
    pos = sp.symbols("p_zcg p_th")
    position = {zcg: pos[0], th: pos[1]}
    position[zuf] = pos[0] + a * pos[1] - x[0]
    position[zur] = pos[0] - b * pos[1] - x[4]
    position[zrf] = position[zuf] - x[2]
    position[zrr] = position[zur] - x[6]
    rates = [sp.expand(sp.sympify(e).subs(velocity).subs(position)) for e in rates]
    for e in rates:  # the dynamics depend on deflections only, not on where the truck is
        assert sp.simplify(sp.diff(e, pos[0])) == 0 and sp.simplify(sp.diff(e, pos[1])) == 0
    jac = lambda vars_: np.array(sp.Matrix(rates).jacobian(vars_).evalf(), dtype=float)  # noqa: E731
    return jac(x), jac([faf, far]), jac([vrf, vrr])


@pytest.mark.parametrize("cargo", [0.0, 9000.0, 18000.0])
def test_half_car_matches_independent_lagrange_derivation(cargo):
    truck = Vehicle().loaded(cargo)
    model = half_car(truck)
    a_ref, b_ref, l_ref = half_car_by_lagrange(truck)
    for mine, ref in [(model.A, a_ref), (model.B, b_ref), (model.L, l_ref)]:
        scale = np.abs(ref).max(axis=1, keepdims=True)
        scale[scale == 0] = 1.0
        np.testing.assert_allclose(mine / scale, ref / scale, rtol=0, atol=1e-12)


def test_half_car_thesis_variant_differs_only_by_its_errata():
    truck = Vehicle().loaded(4500)
    physical, thesis = half_car(truck), half_car(truck, "thesis")
    a, b = round(truck.cg_to_front, 3), round(truck.cg_to_rear, 3)
    assert thesis.truck.cg_to_front == a and thesis.truck.cg_to_rear == b
    from mjsusp.design.linear import half_car_matrices

    rounded, _, _ = half_car_matrices(thesis.truck)
    difference = thesis.A - rounded
    assert np.count_nonzero(difference) == 1
    assert thesis.A[3, 5] == pytest.approx(a * truck.front.suspension_damping / truck.front.unsprung_mass)
    assert physical.A[3, 5] == pytest.approx(truck.front.suspension_damping / truck.front.unsprung_mass)


def test_half_car_names_and_passive_stability():
    model = half_car(Vehicle().loaded(0))
    assert model.state_names == HALF_CAR_STATES
    assert list(model.system.input_labels) == ["act_force_f", "act_force_r", "zdot_rf", "zdot_rr"]
    assert "zddot_cg" in model.system.output_labels and "thetaddot" in model.system.output_labels
    assert np.all(np.linalg.eigvals(model.A).real < 0)
    # passive modes of the empty truck: two body modes near 1-3 Hz, two wheel-hop modes near 10-20 Hz
    frequencies = sorted({round(abs(p.imag) / 2 / np.pi, 6) for p in np.linalg.eigvals(model.A) if p.imag > 0})
    assert len(frequencies) == 4
    assert 1 < frequencies[0] < frequencies[1] < 3.5 and 10 < frequencies[2] < frequencies[3] < 20


def test_half_car_mount_accelerations_are_consistent():
    model = half_car(Vehicle().loaded(9000))
    a, b = model.truck.cg_to_front, model.truck.cg_to_rear
    x = np.random.default_rng(1).normal(size=8)
    u = np.array([1000.0, -2000.0, 0.1, -0.2])
    y = model.system.C @ x + model.system.D @ u
    out = dict(zip(model.system.output_labels, y))
    assert out["zddot_sf"] == pytest.approx(out["zddot_cg"] + a * out["thetaddot"])
    assert out["zddot_sr"] == pytest.approx(out["zddot_cg"] - b * out["thetaddot"])
    xdot = model.A @ x + model.system.B @ u
    assert out["zddot_cg"] == pytest.approx(xdot[5]) and out["thetaddot"] == pytest.approx(xdot[1])


@pytest.mark.parametrize("axle", ["front", "rear"])
def test_quarter_car_is_corrected_eq_5_11(axle):
    truck = Vehicle().loaded(0)
    model = quarter_car(truck, axle)
    assert model.state_names == quarter_car_states(axle)
    np.testing.assert_array_equal(model.A[0], [0, 1, 0, -1])
    np.testing.assert_array_equal(model.A[2], [0, 0, 0, 1])
    ms = truck.sprung_mass_front if axle == "front" else truck.sprung_mass_rear
    assert model.B[1, 0] == pytest.approx(1 / ms)
    assert np.all(np.linalg.eigvals(model.A).real < 0)
    np.testing.assert_allclose(np.linalg.matrix_rank(ct.ctrb(model.A, model.B)), 4)


def test_quarter_car_thesis_variant_rounds_lever_arms():
    truck = Vehicle().loaded(13500)
    thesis = quarter_car(truck, "rear", "thesis")
    assert thesis.truck.cg_to_front == round(truck.cg_to_front, 3)
    assert thesis.B[1, 0] != quarter_car(truck, "rear").B[1, 0]


def test_bad_variant_and_axle():
    truck = Vehicle().loaded(0)
    with pytest.raises(ValueError, match="variant"):
        half_car(truck, "printed")
    with pytest.raises(ValueError, match="axle"):
        quarter_car(truck, "middle")


def test_quarter_pair_on_half_car_state_reads_mount_velocities():
    truck = Vehicle().loaded(4500)
    front, rear = np.array([1.0, 2.0, 3.0, 4.0]), np.array([5.0, 6.0, 7.0, 8.0])
    gain = quarter_pair_on_half_car_state(front, rear, truck)
    x = np.random.default_rng(0).normal(size=8)
    a, b = truck.cg_to_front, truck.cg_to_rear
    assert gain[0] @ x == pytest.approx(front @ [x[0], x[5] + a * x[1], x[2], x[3]])
    assert gain[1] @ x == pytest.approx(rear @ [x[4], x[5] - b * x[1], x[6], x[7]])
    with pytest.raises(ValueError):
        quarter_pair_on_half_car_state(front[:3], rear, truck)
