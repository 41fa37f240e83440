"""The design plant of the truck as it drives (linear.py, plant "driving"), checked against the complex model's own
linearisation (linearise.py); integral action (LQI), cargo scheduling and load sensing (lqr.py)."""

import dataclasses
import functools

import mujoco
import numpy as np
import pytest

from mjsusp.core.errors import InputError
from mjsusp.design.linear import (
    PLANTS,
    cruise_loads,
    driving_half_car_matrices,
    half_car,
    quarter_car,
)
from mjsusp.design.lqr import (
    SCHEDULE_CARGOS,
    default_integral_weights,
    design_gains,
    estimate_cargo,
    gain_schedule,
)
from mjsusp.design.pitch_stability import augmented_plant
from mjsusp.design.weights import weight_names, weight_set
from mjsusp.laws.designs import design_from_dict
from mjsusp.model.mjcf import TruckModel
from mjsusp.model.road import flat_road
from mjsusp.model.vehicle import GRAVITY, Vehicle
from mjsusp.sim.linearise import (
    STATES,
    half_car_modes,
    linearise,
    matched_modes,
)

VEHICLE = Vehicle()
CARGO_GRID = tuple(float(c) for c in np.arange(0.0, 18000.1, 1500.0))
SHIPPED = [("half", w) for w in weight_names("half")] + [
    ("quarter", w) for w in weight_names("quarter") if w != "ride_quality_pitch"
]
TOLERANCE = 0.02  # the modes' frequencies and damping ratios, relative


def without_height(vehicle=VEHICLE):
    return dataclasses.replace(vehicle, body=dataclasses.replace(vehicle.body, cg_above_hubs=0.0))


def without_longitudinal_loads(vehicle=VEHICLE):
    """The truck with no rolling resistance and next to no drag (the drag coefficient must stay positive)."""
    tire = dataclasses.replace(vehicle.tire, rolling_c2=0.0, rolling_c3=0.0, rolling_c4=0.0)
    return dataclasses.replace(vehicle, tire=tire, aero=dataclasses.replace(vehicle.aero, drag_coefficient=1e-9))


@functools.cache
def complex_linearisation(cargo: float, level: bool = False, vehicle: Vehicle = VEHICLE):
    return linearise(vehicle.loaded(cargo), level=level)


@functools.cache
def lqi(approach: str, weights: str, cargo: float = 18000.0):
    return design_gains(approach, weights, cargo, plant="driving", integral=True)


def assert_modes_agree(plant_modes, complex_modes, label):
    for name, mode in plant_modes.items():
        other = complex_modes[name]
        for quantity in ("frequency", "damping"):
            ours, theirs = getattr(mode, quantity), getattr(other, quantity)
            assert ours == pytest.approx(theirs, rel=TOLERANCE), (
                f"{label} {name} {quantity}: {ours:.4f} vs {theirs:.4f}"
            )


# --------------------------------------------------------------------------------------------- the plant itself


def test_the_standard_plant_is_the_default_and_unchanged():
    truck = VEHICLE.loaded(9000.0)
    assert PLANTS == ("standard", "driving")
    default, named = half_car(truck), half_car(truck, plant="standard")
    assert np.array_equal(default.A, named.A) and np.array_equal(default.B, named.B)
    assert default.plant == "standard" and default.system.name == "half_car"
    assert quarter_car(truck, "rear").system.name == "quarter_car_rear"
    # mjsusp gains --json: the same six keys for a design on the standard plant
    assert set(design_gains("half", "ride_quality", 0.0).as_dict()) == {
        "approach",
        "weights",
        "cargo",
        "variant",
        "front",
        "rear",
    }


@pytest.mark.parametrize("cargo", [0.0, 18000.0])
def test_without_cg_height_and_speed_the_driving_plant_is_the_thesis_plant(cargo):
    """cg_above_hubs = 0 at standstill: no overturning, no drag, no rolling moment: exactly eqs 6-23 and 5-11."""
    truck = without_height().loaded(cargo)
    driving, standard = half_car(truck, plant="driving", speed=0.0), half_car(truck)
    assert np.array_equal(driving.A, standard.A) and np.array_equal(driving.system.B, standard.system.B)
    for axle in ("front", "rear"):
        assert np.array_equal(quarter_car(truck, axle, plant="driving", speed=0.0).A, quarter_car(truck, axle).A)


def test_without_cg_height_only_the_load_transfer_terms_remain():
    """At cruise the tractions and the drag still act at h = 0: K_θ = b·F_r − a·F_f, ~2 kN m/rad, and the
    modes move by less than 0.1 % (against h·Ms·g = 43 kN m/rad at h = 0.6 m)."""
    truck = without_height().loaded(0.0)
    loads = cruise_loads(truck)
    assert loads.pitch_stiffness == pytest.approx(
        truck.cg_to_rear * loads.traction_rear - truck.cg_to_front * loads.traction_front
    )
    assert 1500.0 < loads.pitch_stiffness < 2500.0
    assert loads.traction_rear - loads.traction_front == pytest.approx(loads.drag + 2 * -loads.traction_front)
    driving, standard = (
        half_car_modes(half_car(truck, plant="driving").A, truck),
        half_car_modes(half_car(truck).A, truck),
    )
    for name in driving:
        assert driving[name].frequency == pytest.approx(standard[name].frequency, rel=1e-3)


@pytest.mark.parametrize("cargo", [0.0, 18000.0])
def test_the_cg_height_adds_its_overturning_stiffness(cargo):
    truck = VEHICLE.loaded(cargo)
    loads = cruise_loads(truck)
    h = VEHICLE.body.cg_above_hubs
    assert loads.pitch_stiffness - cruise_loads(without_height().loaded(cargo)).pitch_stiffness == pytest.approx(
        h * truck.sprung_mass * GRAVITY
    )
    a_driving, b_matrix, _ = driving_half_car_matrices(truck)
    a_standard = half_car(truck).A
    lean = np.array([1, 0, 1, 0, -1, 0, -1, 0]) / truck.wheelbase
    # the tractions along the tilted suspensions act as active forces F_i·θ_r ...
    along = np.outer(b_matrix[:, 0], loads.traction_front * lean) + np.outer(b_matrix[:, 1], loads.traction_rear * lean)
    # ... and the pitch gains K_θ·θ_r and the tractions' arms F_f·x1 + F_r·x5 (the heave the drag's −D·θ_r)
    expected = loads.pitch_stiffness * lean
    expected[0] += loads.traction_front
    expected[4] += loads.traction_rear
    difference = a_driving - a_standard - along
    np.testing.assert_allclose(difference[1] * truck.pitch_inertia, expected, rtol=1e-9, atol=1e-6)
    np.testing.assert_allclose(difference[5] * truck.sprung_mass, -loads.drag * lean, rtol=1e-9, atol=1e-9)
    assert np.abs(np.delete(difference, [1, 5], axis=0)).max() < 1e-9 * np.abs(a_standard).max()
    # A's pitch row, whose coordinates are the hub heights, nets h·Ms·g·θ_r
    net = (a_driving - a_standard)[1] * truck.pitch_inertia
    np.testing.assert_allclose(net[[2, 6]], h * truck.sprung_mass * GRAVITY * lean[[2, 6]], rtol=1e-9)


def test_plant_option_errors():
    truck = VEHICLE.loaded(0.0)
    with pytest.raises(InputError, match="unknown plant"):
        half_car(truck, plant="flying")
    with pytest.raises(InputError, match="physical variant"):
        half_car(truck, "thesis", plant="driving")
    with pytest.raises(InputError, match="speed"):
        quarter_car(truck, "front", plant="driving", speed=-1.0)


# ----------------------------------------------------------------------------- the complex model's linearisation


def test_linearisation_differences_the_python_forces():
    """The tires exist only as the package's forces (the compiled kernel, mjsusp.sim.kernel): their wheel-hop modes
    are in the linearisation, and the step's state leaves out x and the spin angles."""
    lin = complex_linearisation(0.0)
    assert lin.A.shape == (len(STATES), len(STATES)) == (18, 18) and lin.B.shape == (18, 2)
    hops = [e for e in lin.eigenvalues() if 13.0 < abs(e) / (2 * np.pi) < 18.0 and e.imag > 0]
    assert len(hops) == 2
    assert lin.traction[0] < 0 < lin.traction[1]  # the free front wheel rolls against resistance, the rear drives
    assert lin.operating_point[STATES.index("xdot")] == pytest.approx(20.0, abs=0.1)  # the cruise's steady error


def test_closing_a_gain_on_the_linearisation_is_the_law_in_the_loop():
    """A − B·G·C (about passive cruise) against linearising with the design's own law in the loop: B and C are
    the law's (heavily road holding moves the operating point least: 1 mrad)."""
    truck = VEHICLE.loaded(0.0)
    gain = design_gains("half", "heavily_road_holding", 18000.0).on_half_car_state(truck)
    closed = complex_linearisation(0.0).eigenvalues(gain)
    in_loop = linearise(truck, "heavily_road_holding_half").eigenvalues()
    slow = sorted(closed[(closed.imag > 0) & (np.abs(closed) < 50)], key=abs)
    for value in slow:
        assert np.min(np.abs(in_loop - value)) < 2e-3 * abs(value)


def test_levelled_cruise_holds_both_deflections_at_zero():
    lin = complex_linearisation(18000.0, level=True)
    s0 = lin.operating_point
    assert s0[STATES.index("susp_defl_f")] == 0.0 and s0[STATES.index("susp_defl_r")] == 0.0
    # the tractions pitch the truck nose-up: the levelling forces push the front down and the rear up
    assert lin.operating_force[0] < 0 < lin.operating_force[1]


@pytest.mark.parametrize("cargo", [0.0, 18000.0])
def test_static_stiffness_is_the_plants_without_longitudinal_loads(cargo):
    """With no drag or rolling resistance the complex model's static response to the actuators (speed, slip and
    spin settled) is the driving plant's to 4 digits: the overturning term is exact."""
    vehicle = without_longitudinal_loads()
    lin = linearise(vehicle.loaded(cargo))
    static = lin.C @ np.linalg.solve(np.eye(lin.A.shape[0]) - lin.A, lin.B)
    model = half_car(vehicle.loaded(cargo), plant="driving")
    expected = -np.linalg.solve(model.A, model.B)
    rows = [0, 2, 4, 6]  # the deflections
    np.testing.assert_allclose(static[rows], expected[rows], rtol=1e-4, atol=1e-4 * np.abs(expected[rows]).max())


@pytest.mark.parametrize("cargo", [0.0, 9000.0, 18000.0])
def test_passive_modes_match_the_complex_model(cargo):
    truck = VEHICLE.loaded(cargo)
    plant = half_car_modes(half_car(truck, plant="driving").A, truck)
    assert set(plant) == {"heave", "pitch", "front_hop", "rear_hop"}
    assert_modes_agree(plant, matched_modes(plant, complex_linearisation(cargo).eigenvalues()), f"passive {cargo:g} kg")


@pytest.mark.parametrize("cargo", [0.0, 9000.0, 18000.0])
@pytest.mark.parametrize("weights", ["ride_quality", "road_holding", "heavily_road_holding", "ride_quality_pitch"])
def test_closed_loop_modes_match_the_complex_model(cargo, weights):
    """LQI gains (designed at 18 t on the driving plant), integrators appended to both, levelled cruise."""
    truck = VEHICLE.loaded(cargo)
    gains = lqi("half", weights)
    gain, integral = gains.on_half_car_state(truck), gains.integral_gain()
    model = half_car(truck, plant="driving")
    plant = half_car_modes(augmented_plant(model.A, model.B, gain, integral), truck)
    assert plant, "no oscillatory mode to compare"
    complex_modes = matched_modes(plant, complex_linearisation(cargo, level=True).eigenvalues(gain, integral))
    assert_modes_agree(plant, complex_modes, f"{weights} {cargo:g} kg")


def test_the_standard_plant_misses_the_divergence_the_driving_plant_predicts():
    """The thesis's ride-quality gains at 18 t: the complex model diverges; the driving plant says so to 2 %."""
    truck = VEHICLE.loaded(18000.0)
    gain = design_gains("half", "ride_quality", 18000.0).on_half_car_state(truck)
    diverging = complex_linearisation(18000.0, level=True).eigenvalues(gain).real.max()
    assert diverging > 0.2
    driving = half_car(truck, plant="driving")
    assert np.linalg.eigvals(driving.A - driving.B @ gain).real.max() == pytest.approx(diverging, rel=TOLERANCE)
    standard = half_car(truck)
    assert np.linalg.eigvals(standard.A - standard.B @ gain).real.max() < 0


# ---------------------------------------------------------------------------------------------------- LQI


def test_default_integral_weights_take_the_deflection_weights():
    assert default_integral_weights(weight_set("half", "ride_quality")) == (0.4, 0.4)
    assert default_integral_weights(weight_set("quarter", "heavily_road_holding")) == (160.0, 160.0)


def test_lqi_levels_a_steady_load_on_its_plant():
    """With integral action a constant pitch moment leaves no static deflection; without it, it does."""
    truck = VEHICLE.loaded(9000.0)
    model = half_car(truck, plant="driving")
    moment = np.zeros(8)
    moment[1] = 1.0 / truck.pitch_inertia
    gains = lqi("half", "road_holding")
    closed = augmented_plant(model.A, model.B, gains.on_half_car_state(truck), gains.integral_gain())
    static = -np.linalg.solve(closed, np.concatenate([moment, [0.0, 0.0]]))
    assert abs(static[0]) < 1e-12 and abs(static[4]) < 1e-12
    plain = design_gains("half", "road_holding", 18000.0, plant="driving")
    assert plain.integral is None
    static = -np.linalg.solve(model.A - model.B @ plain.on_half_car_state(truck), moment)
    assert abs(static[0]) > 1e-7


def test_lqi_gains_and_record():
    half = lqi("half", "ride_quality")
    assert half.front.shape == half.rear.shape == (8,) and half.integral.shape == (2, 2)
    assert half.designs[0].gain.shape == (2, 10) and half.designs[0].care_residual() < 1e-8
    record = half.as_dict()
    assert record["plant"] == "driving" and record["speed"] == 20.0 and np.shape(record["integral"]) == (2, 2)
    quarter = lqi("quarter", "road_holding")
    assert quarter.front.shape == (4,) and quarter.integral[0, 1] == quarter.integral[1, 0] == 0.0
    assert np.all(np.diag(quarter.integral) > 0)  # the body sags, ξ falls, u = −G_i·ξ lifts it
    with pytest.raises(InputError, match="> 0"):
        design_gains("half", "ride_quality", 0.0, integral=(0.0, 1.0))


@pytest.mark.parametrize("approach, weights", SHIPPED)
def test_lqi_is_stable_on_the_complex_model_at_every_cargo(approach, weights):
    """The gains designed at 18 t, and the scheduled ones, closed on the complex model's linearisation (levelled
    cruise, integrators appended) at every cargo 0…18 t in steps of 1.5 t."""
    fixed = lqi(approach, weights)
    schedule = gain_schedule(approach, weights, plant="driving", integral=True)
    for cargo in CARGO_GRID:
        lin = complex_linearisation(cargo, level=True)
        slowest = lin.eigenvalues(fixed.on_half_car_state(lin.truck), fixed.integral_gain()).real.max()
        assert slowest < -0.05, f"{weights} {approach} at {cargo:g} kg: {slowest:.3f} 1/s"
        gain, integral = schedule.at(lin.truck)
        slowest = lin.eigenvalues(gain, integral).real.max()
        assert slowest < -0.05, f"scheduled {weights} {approach} at {cargo:g} kg: {slowest:.3f} 1/s"


def test_the_thesis_gains_are_not_stable_on_the_complex_model():
    """Why the driving plant: ride-quality gains on the standard plant diverge with the CG above the hubs."""
    gains = design_gains("half", "ride_quality", 18000.0)
    lin = complex_linearisation(18000.0, level=True)
    assert lin.eigenvalues(gains.on_half_car_state(lin.truck)).real.max() > 0


# ------------------------------------------------------------------------------------------- design files


def test_design_file_keys_for_the_driving_plant_and_integral_action():
    design = design_from_dict(
        {"approach": "half", "weights": "ride_quality", "plant": "driving", "integral": True}, "x"
    )
    assert design.plant == "driving" and design.integral == (0.4, 0.4)
    np.testing.assert_allclose(design.integral_gain(), lqi("half", "ride_quality").integral)
    own = {"accelerations": [1.0], "states": [0.4, 0.16, 0.4, 0.16], "integral_f": 2.0, "integral_r": 3.0}
    design = design_from_dict({"approach": "quarter", "weights": own, "plant": "driving"}, "y")
    assert design.integral == (2.0, 3.0)
    assert design.feedback_gain(VEHICLE.loaded(0.0)).shape == (2, 8)
    plain = design_from_dict({"approach": "half", "weights": "ride_quality"}, "z")
    assert plain.plant == "standard" and plain.integral is None and not plain.integral_gain().any()


@pytest.mark.parametrize(
    "data, message",
    [
        ({"plant": "flying"}, "plant must be one of"),
        ({"plant": "driving", "variant": "thesis"}, "variant physical"),
        ({"integral": [1.0]}, "integral must be"),
        ({"integral": [1.0, 0.0]}, "integral"),
        ({"integral": "yes"}, "integral must be"),
    ],
)
def test_design_file_errors(data, message):
    with pytest.raises(InputError, match=message):
        design_from_dict({"approach": "half", "weights": "ride_quality", **data}, "bad")


def test_design_file_integral_pairs():
    half_table = {"accelerations": [1.0, 1.0], "states": [0.4] * 8, "integral_f": 1.0}
    with pytest.raises(InputError, match="integral_r"):
        design_from_dict({"approach": "half", "weights": half_table}, "bad")
    with pytest.raises(InputError, match="active design"):
        design_from_dict({"approach": "passive", "integral": True}, "bad")


# ----------------------------------------------------------------------------- scheduling and load sensing


def test_schedule_is_the_design_at_its_grid_and_linear_between():
    schedule = gain_schedule("half", "road_holding", plant="driving", integral=True)
    assert schedule.cargos == SCHEDULE_CARGOS
    at_grid, integral = schedule.at(VEHICLE.loaded(9000.0))
    direct = design_gains("half", "road_holding", 9000.0, plant="driving", integral=True)
    np.testing.assert_array_equal(at_grid, direct.on_half_car_state(VEHICLE.loaded(9000.0)))
    np.testing.assert_array_equal(integral, direct.integral)
    between, _ = schedule.at(VEHICLE.loaded(6750.0))
    low, _ = schedule.at(VEHICLE.loaded(4500.0))
    np.testing.assert_allclose(between, 0.5 * (low + at_grid))
    with pytest.raises(InputError, match="increase"):
        gain_schedule("half", "road_holding", cargos=(0.0, 0.0))


def test_quarter_schedule_reads_the_mounts_of_the_truck_it_drives():
    schedule = gain_schedule("quarter", "ride_quality", plant="driving", integral=True)
    truck = VEHICLE.loaded(3000.0)
    gain, integral = schedule.at(truck)
    front, rear, _ = schedule.rows(3000.0)
    assert gain[0, 1] == pytest.approx(truck.cg_to_front * front[1])
    assert gain[1, 1] == pytest.approx(-truck.cg_to_rear * rear[1])
    assert integral[0, 1] == 0.0


def static_deflections(cargo: float) -> np.ndarray:
    """The MuJoCo truck's suspension deflections at rest, from the empty truck's static rest (m, + extension).

    mjcf sets each joint's springref to Ms_axle·g/ks of the cargo it carries, so qpos = 0 is that cargo's rest;
    the spring's length from its free length is qpos − springref, the empty truck's rest −springref(0).
    """
    road = flat_road(20.0)

    def springref(tm):
        model = tm.model
        return np.array([model.qpos_spring[tm.suspension_front.qpos], model.qpos_spring[tm.suspension_rear.qpos]])

    empty = springref(TruckModel.build(VEHICLE.loaded(0.0), road))
    tm = TruckModel.build(VEHICLE.loaded(cargo), road)
    model, data = tm.model, mujoco.MjData(tm.model)
    tm.set_initial_state(data, 0.0, 0.0, 0.0)
    for _ in range(300):  # at rest on a level road: it stays
        tm.set_tire_inputs(data, 0.0, 0.0)
        mujoco.mj_step(model, data)
    q = np.array([data.qpos[tm.suspension_front.qpos], data.qpos[tm.suspension_rear.qpos]])
    return q - springref(tm) + empty


@pytest.mark.parametrize("cargo", CARGO_GRID)
def test_estimate_cargo_from_the_static_deflections(cargo):
    deflections = static_deflections(cargo)
    assert np.all(deflections <= 1e-12)  # loaded, both springs compress
    assert estimate_cargo(deflections) == pytest.approx(cargo, rel=0.02, abs=0.02 * 18000.0 / 100)


def test_estimate_cargo_holds_the_range_and_refuses_nonsense():
    assert estimate_cargo((0.01, 0.01)) == 0.0  # lighter than empty: held at 0
    assert estimate_cargo((-1.0, -1.0)) == VEHICLE.cargo.max_mass
    with pytest.raises(InputError):
        estimate_cargo((float("nan"), 0.0))
    with pytest.raises(InputError):
        estimate_cargo((0.0,))
