import csv
import dataclasses

import pytest
from conftest import DATA

from mjsusp.model.vehicle import (
    EQ_2_1_COUPLING_BAND,
    GRAVITY,
    THESIS_COUPLING_BAND,
    Vehicle,
    load_vehicle,
    vehicle_from_dict,
    vehicle_to_toml,
)


def appendix_a_rows():
    with open(DATA / "appendix_a.csv") as handle:
        lines = [line for line in handle if not line.startswith("#")]
    return list(csv.DictReader(lines))


def test_appendix_a_table_reproduces_every_row():
    rows = appendix_a_rows()
    assert len(rows) == 37
    vehicle = Vehicle()
    for row in rows:
        truck = vehicle.loaded(float(row["cargo"]), coupling_band=THESIS_COUPLING_BAND)
        for value, printed in [
            (truck.cg_to_rear, row["x_g"]),
            (truck.pitch_inertia, row["inertia"]),
            (truck.radius_of_gyration, row["k"]),
            (truck.cg_to_front * truck.cg_to_rear, row["ab"]),
            (truck.dynamic_index, row["di"]),
        ]:
            assert value == pytest.approx(float(printed), rel=1e-6), row
        assert truck.status == row["status"], row


def test_appendix_a_mass_split():
    # Appendix A's first table: Ms, -Ms g, Msr, Msf at 0, 4500, ... 18 000 kg
    printed = [(7257.40, 4494.5292, 2762.8708), (11757.40, 8608.4702, 3148.9298), (25257.40, 20950.2933, 4307.1067)]
    for (ms, msr, msf), cargo in zip(printed, [0, 4500, 18000]):
        truck = Vehicle().loaded(cargo)
        assert truck.sprung_mass == pytest.approx(ms, rel=1e-9)
        assert truck.sprung_mass_rear == pytest.approx(msr, rel=1e-6)
        assert truck.sprung_mass_front == pytest.approx(msf, rel=1e-6)
        assert -truck.sprung_mass * GRAVITY == pytest.approx(-ms * 9.81)


def test_cargo_block_inertia_term_is_needed():
    # Without the Mc(d^2 + h^2)/12 term J(18 000) would be 26 269 kg m^2, not Appendix A's 55 699.
    no_block = dataclasses.replace(Vehicle().cargo, bed_length=1e-12, bed_height=1e-12)
    assert Vehicle(cargo=no_block).loaded(18000).pitch_inertia == pytest.approx(26269, abs=1)
    assert Vehicle().loaded(18000).pitch_inertia == pytest.approx(55698.84233, rel=1e-9)


def test_coupling_band_default_is_eq_2_1_and_configurable():
    truck = Vehicle().loaded(0)
    assert truck.coupling_band == EQ_2_1_COUPLING_BAND == 0.2
    assert truck.status == "Decoupled"  # DI = 0.84 lies inside ±20 %
    assert Vehicle().loaded(0, coupling_band=0.1).status == "Coupled"
    with pytest.raises(ValueError, match="coupling band"):
        Vehicle().loaded(0, coupling_band=0)


@pytest.mark.parametrize("cargo", [-1.0, 18000.5, float("nan")])
def test_bad_cargo_is_refused(cargo):
    with pytest.raises(ValueError, match="cargo"):
        Vehicle().loaded(cargo)


def test_vehicle_file_round_trip_and_partial_keys(tmp_path):
    path = tmp_path / "truck.toml"
    path.write_text(vehicle_to_toml(Vehicle()))
    assert load_vehicle(path) == Vehicle()
    path.write_text("[front]\nsuspension_stiffness = 600000\n[cargo]\nmax_mass = 9000\n")
    vehicle = load_vehicle(path)
    assert vehicle.front.suspension_stiffness == 600000.0
    assert vehicle.rear == Vehicle().rear and vehicle.cargo.max_mass == 9000.0
    with pytest.raises(ValueError, match="9000"):
        vehicle.loaded(10000)
    path.write_text("[tire]\nrolling_c1 = 0\n[driveline]\ngear_ratios = [2.0, 1.0]\n")
    vehicle = load_vehicle(path)
    assert vehicle.driveline.gear_ratios == (2.0, 1.0) and vehicle.tire.rolling_c1 == 0.0
    assert vehicle.engine == Vehicle().engine


@pytest.mark.parametrize(
    "text, named",
    [
        ("[body]\nsprung_mass = -5\n", "body.sprung_mass"),
        ("[front]\ntire_stiffness = 0\n", "front.tire_stiffness"),
        ("[rear]\nwheel_radius = 'big'\n", "rear.wheel_radius"),
        ("[rear]\nspring = 1.0\n", "rear.spring"),
        ("[gearbox]\nratio = 1.0\n", "[gearbox]"),
        ("[engine]\npower = 1.0\n", "engine.power"),
        ("[tire]\nfriction_coefficient = 0\n", "tire.friction_coefficient"),
        ("[tire]\nrolling_c2 = -0.1\n", "tire.rolling_c2"),
        ("[engine]\nspeeds = [1000, 900]\ntorques = [1, 2]\n", "engine.speeds"),
        ("[engine]\ntorques = [100, 200]\n", "engine.speeds and engine.torques"),
        ("[driveline]\ngear_ratios = 3.0\n", "driveline.gear_ratios"),
        ("[driveline]\ngear_ratios = [1.0, 2.0]\n", "driveline.gear_ratios"),
        ("[driveline]\nupshift_speed = 900\n", "downshift_speed"),
        ("[aero]\nair_density = inf\n", "aero.air_density"),
        ("[bushings]\ntravel_front = 0\n", "bushings.travel_front"),
        ("[body\n", "not valid TOML"),
        ("[cargo]\ncg_from_rear_axle = 5.0\n", "cg_from_rear_axle"),
    ],
)
def test_invalid_vehicle_file_names_the_key(tmp_path, text, named):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ValueError) as error:
        load_vehicle(path)
    assert named in str(error.value) and "\n" not in str(error.value)


def test_missing_vehicle_file(tmp_path):
    with pytest.raises(ValueError, match="not found"):
        load_vehicle(tmp_path / "none.toml")


def test_static_axle_loads_carry_the_whole_truck():
    truck = Vehicle().loaded(9000)
    front, rear = truck.static_axle_loads
    total = truck.sprung_mass + truck.front.unsprung_mass + truck.rear.unsprung_mass
    assert front + rear == pytest.approx(total * GRAVITY, rel=1e-12)
    # moment balance about the CG of the sprung loads
    assert truck.sprung_mass_front * truck.cg_to_front == pytest.approx(truck.sprung_mass_rear * truck.cg_to_rear)


def test_vehicle_from_dict_rejects_boolean():
    with pytest.raises(ValueError, match="body.sprung_mass"):
        vehicle_from_dict({"body": {"sprung_mass": True}})
