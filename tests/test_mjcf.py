"""The MJCF truck: naming, mass properties, static equilibrium, sign conventions, the tire law, the road, XML."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from mjsusp.core.resources import assets_dir, controllers_dir
from mjsusp.model.mjcf import VIEWER_SENSORS, TruckModel, build_model, build_spec, exported_spec, scene_path, to_xml
from mjsusp.model.road import Road
from mjsusp.model.vehicle import GRAVITY, LoadedTruck, Vehicle

CARGOS = [0.0, 4500.0, 9000.0, 13500.0, 18000.0]
SPRUNG_BODIES = ("chassis", "cargo")


def flat_road(samples: int = 2001) -> Road:
    return Road(name="flat", z=np.zeros(samples), spacing=0.05)


def bumpy_road(samples: int = 2001, seed: int = 3) -> Road:
    """A few centimetres of random, smooth-ish roughness plus a sine, starting at x0 = 5 m."""
    rng = np.random.default_rng(seed)
    x = 0.05 * np.arange(samples)
    z = 0.03 * np.sin(2 * np.pi * x / 7.0) + 0.005 * rng.standard_normal(samples)
    return Road(name="bumpy", z=z, spacing=0.05, x0=5.0)


def loaded(cargo: float) -> LoadedTruck:
    return Vehicle().loaded(cargo)


def settle_on_flat_road(truck_model: TruckModel, seconds: float, **ctrl: float) -> mujoco.MjData:
    """Step ``seconds`` s with the tires fed the flat-road inputs and the given active forces (N)."""
    model = truck_model.model
    data = mujoco.MjData(model)
    for name, force in ctrl.items():
        data.ctrl[getattr(truck_model, name)] = force
    for _ in range(round(seconds / model.opt.timestep)):
        truck_model.set_tire_inputs(data, 0.0, 0.0, 0.0, 0.0)
        mujoco.mj_step(model, data)
    return data


def test_data_folders_are_found():
    assert (assets_dir() / "mjcf" / "scene.xml").is_file()
    assert (assets_dir() / "mjcf" / "truck.xml").is_file()
    assert scene_path().is_file()
    assert controllers_dir().is_dir()


def test_truck_template_loads_on_its_own():
    model = mujoco.MjModel.from_xml_path(str(assets_dir() / "mjcf" / "truck.xml"))
    assert [model.actuator(i).name for i in range(model.nu)] == [
        "actuator_front",
        "actuator_rear",
        "tire_front",
        "tire_rear",
        "damper_front",
        "damper_rear",
        "drive_torque",
    ]


@pytest.mark.parametrize("cargo", CARGOS)
def test_steps_one_second_on_a_bumpy_road_without_warnings(cargo):
    road = bumpy_road()
    truck_model = TruckModel.build(loaded(cargo), road)
    model = truck_model.model
    data = mujoco.MjData(model)
    speed = 10.0
    data.qvel[truck_model.drive.qvel] = speed
    for _ in range(1000):
        x_front, x_rear = truck_model.wheel_x(data.qpos[truck_model.drive.qpos])
        z_front, z_rear = truck_model.road_height([x_front, x_rear])
        slope_front, slope_rear = (truck_model.road_height([x_front + 1e-3, x_rear + 1e-3]) - [z_front, z_rear]) / 1e-3
        truck_model.set_tire_inputs(data, z_front, z_rear, speed * slope_front, speed * slope_rear)
        data.ctrl[truck_model.actuator_front] = 5000.0 * np.sin(20 * data.time)
        mujoco.mj_step(model, data)
    assert all(warning.number == 0 for warning in data.warning)
    assert np.all(np.isfinite(data.qpos))
    assert data.qpos[truck_model.drive.qpos] == pytest.approx(speed, rel=0.05)


def test_every_element_is_named():
    model = build_model(loaded(9000.0), flat_road())
    kinds = {
        mujoco.mjtObj.mjOBJ_BODY: model.nbody,
        mujoco.mjtObj.mjOBJ_JOINT: model.njnt,
        mujoco.mjtObj.mjOBJ_GEOM: model.ngeom,
        mujoco.mjtObj.mjOBJ_SITE: model.nsite,
        mujoco.mjtObj.mjOBJ_CAMERA: model.ncam,
        mujoco.mjtObj.mjOBJ_LIGHT: model.nlight,
        mujoco.mjtObj.mjOBJ_ACTUATOR: model.nu,
        mujoco.mjtObj.mjOBJ_SENSOR: model.nsensor,
        mujoco.mjtObj.mjOBJ_MATERIAL: model.nmat,
        mujoco.mjtObj.mjOBJ_TEXTURE: model.ntex,
        mujoco.mjtObj.mjOBJ_HFIELD: model.nhfield,
    }
    for kind, count in kinds.items():
        names = [mujoco.mj_id2name(model, kind, index) for index in range(count)]
        assert all(names), f"unnamed {kind.name}: {names}"
    for name in ("side", "chase"):
        assert model.camera(name).id >= 0


def test_no_geom_collides_or_has_mass():
    model = build_model(loaded(18000.0), flat_road())
    assert np.all(model.geom_contype == 0) and np.all(model.geom_conaffinity == 0)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    assert data.ncon == 0


def sprung_body_ids(model: mujoco.MjModel) -> list[int]:
    return [model.body(name).id for name in SPRUNG_BODIES]


def pitch_inertia_about_hinge(model: mujoco.MjModel, data: mujoco.MjData, bodies: list[int]) -> float:
    """Moment of inertia of ``bodies`` about the pitch hinge's axis (parallel-axis theorem), kg m²."""
    hinge = model.joint("pitch").id
    axis, anchor = data.xaxis[hinge], data.xanchor[hinge]
    total = 0.0
    for body in bodies:
        rotation = data.ximat[body].reshape(3, 3)
        inertia = rotation @ np.diag(model.body_inertia[body]) @ rotation.T
        offset = data.xipos[body] - anchor
        perpendicular = offset - (offset @ axis) * axis
        total += axis @ inertia @ axis + model.body_mass[body] * (perpendicular @ perpendicular)
    return total


@pytest.mark.parametrize("cargo", CARGOS)
def test_sprung_mass_and_pitch_inertia_match_appendix_a(cargo):
    truck = loaded(cargo)
    model = build_model(truck, flat_road())
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    bodies = sprung_body_ids(model)
    masses = model.body_mass[bodies]
    assert masses.sum() == pytest.approx(truck.sprung_mass, rel=1e-12)
    # the sprung CG is on the pitch hinge, so J about the hinge is J about the loaded CG
    sprung_cg = (masses[:, None] * data.xipos[bodies]).sum(axis=0) / masses.sum()
    np.testing.assert_allclose(sprung_cg, data.xanchor[model.joint("pitch").id], atol=1e-12)
    assert pitch_inertia_about_hinge(model, data, bodies) == pytest.approx(truck.pitch_inertia, rel=1e-9)
    # the chassis subtree is sprung + unsprung: nothing else carries mass
    chassis = model.body("chassis").id
    unsprung = truck.front.unsprung_mass + truck.rear.unsprung_mass
    assert model.body_subtreemass[chassis] == pytest.approx(truck.sprung_mass + unsprung, rel=1e-12)
    for axle in ("front", "rear"):
        parameters = truck.front if axle == "front" else truck.rear
        subtree = model.body_subtreemass[model.body(f"axle_{axle}").id]
        assert subtree == pytest.approx(parameters.unsprung_mass, rel=1e-12)
        spin = model.body_inertia[model.body(f"wheel_{axle}").id][1]
        assert spin == pytest.approx(parameters.wheel_inertia, rel=1e-12)


def test_wheels_start_over_the_road_and_a_wheelbase_apart():
    road = bumpy_road()
    truck = loaded(4500.0)
    truck_model = TruckModel.build(truck, road)
    data = mujoco.MjData(truck_model.model)
    mujoco.mj_forward(truck_model.model, data)
    rear_x = data.site("tire_rear").xpos[0]
    front_x = data.site("tire_front").xpos[0]
    assert rear_x == pytest.approx(road.x0, abs=1e-12)
    assert front_x == pytest.approx(road.x0 + truck.wheelbase, abs=1e-12)
    assert truck_model.wheel_x(0.0) == pytest.approx((front_x, rear_x), abs=1e-12)
    assert truck_model.wheel_x_offsets == (truck.cg_to_front, -truck.cg_to_rear)
    hubs = data.site("tire_front").xpos[2], data.site("tire_rear").xpos[2]
    assert hubs == pytest.approx((truck.front.wheel_radius, truck.rear.wheel_radius), abs=1e-12)


@pytest.mark.parametrize("cargo", CARGOS)
def test_qpos_zero_is_static_equilibrium_on_a_flat_road(cargo):
    truck = loaded(cargo)
    truck_model = TruckModel.build(truck, flat_road())
    data = settle_on_flat_road(truck_model, 2.0)
    for joint in ("heave", "pitch", "suspension_front", "suspension_rear"):
        assert abs(data.qpos[getattr(truck_model, joint).qpos]) < 1e-6, joint
    model = truck_model.model
    front_load, rear_load = truck.static_axle_loads
    assert front_load == pytest.approx((truck.sprung_mass_front + truck.front.unsprung_mass) * GRAVITY)
    assert data.actuator_force[truck_model.tire_front] == pytest.approx(front_load, rel=1e-6)
    assert data.actuator_force[truck_model.tire_rear] == pytest.approx(rear_load, rel=1e-6)
    assert truck_model.tire_preload == pytest.approx((front_load, rear_load), rel=1e-15)
    springs = data.qfrc_spring
    front_spring = springs[truck_model.suspension_front.qvel]
    rear_spring = springs[truck_model.suspension_rear.qvel]
    assert front_spring == pytest.approx(truck.sprung_mass_front * GRAVITY, rel=1e-6)
    assert rear_spring == pytest.approx(truck.sprung_mass_rear * GRAVITY, rel=1e-6)
    assert truck_model.sensor(data, "tire_front_force")[0] == pytest.approx(front_load, rel=1e-6)
    assert all(warning.number == 0 for warning in data.warning)
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST


def test_pitch_is_positive_nose_up():
    truck = loaded(9000.0)
    truck_model = TruckModel.build(truck, flat_road())
    model = truck_model.model
    data = mujoco.MjData(model)
    theta = 1e-4
    data.qpos[truck_model.pitch.qpos] = theta
    mujoco.mj_forward(model, data)
    front, rear, cg = (data.site(name).xpos[2] for name in ("mount_front", "mount_rear", "cg"))
    assert front - cg == pytest.approx(truck.cg_to_front * theta, rel=1e-6)
    assert rear - cg == pytest.approx(-truck.cg_to_rear * theta, rel=1e-6)
    assert truck_model.sensor(data, "pitch_pos")[0] == theta


def test_suspension_qpos_is_deflection_sprung_minus_unsprung():
    truck_model = TruckModel.build(loaded(0.0), flat_road())
    model = truck_model.model
    data = mujoco.MjData(model)
    data.qpos[truck_model.suspension_front.qpos] = 0.01
    mujoco.mj_forward(model, data)
    mount = data.site("mount_front").xpos[2]
    hub = data.site("tire_front").xpos[2]
    mujoco.mj_resetData(model, data)
    mujoco.mj_forward(model, data)
    rest = data.site("mount_front").xpos[2] - data.site("tire_front").xpos[2]
    assert (mount - hub) - rest == pytest.approx(0.01, rel=1e-12)


def test_positive_actuator_force_raises_the_chassis():
    truck = loaded(9000.0)
    truck_model = TruckModel.build(truck, flat_road())
    force = 10000.0
    data = settle_on_flat_road(truck_model, 8.0, actuator_front=force)
    deflection = data.qpos[truck_model.suspension_front.qpos]
    heave = data.qpos[truck_model.heave.qpos]
    assert deflection > 0 and heave > 0 and data.qpos[truck_model.pitch.qpos] > 0
    # The force is internal, so the tire loads do not change and the spring gives way by F/ks (as in the linear
    # half car; the hubs sit at the pitch axis's height, mjcf.DEFAULT_HUB_DROP).
    assert deflection == pytest.approx(force / truck.front.suspension_stiffness, rel=0.002)
    assert heave == pytest.approx(deflection * truck.cg_to_rear / truck.wheelbase, rel=0.01)
    assert data.actuator_force[truck_model.actuator_front] == force


def test_tire_length_velocity_and_force_direction():
    """Site transmission with a world-fixed refsite: length = hub z above rest, force along world z at the hub."""
    truck_model = TruckModel.build(loaded(13500.0), flat_road())
    model = truck_model.model
    data = mujoco.MjData(model)
    rng = np.random.default_rng(7)
    data.qpos[:] = 0.02 * rng.standard_normal(model.nq)
    data.qvel[:] = 0.5 * rng.standard_normal(model.nv)
    mujoco.mj_forward(model, data)
    reference = data.site("tire_reference").xpos[2]
    tires = [truck_model.tire_front, truck_model.tire_rear]
    for tire, site in zip(tires, ("tire_front", "tire_rear")):
        assert data.actuator_length[tire] == pytest.approx(data.site(site).xpos[2] - reference, abs=1e-14)
        jacobian = np.zeros((3, model.nv))
        mujoco.mj_jacSite(model, data, jacobian, None, model.site(site).id)
        np.testing.assert_allclose(actuator_moment_row(model, data, tire), jacobian[2], atol=1e-12)
    # finite difference of the length along qvel equals actuator_velocity
    step = 1e-7
    lengths = data.actuator_length[tires].copy()
    velocities = data.actuator_velocity[tires].copy()
    moved = mujoco.MjData(model)
    moved.qpos[:] = data.qpos
    mujoco.mj_integratePos(model, moved.qpos, data.qvel, step)
    mujoco.mj_forward(model, moved)
    np.testing.assert_allclose((moved.actuator_length[tires] - lengths) / step, velocities, rtol=1e-5, atol=1e-8)
    # the tire force enters qfrc_actuator as J_z^T F
    data.ctrl[:] = 0.0
    truck_model.set_tire_inputs(data, 0.01, -0.02, 0.3, -0.1)
    mujoco.mj_forward(model, data)
    expected = sum(actuator_moment_row(model, data, tire) * data.actuator_force[tire] for tire in tires)
    np.testing.assert_allclose(data.qfrc_actuator, expected, rtol=1e-12, atol=1e-9)
    kf, bf = truck_model.tire_stiffness[0], truck_model.tire_damping[0]
    front = truck_model.tire_front
    law = kf * (0.01 - data.actuator_length[front]) + bf * (0.3 - data.actuator_velocity[front])
    assert data.actuator_force[front] == pytest.approx(law + truck_model.tire_preload[0], rel=1e-12)


def actuator_moment_row(model: mujoco.MjModel, data: mujoco.MjData, actuator: int) -> np.ndarray:
    """Dense row ``actuator`` of the actuator moment matrix (d length / d qvel)."""
    row = np.zeros(model.nv)
    start, count = data.moment_rowadr[actuator], data.moment_rownnz[actuator]
    row[data.moment_colind[start : start + count]] = data.actuator_moment[start : start + count]
    return row


def test_road_height_samples_the_heightfield_data():
    road = bumpy_road(samples=3001)
    truck_model = TruckModel.build(loaded(0.0), road)
    span = np.ptp(road.z)
    tolerance = 1e-7 * span  # the heightfield stores float32: half an ulp of 1 is 6e-8 of the range
    points = road.x
    midpoints = 0.5 * (points[1:] + points[:-1])
    np.testing.assert_allclose(truck_model.road_height(points), road.height(points), rtol=0, atol=tolerance)
    np.testing.assert_allclose(truck_model.road_height(midpoints), road.height(midpoints), rtol=0, atol=tolerance)
    assert truck_model.road_height(road.x0 + 0.3) == pytest.approx(float(road.height(road.x0 + 0.3)), abs=tolerance)
    model = truck_model.model
    assert model.hfield("road").ncol[0] == road.z.size
    assert model.geom("road").pos[0] - model.hfield("road").size[0] == pytest.approx(road.x0, abs=1e-12)


def test_road_height_of_a_flat_road_is_zero():
    truck_model = TruckModel.build(loaded(0.0), flat_road())
    assert np.all(truck_model.road_height(np.linspace(0.0, 100.0, 7)) == 0.0)


def test_to_xml_round_trip_keeps_road_and_masses():
    truck = loaded(13500.0)
    road = bumpy_road()
    spec = build_spec(truck, road, tire_liftoff=True)
    model = spec.compile()
    text = to_xml(spec)
    assert "elevation=" in text and "<include" not in text
    again = mujoco.MjModel.from_xml_string(text)
    np.testing.assert_array_equal(again.hfield_data, model.hfield_data)
    visual_orientation = {"cam_quat", "cam_mat0", "light_dir", "light_dir0", "geom_quat"}  # written with %g
    for field in dir(model):
        value = getattr(model, field)
        if field.startswith("_") or not isinstance(value, np.ndarray) or value.dtype.kind not in "fiub":
            continue
        tolerance = 1e-6 if field in visual_orientation else 0.0
        np.testing.assert_allclose(getattr(again, field), value, rtol=0, atol=tolerance, err_msg=field)
    reloaded = TruckModel.from_model(again, truck, road)
    np.testing.assert_array_equal(
        reloaded.road_height(road.x), TruckModel.from_model(model, truck, road).road_height(road.x)
    )
    assert again.opt.timestep == model.opt.timestep
    assert again.opt.enableflags & mujoco.mjtEnableBit.mjENBL_ENERGY


def min_tire_force_after_drop(tire_liftoff: bool, height: float = 0.3) -> float:
    truck_model = TruckModel.build(loaded(9000.0), flat_road(), tire_liftoff=tire_liftoff)
    model = truck_model.model
    data = mujoco.MjData(model)
    data.qpos[truck_model.heave.qpos] = height
    tires = [truck_model.tire_front, truck_model.tire_rear]
    lowest = np.inf
    for _ in range(1500):
        truck_model.set_tire_inputs(data, 0.0, 0.0)
        mujoco.mj_step(model, data)
        lowest = min(lowest, data.actuator_force[tires].min())
    assert all(warning.number == 0 for warning in data.warning)
    return lowest


def test_tire_liftoff_keeps_tire_force_nonnegative():
    assert min_tire_force_after_drop(tire_liftoff=True) == 0.0
    assert min_tire_force_after_drop(tire_liftoff=False) < -1e5


def test_active_force_limit_is_switchable():
    road = flat_road()
    limited = TruckModel.build(loaded(0.0), road, force_limit=70000.0)
    unlimited = TruckModel.build(loaded(0.0), road, force_limit=None)
    for truck_model, expected in ((limited, 70000.0), (unlimited, 1e6)):
        data = mujoco.MjData(truck_model.model)
        data.ctrl[truck_model.actuator_rear] = 1e6
        mujoco.mj_forward(truck_model.model, data)
        assert data.actuator_force[truck_model.actuator_rear] == expected
    with pytest.raises(ValueError):
        build_spec(loaded(0.0), road, force_limit=-1.0)


def test_timestep_and_view_follow_the_arguments():
    road = flat_road(samples=40001)  # 2 km
    model = build_model(loaded(0.0), road, timestep=0.0005)
    assert model.opt.timestep == 0.0005
    assert model.stat.extent == pytest.approx(10.0)
    assert model.vis.map.znear * model.stat.extent == pytest.approx(0.1)
    assert model.vis.map.zfar * model.stat.extent >= 2000.0


def test_applied_tire_forces_make_the_tire_actuators_inert():
    model = TruckModel.build(loaded(9000.0), bumpy_road(), tire_forces="applied", hub_drop=0.6).model
    for name in ("tire_front", "tire_rear"):
        actuator = model.actuator(name)
        assert np.all(actuator.gainprm == 0) and np.all(actuator.biasprm == 0)
    assert model.body("axle_front").pos[2] == pytest.approx(-0.6)
    with pytest.raises(ValueError, match="tire_forces"):
        TruckModel.build(loaded(0.0), bumpy_road(), tire_forces="contact")


@pytest.mark.parametrize("mode", ["linear", "limited", "nonlinear"])
def test_the_exported_model_is_complete_and_limited_outside_linear_mode(mode):
    truck, road = Vehicle().loaded(9000.0), Road("flat", np.zeros(2001))
    model = exported_spec(truck, road, mode, 70_000.0, 0.002).compile()
    actuator = model.actuator("actuator_front").id
    limited = mode != "linear"
    assert bool(model.actuator_forcelimited[actuator]) == limited
    assert not limited or model.actuator_forcerange[actuator, 1] == 70_000.0
    assert model.opt.timestep == 0.002 and model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    assert model.dof_damping[TruckModel.from_model(model, truck, road).suspension_front.qvel] > 0  # its own dampers
    assert model.ngeom > 1  # every visual


def test_a_rollout_s_lean_model_steps_the_full_model_s_trajectory_and_its_qacc_is_the_cg_s_acceleration():
    """Without the sensors a rollout does not read, energy, cameras, lights and the constraint stage the trajectory
    is the same bit for bit, and the heave and pitch joints' qacc are the CG's frame accelerations (framelinacc
    carries −g; pitch turns about −y) to rounding."""
    truck, road = loaded(9000.0), bumpy_road()
    full = TruckModel.build(truck, road, damping="control")
    lean = TruckModel.build(truck, road, damping="control", rollout_sensors=True, energy=False, visuals=False)
    assert full.model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
    assert not lean.model.opt.enableflags & mujoco.mjtEnableBit.mjENBL_ENERGY
    assert {"chassis_linacc", "chassis_angacc", "chassis_accelerometer"} <= set(full.sensors)
    assert not {"chassis_linacc", "chassis_angacc", "chassis_accelerometer", *VIEWER_SENSORS} & set(lean.sensors)
    assert lean.model.ncam == lean.model.nlight == 0 and full.model.ncam > 0
    datas = [mujoco.MjData(tm.model) for tm in (full, lean)]
    for tm, data in zip((full, lean), datas):
        data.qvel[tm.drive.qvel] = 20.0
    heave, pitch = full.heave.qvel, full.pitch.qvel
    worst = 0.0
    for step in range(2000):
        for tm, data in zip((full, lean), datas):
            x_f, x_r = tm.wheel_x(float(data.qpos[tm.drive.qpos]))
            tm.set_tire_inputs(data, float(tm.road_height(x_f)), float(tm.road_height(x_r)), 0.0, 0.0)
            data.ctrl[tm.actuator_front] = 3000.0 * np.sin(step / 50.0)
            mujoco.mj_step(tm.model, data)
        np.testing.assert_array_equal(datas[0].qpos, datas[1].qpos)
        sensors = datas[0].sensordata
        linacc, angacc = sensors[full.sensors["chassis_linacc"]], sensors[full.sensors["chassis_angacc"]]
        worst = max(worst, abs(linacc[2] - GRAVITY - datas[1].qacc[heave]), abs(-angacc[1] - datas[1].qacc[pitch]))
    assert worst < 1e-12
    assert abs(datas[1].qacc[heave]) > 0.1  # the road moved the truck
