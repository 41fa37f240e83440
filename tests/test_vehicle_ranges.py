"""Every vehicle key's physical range (mjsusp.model.vehicle.Bound): stated with its reason, exact at its ends, every
default and every value the suite uses inside it; list lengths bounded before any item is read."""

import dataclasses
import math
import re
import time

import numpy as np
import pytest

from mjsusp.core.errors import InputError, shown
from mjsusp.model.vehicle import (
    FRONT_AXLE,
    MAX_ENGINE_POINTS,
    MAX_GEARS,
    REAR_AXLE,
    Bound,
    DrivelineParameters,
    EngineParameters,
    Vehicle,
    check_vehicle,
    load_vehicle,
    vehicle_from_dict,
    vehicle_ranges,
    vehicle_to_toml,
)
from mjsusp.rollout import RunSpec

RANGES = dict(vehicle_ranges())
LISTS = {"engine.speeds", "engine.torques", "driveline.gear_ratios"}
#: Keys that must fit others: what the others are set to where the key is at (or beyond) an end of its range
COMPANIONS = {
    ("driveline.upshift_speed", "low"): {"driveline": {"downshift_speed": 150.0}},
    ("driveline.downshift_speed", "high"): {
        "driveline": {"upshift_speed": 6000.0},
        "engine": {"speeds": [600.0, 2500.0, 6000.0], "torques": [700.0, 1288.0, 0.0]},
    },
    ("cargo.cg_from_rear_axle", "high"): {"body": {"cg_to_front": 6.0, "cg_to_rear": 6.0}},
}


def file_of(key: str, value, companions: dict) -> dict:
    """The vehicle file's tables setting ``key`` (a number, or for a list key the default list with one item
    replaced by ``value``) over ``companions``."""
    section, name = key.split(".")
    data = {table: dict(keys) for table, keys in companions.items()}
    if key in LISTS:
        items = list(data.get(section, {}).get(name, getattr(getattr(Vehicle(), section), name)))
        if key == "engine.speeds":  # the first (lowest) or the last (highest) speed, keeping them increasing
            items[0 if value <= items[0] else -1] = value
        elif key == "engine.torques":
            items[0] = value
        else:  # one gear
            items = [value]
        value = items
    data.setdefault(section, {})[name] = value
    return data


def test_every_key_has_a_range_with_its_reason_and_every_default_lies_inside():
    keys = {
        f"{section}.{key}"
        for section in ("body", "front", "rear", "cargo", "tire", "engine", "driveline", "cruise", "aero", "bushings")
        + ("actuator",)
        for key in dataclasses.asdict(getattr(Vehicle(), section))
    }
    assert set(RANGES) == keys and len(keys) == 51
    for key, bound in RANGES.items():
        assert isinstance(bound, Bound) and bound.low < bound.high and len(bound.why) > 10, key
        assert (bound.longest is not None) == (key in LISTS), key
    check_vehicle(Vehicle())  # every default, FRONT_AXLE and REAR_AXLE included
    for axle in (FRONT_AXLE, REAR_AXLE):
        for name, value in dataclasses.asdict(axle).items():
            assert RANGES[f"front.{name}"].holds(value) and RANGES[f"rear.{name}"].holds(value), name
    assert RANGES["front.wheel_radius"].text == "[0.25, 1] m"
    assert RANGES["cargo.max_mass"].text == "(0, 100000] kg"
    assert RANGES["cargo.cg_from_rear_axle"].text == "(0, 12) m"


@pytest.mark.parametrize(
    "key, value",
    [  # the values the tests, scripts and studies give vehicles (dataclasses.replace and vehicle files)
        ("body.sprung_mass", 8000.0),
        ("body.sprung_mass", 9000.0),
        ("body.cg_above_hubs", 0.0),
        ("front.suspension_stiffness", 600000.0),
        ("rear.suspension_stiffness", 2000000.0),
        ("rear.suspension_damping", 30000.0),
        ("cargo.max_mass", 9000.0),
        ("tire.rolling_c1", 0.0),
        ("tire.rolling_c2", 0.0),
        ("tire.rolling_c3", 0.0),
        ("tire.rolling_c4", 0.0),
        ("driveline.gear_ratios", 2.0),
        ("actuator.motoring_efficiency", 0.5),
        ("actuator.motoring_efficiency", 1.0),
        ("actuator.regenerating_efficiency", 0.0),
        ("actuator.regenerating_efficiency", 1.0),
    ],
)
def test_the_values_the_suite_uses_lie_in_range(key, value):
    assert RANGES[key].holds(value)
    check_vehicle(vehicle_from_dict(file_of(key, value, {})))


def _ends():
    for key in RANGES:
        for end in ("low", "high"):
            yield pytest.param(key, end, id=f"{key}-{end}")


@pytest.mark.parametrize("key, end", list(_ends()))
def test_each_bound_is_exact(key, end):
    """At a closed end the key is taken (from a file and from Python); one float beyond it, or at an open end, it is
    refused naming the key, the value and the range."""
    bound = RANGES[key]
    limit = getattr(bound, end)
    outward = -math.inf if end == "low" else math.inf
    open_end = bound.above if end == "low" else bound.below
    companions = COMPANIONS.get((key, end), {})
    inside = math.nextafter(limit, -outward) if open_end else limit
    vehicle = vehicle_from_dict(file_of(key, inside, companions), source="truck.toml")
    check_vehicle(vehicle)
    section, name = key.split(".")
    value = getattr(getattr(vehicle, section), name)
    assert (inside in value) if key in LISTS else value == inside
    for beyond in ([limit] if open_end else []) + [math.nextafter(limit, outward)]:
        with pytest.raises(InputError) as error:
            vehicle_from_dict(file_of(key, beyond, companions), source="truck.toml")
        message = str(error.value)
        assert message.startswith(f"truck.toml: {key} = {shown(beyond)} is out of range {bound.text}: "), message
        assert bound.why in message and "\n" not in message


def test_a_vehicle_built_in_python_is_held_to_the_ranges_when_it_runs():
    tall = dataclasses.replace(Vehicle(), body=dataclasses.replace(Vehicle().body, cg_above_hubs=600.0))
    with pytest.raises(InputError, match=r"^vehicle: body\.cg_above_hubs = 600 is out of range \[0, 2\.5\] m: "):
        RunSpec(vehicle=tall, road="flat", duration=1.0).check()
    wide = dataclasses.replace(Vehicle(), engine=EngineParameters(speeds=(600.0, 20000.0), torques=(1000.0, 0.0)))
    with pytest.raises(InputError, match=r"^vehicle: engine\.speeds = 20000 is out of range \[100, 10000\] rpm"):
        check_vehicle(wide)


@pytest.mark.parametrize(
    "text, message",
    [  # the values that ran on silently before the ranges (measured on the complex model, 20 s at 20 m/s)
        ("[front]\nwheel_radius = 50\n", "front.wheel_radius = 50 is out of range [0.25, 1] m"),  # slip −12 kJ
        ("[body]\ncg_above_hubs = 600\n", "body.cg_above_hubs = 600 is out of range [0, 2.5] m"),  # toppled
        (
            "[actuator]\nmotoring_efficiency = 1e-300\n",
            "actuator.motoring_efficiency = 1e-300 is out of range [0.05, 1]",
        ),
        ("[driveline]\ngear_ratios = [3000.0]\n", "driveline.gear_ratios = 3000 is out of range [0.2, 20]"),  # 6e6 rpm
        ("[cargo]\nmax_mass = 1.8e7\n", "cargo.max_mass = 1.8e+07 is out of range (0, 100000] kg"),
        ("[body]\nsprung_mass = 1e300\n", "body.sprung_mass = 1e+300 is out of range [500, 100000] kg"),
        ("[tire]\nfriction_coefficient = nan\n", "tire.friction_coefficient = nan is out of range [0.05, 1.5]"),
        ("[rear]\ntire_damping = 'soft'\n", "rear.tire_damping must be a number in [10, 20000] N s/m, got 'soft'"),
    ],
)
def test_values_beyond_the_ranges_exit_2_naming_key_value_and_range(cli, tmp_path, text, message):
    path = tmp_path / "truck.toml"
    path.write_text(text)
    with pytest.raises(InputError, match=f"^{path}: " + re.escape(message)):
        load_vehicle(path)
    args = ("simulate", "--controller", "passive", "--cargo", "0", "--road", "flat", "--duration", "1")
    result = cli(*args, "--vehicle", str(path), "--out", str(tmp_path / "run"))
    assert result.returncode == 2 and message in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1 and "Traceback" not in result.stderr
    assert not (tmp_path / "run").exists()


def test_list_lengths_are_bounded_exactly():
    speeds = np.linspace(100.0, 10000.0, MAX_ENGINE_POINTS).tolist()
    most = vehicle_from_dict({"engine": {"speeds": speeds, "torques": [500.0] * MAX_ENGINE_POINTS}})
    assert len(most.engine.speeds) == MAX_ENGINE_POINTS
    check_vehicle(most)
    longer = np.linspace(100.0, 10000.0, MAX_ENGINE_POINTS + 1).tolist()
    with pytest.raises(InputError, match=r"^vehicle: engine\.speeds has 1,001 items, more than the 1,000 it may have$"):
        vehicle_from_dict({"engine": {"speeds": longer, "torques": [500.0] * (MAX_ENGINE_POINTS + 1)}})
    with pytest.raises(InputError, match=r"engine\.speeds has 1 items, fewer than the 2 it must have"):
        vehicle_from_dict({"engine": {"speeds": [1000.0], "torques": [500.0]}})
    gears = np.geomspace(20.0, 0.2, MAX_GEARS).tolist()
    assert vehicle_from_dict({"driveline": {"gear_ratios": gears}}).driveline.gear_ratios == tuple(gears)
    more = np.geomspace(20.0, 0.2, MAX_GEARS + 1).tolist()
    with pytest.raises(InputError, match=r"driveline\.gear_ratios has 33 items, more than the 32 it may have"):
        vehicle_from_dict({"driveline": {"gear_ratios": more}})
    with pytest.raises(InputError, match=r"driveline\.gear_ratios has 0 items, fewer than the 1 it must have"):
        vehicle_from_dict({"driveline": {"gear_ratios": []}})


def test_a_long_list_is_refused_before_any_of_its_items_is_read(tmp_path):
    # A 2 000 000-point engine map took 64 s to load; now its length alone refuses it, in a file, a table or Python
    huge = ["not read"] * 2_000_000
    start = time.perf_counter()
    with pytest.raises(InputError, match=r"engine\.torques has 2,000,000 items, more than the 1,000"):
        vehicle_from_dict({"engine": {"torques": huge}})
    with pytest.raises(InputError, match=r"engine\.speeds has 2,000,000 items, more than the 1,000"):
        EngineParameters(speeds=tuple(range(2_000_000)), torques=(1.0,) * 2_000_000)
    with pytest.raises(InputError, match=r"driveline\.gear_ratios has 2,000,000 items, more than the 32"):
        DrivelineParameters(gear_ratios=tuple(huge))
    assert time.perf_counter() - start < 1.0
    path = tmp_path / "map.toml"
    path.write_text("[engine]\nspeeds = [" + ", ".join(["1000.0"] * 1001) + "]\ntorques = [1]\n")
    with pytest.raises(InputError, match=r"map\.toml: engine\.speeds has 1,001 items, more than the 1,000"):
        load_vehicle(path)


@pytest.mark.parametrize(
    "data, named",
    [
        ({"driveline": {"downshift_speed": 2500.0, "upshift_speed": 3000.0}}, "driveline.downshift_speed = 2500 rpm"),
        (
            {"body": {"cg_to_front": 0.3, "cg_to_rear": 0.3}, "cargo": {"cg_from_rear_axle": 0.6}},
            "inside the wheelbase",
        ),
        ({"driveline": {"downshift_speed": 2300.0}}, "below upshift_speed"),
    ],
)
def test_keys_that_must_fit_together(data, named):
    with pytest.raises(InputError, match=re.escape(named)):
        vehicle_from_dict(data)
    engine = {"engine": {"speeds": [600.0, 5000.0], "torques": [1000.0, 0.0]}}
    if "upshift_speed" in data.get("driveline", {}):  # below a longer map's last speed it fits
        assert vehicle_from_dict(data | engine).driveline.downshift_speed == 2500.0


def test_the_file_round_trips_at_the_ranges_ends(tmp_path):
    data = {"front": {"wheel_radius": 1.0}, "rear": {"wheel_radius": 0.25}, "body": {"cg_above_hubs": 2.5}}
    vehicle = vehicle_from_dict(data)
    path = tmp_path / "truck.toml"
    path.write_text(vehicle_to_toml(vehicle))
    assert load_vehicle(path) == vehicle
