"""The MJCF templates (assets/mjcf) against the package's defaults, so that the two cannot drift apart.

``truck.xml`` holds the empty default truck (cargo 0, CG 0.6 m above the hubs, road starting at x = 0). Every
truck number it prints must be what :mod:`mjsusp.model.vehicle`'s defaults give; the numbers :mod:`mjsusp.model.mjcf`
uses as
they are (axes, gears, no contact, sensors, integrator) must be what the code expects. Placeholders that
``mjcf.build_spec`` always overwrites and that follow no vehicle default (axle/wheel mass split, axle inertia,
visual layout, heightfield) are not checked: see assets/mjcf/README.md.
"""

from __future__ import annotations

from xml.etree import ElementTree

import pytest

from mjsusp.core import defaults
from mjsusp.core.resources import assets_dir
from mjsusp.laws import designs
from mjsusp.laws.controller import STATE_SENSORS, VELOCITY_SENSORS
from mjsusp.model import mjcf
from mjsusp.model.vehicle import GRAVITY, Vehicle

VEHICLE = Vehicle()
EMPTY = VEHICLE.loaded(0.0)
AXLES = {"front": VEHICLE.front, "rear": VEHICLE.rear}
SPRUNG_SHARE = {"front": EMPTY.sprung_mass_front, "rear": EMPTY.sprung_mass_rear}
AXLE_X = {"front": VEHICLE.body.cg_to_front, "rear": -VEHICLE.body.cg_to_rear}
SPRINGREF_DIGITS = 5e-5  # m: the template prints springref to 4 decimals


@pytest.fixture(scope="module")
def truck() -> ElementTree.Element:
    return ElementTree.parse(assets_dir() / "mjcf" / "truck.xml").getroot()


@pytest.fixture(scope="module")
def scene() -> ElementTree.Element:
    return ElementTree.parse(assets_dir() / "mjcf" / "scene.xml").getroot()


def named(root: ElementTree.Element, tag: str, name: str) -> ElementTree.Element:
    """The one element ``<tag name=name>``."""
    found = root.findall(f".//{tag}[@name='{name}']")
    assert len(found) == 1, f"{len(found)} <{tag} name={name!r}> elements"
    return found[0]


def default(root: ElementTree.Element, cls: str, tag: str) -> ElementTree.Element:
    """The ``<tag>`` of ``<default class=cls>``."""
    element = root.find(f".//default[@class='{cls}']/{tag}")
    assert element is not None, f"no <{tag}> in default class {cls!r}"
    return element


def numbers(element: ElementTree.Element, attribute: str) -> list[float]:
    assert attribute in element.attrib, f"<{element.tag} name={element.get('name')!r}> has no {attribute}"
    return [float(v) for v in element.get(attribute).split()]


def number(element: ElementTree.Element, attribute: str) -> float:
    (value,) = numbers(element, attribute)
    return value


# ------------------------------------------------------------------------------ numbers from mjsusp.model.vehicle


def test_chassis_is_the_empty_sprung_body(truck):
    inertial = named(truck, "body", "chassis").find("inertial")
    assert number(inertial, "mass") == VEHICLE.body.sprung_mass == EMPTY.sprung_mass
    assert numbers(inertial, "diaginertia") == [VEHICLE.body.pitch_inertia] * 3
    assert EMPTY.pitch_inertia == VEHICLE.body.pitch_inertia
    assert numbers(inertial, "pos") == [0.0, 0.0, 0.0]


def test_chassis_starts_with_the_rear_wheel_over_the_road_start(truck):
    x, y, z = numbers(named(truck, "body", "chassis"), "pos")
    assert x == pytest.approx(EMPTY.cg_to_rear, abs=1e-12)
    assert y == 0.0
    # the hubs at their rest height (the wheel radius), the CG cg_above_hubs above them
    assert z == pytest.approx(mjcf.hub_rest_height(EMPTY) + VEHICLE.body.cg_above_hubs, abs=1e-12)
    assert VEHICLE.body.cg_above_hubs == mjcf.TABLE_1_2_HUB_DROP


@pytest.mark.parametrize("axle", ["front", "rear"])
def test_axles_sit_at_a_and_b_below_the_cg(truck, axle):
    assert numbers(named(truck, "frame", f"{axle}_axle_frame"), "pos") == pytest.approx([AXLE_X[axle], 0.0, 0.0])
    assert numbers(named(truck, "body", f"axle_{axle}"), "pos") == pytest.approx(
        [0.0, 0.0, -VEHICLE.body.cg_above_hubs]
    )


def test_cab_body_and_bed_are_laid_out_for_the_default_truck(truck):
    assert numbers(named(truck, "frame", "cab_frame"), "pos")[0] == pytest.approx(VEHICLE.body.cg_to_front)
    assert numbers(named(truck, "frame", "rear_body_frame"), "pos")[0] == pytest.approx(-VEHICLE.body.cg_to_rear)
    cargo_x = VEHICLE.cargo.cg_from_rear_axle - EMPTY.cg_to_rear
    assert numbers(named(truck, "frame", "bed_frame"), "pos")[0] == pytest.approx(cargo_x)
    assert numbers(named(truck, "geom", "bed"), "size")[0] == pytest.approx(0.5 * VEHICLE.cargo.bed_length)


def test_cargo_is_massless_at_the_cargo_cg(truck):
    cargo = named(truck, "body", "cargo")
    assert numbers(cargo, "pos") == pytest.approx([VEHICLE.cargo.cg_from_rear_axle - EMPTY.cg_to_rear, 0.0, 0.0])
    inertial = cargo.find("inertial")
    assert number(inertial, "mass") == EMPTY.cargo_mass == 0.0
    assert numbers(inertial, "diaginertia") == [0.0, 0.0, 0.0]


@pytest.mark.parametrize("axle", ["front", "rear"])
def test_suspension_spring_and_damper(truck, axle):
    parameters = AXLES[axle]
    joint = named(truck, "joint", f"suspension_{axle}")
    assert joint.get("class") == "suspension"
    assert number(joint, "stiffness") == parameters.suspension_stiffness
    assert number(joint, "damping") == parameters.suspension_damping
    # qpos = 0 is static equilibrium: the spring carries the sprung share's weight there
    springref = SPRUNG_SHARE[axle] * GRAVITY / parameters.suspension_stiffness
    assert number(joint, "springref") == pytest.approx(springref, abs=SPRINGREF_DIGITS)


@pytest.mark.parametrize("axle", ["front", "rear"])
def test_unsprung_mass_and_wheel_inertia(truck, axle):
    parameters = AXLES[axle]
    tube = number(named(truck, "body", f"axle_{axle}").find("inertial"), "mass")
    wheel_inertial = named(truck, "body", f"wheel_{axle}").find("inertial")
    wheel = number(wheel_inertial, "mass")
    assert tube + wheel == pytest.approx(parameters.unsprung_mass, abs=1e-9)
    spin = parameters.wheel_inertia
    assert numbers(wheel_inertial, "diaginertia") == pytest.approx([spin / 2, spin, spin / 2])


@pytest.mark.parametrize("axle", ["front", "rear"])
def test_tire_spring_damper_and_wheel_radius(truck, axle):
    parameters = AXLES[axle]
    tire = named(truck, "general", f"tire_{axle}")
    assert tire.get("class") == "tire_spring"
    assert numbers(tire, "biasprm") == [0.0, -parameters.tire_stiffness, -parameters.tire_damping]
    assert (tire.get("site"), tire.get("refsite")) == (f"tire_{axle}", "tire_reference")
    for side in ("left", "right"):
        assert numbers(named(truck, "geom", f"tire_{axle}_{side}"), "size")[0] == parameters.wheel_radius


def test_tire_reference_is_at_the_hubs_rest_height(truck):
    assert numbers(named(truck, "site", "tire_reference"), "pos") == pytest.approx(
        [0.0, 0.0, mjcf.hub_rest_height(EMPTY)]
    )


# ---------------------------------------------------------------------- numbers the code uses as they are


def test_active_suspension_force_range_is_the_design_limit(truck):
    active = default(truck, "active_suspension", "general")
    limit = mjcf.ACTUATOR_FORCE_LIMIT
    assert limit == designs.DEFAULT_FORCE_LIMIT
    assert numbers(active, "forcerange") == [-limit, limit]
    assert active.get("forcelimited") == "true"
    for axle in AXLES:
        actuator = named(truck, "general", f"actuator_{axle}")
        assert (actuator.get("class"), actuator.get("joint")) == ("active_suspension", f"suspension_{axle}")


def test_tire_actuators_act_along_world_z_and_only_push(truck):
    tire = default(truck, "tire_spring", "general")
    assert numbers(tire, "gear") == [0.0, 0.0, 1.0, 0.0, 0.0, 0.0]
    assert numbers(tire, "gainprm") == [1.0]
    assert tire.get("biastype") == "affine"
    assert numbers(tire, "forcerange") == [0.0, mjcf.TIRE_FORCE_CEILING]


def test_motors_on_the_suspension_and_the_rear_wheel(truck):
    for name, joint in (
        ("damper_front", "suspension_front"),
        ("damper_rear", "suspension_rear"),
        ("drive_torque", "spin_rear"),
    ):
        motor = named(truck, "motor", name)
        assert motor.get("joint") == joint
        assert numbers(motor, "gear") == [1.0]


def test_joint_axes_and_signs(truck):
    assert numbers(named(truck, "joint", "drive"), "axis") == [1.0, 0.0, 0.0]
    assert numbers(named(truck, "joint", "heave"), "axis") == [0.0, 0.0, 1.0]
    pitch = named(truck, "joint", "pitch")
    assert pitch.get("type") == "hinge" and numbers(pitch, "axis") == [0.0, -1.0, 0.0]  # positive nose-up
    assert numbers(pitch, "stiffness") == [0.0] and numbers(pitch, "damping") == [0.0]
    suspension = default(truck, "suspension", "joint")
    assert suspension.get("type") == "slide" and numbers(suspension, "axis") == [0.0, 0.0, -1.0]
    for cls, kind, axis in (("rigid_motion", "slide", None), ("spin", "hinge", [0.0, 1.0, 0.0])):
        joint = default(truck, cls, "joint")
        assert joint.get("type") == kind
        assert numbers(joint, "stiffness") == [0.0] and numbers(joint, "damping") == [0.0]
        if axis is not None:
            assert numbers(joint, "axis") == axis


def test_nothing_collides_and_inertia_is_explicit(truck):
    compiler = truck.find("compiler")
    assert compiler.get("inertiafromgeom") == "false" and compiler.get("angle") == "radian"
    geom = default(truck, "truck", "geom")
    assert (geom.get("contype"), geom.get("conaffinity"), geom.get("density")) == ("0", "0", "0")
    for name in ("chassis", "axle_front", "axle_rear", "wheel_front", "wheel_rear", "cargo"):
        assert named(truck, "body", name).find("inertial") is not None


def test_sensors_the_code_reads_exist(truck):
    sensors = {element.get("name") for element in truck.find("sensor")}
    needed = {name for name, _ in STATE_SENSORS + VELOCITY_SENSORS}
    needed |= {"chassis_linacc", "chassis_angacc", "drive_pos", "heave_pos", "pitch_pos"}
    for axle in AXLES:
        needed |= {f"suspension_{axle}_pos", f"suspension_{axle}_vel", f"wheel_{axle}_pos", f"wheel_{axle}_linvel"}
        needed |= {f"actuator_{axle}_force", f"tire_{axle}_force", f"damper_{axle}_force"}
    assert needed <= sensors, f"missing: {sorted(needed - sensors)}"


def test_scene_options(scene):
    assert scene.find("include").get("file") == "truck.xml"
    option = scene.find("option")
    assert number(option, "timestep") == defaults.DT
    assert option.get("integrator") == "implicitfast"
    assert option.find("flag").get("energy") == "enable"  # the energy ledgers read MuJoCo's energy
    road = named(scene, "geom", "road")
    assert (road.get("type"), road.get("hfield")) == ("hfield", "road")
    assert (road.get("contype"), road.get("conaffinity")) == ("0", "0")
