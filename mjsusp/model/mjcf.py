"""The MJCF truck on a heightfield road: build it from a loaded truck and a road, and address it by name.

``assets/mjcf/scene.xml`` (which includes ``truck.xml``) is a template; :func:`build_spec` loads it with
``mujoco.MjSpec.from_file`` and sets every number that depends on the truck, the cargo and the road through the
MjSpec API: the masses, joints and actuators here, the road's heightfield, the view and the truck as drawn in
:mod:`mjsusp.model.scene`. :class:`TruckModel` holds the compiled model with the addresses a rollout needs, looked up by
name; :func:`to_xml` (:mod:`mjsusp.model.mjcf_xml`) writes a self-contained model.

Coordinates
-----------
World x equals road x. At ``qpos = 0`` the chassis (origin at the loaded CG) is at x = ``road.x0 + b``, so the rear
wheel is over the road's first sample and the front wheel one wheelbase ahead; ``qpos[drive]`` is the distance the
CG has travelled. The road surface is at world z = ``road.z``; the hubs rest at the wheel radius above z = 0.

Signs (eq 6-23)
---------------
* ``pitch`` turns about −y: positive is nose-up, z_front = z_cg + a·θ.
* ``suspension_*`` slide along the chassis's −z: qpos is the deflection, sprung minus unsprung (positive
  in extension), and qpos = 0 is static equilibrium (docs/design.md, section 5).
* ``actuator_*`` (motor, gear 1 on those joints): positive force pushes the chassis up and the axle down.
* ``tire_*`` (site transmission, refsite ``tire_reference``, gear 0 0 1 0 0 0): length = hub height above its rest
  height (z_u about static equilibrium), force along world z at the hub, F = ctrl − kt·length − bt·velocity with
  ctrl = kt·z_road + bt·ż_road + static axle load (:meth:`TruckModel.set_tire_inputs`).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from mjsusp.core.errors import InputError
from mjsusp.core.resources import assets_dir
from mjsusp.model.mjcf_xml import to_xml  # noqa: F401 (importable from here)
from mjsusp.model.road import Road
from mjsusp.model.scene import (  # noqa: F401 (the scene's names stay importable from here)
    BED_FLOOR,
    CAMERA_TARGET_HEIGHT,
    CHASE_CAMERA,
    CHASE_TARGET_AHEAD,
    FLAT_ROAD_RANGE,
    FRONT_OVERHANG,
    GROUND_DROP,
    GROUND_HALF_WIDTH,
    GROUND_MARGIN,
    HEADBOARD_SHARE,
    REAR_OVERHANG,
    RIM_SHARE,
    ROAD_BASE,
    ROAD_HALF_WIDTH,
    SIDE_CAMERA,
    SLAB_LENGTH,
    SPOKE_SHARE,
    TABLE_1_2_HUB_DROP,
    VIEW_EXTENT,
    VIEW_FAR_MAX,
    VIEW_FAR_MIN,
    VIEW_NEAR,
    VISUAL_CG_HEIGHT,
    heightfield_profile,
    road_elevation,
    set_road,
    set_view,
    set_visual_layout,
    set_wheel_visuals,
)
from mjsusp.model.vehicle import GRAVITY, AxleParameters, LoadedTruck

#: m, hubs below the pitch axis by default. The linear models (and the thesis's linear half car) have no
#: heights: with the hubs 0.6 m below the CG (Table 1.2: AC = BD) the vertical tire loads act below the pitch
#: axis and add a negative pitch stiffness of hub_drop·Ms·g (150 kN m/rad at 18 t, 2.8 % of the suspension's
#: 5.3 MN m/rad, shifting the pitch mode by 1.4 %); the hubs also swing along x as the body pitches.
DEFAULT_HUB_DROP = 0.0
ACTUATOR_FORCE_LIMIT = 70000.0  # N, the thesis's actuator code
DAMPING_MODES = ("joint", "control")
TIRE_FORCE_MODES = ("actuator", "applied")
TIRE_FORCE_CEILING = 1e10  # N, upper end of the tire's force range when lift-off is modelled
AXLE_TUBE_LENGTH = 2.0  # m, nominal axle (a rod along y) for its rotational inertia
AXLE_TUBE_RADIUS = 0.1  # m
WHEEL_MASS_SHARE_MAX = 0.9  # the wheel's share of the unsprung mass is at most this
BED_WIDTH = 2.4  # m, cargo block width (y) for its roll and yaw inertia, which nothing uses
CARGO_VISUAL_HEIGHT_MIN = 0.02  # m

AXLES = ("front", "rear")


#: The sensor types MuJoCo computes at the acceleration stage that the truck has (a rollout's model leaves them out)
ACCELERATION_SENSORS = (
    mujoco.mjtSensor.mjSENS_ACCELEROMETER,
    mujoco.mjtSensor.mjSENS_FRAMELINACC,
    mujoco.mjtSensor.mjSENS_FRAMEANGACC,
)


#: The truck's sensors that no rollout reads, there for the viewer and for scripts (a rollout's model leaves them out)
VIEWER_SENSORS = (
    "chassis_velocimeter", "chassis_gyro", "chassis_pos", "chassis_quat", "chassis_linvel", "mount_front_linvel",
    "mount_rear_linvel",
)  # fmt: skip


def scene_path() -> Path:
    """The template scene, ``assets/mjcf/scene.xml``."""
    return assets_dir() / "mjcf" / "scene.xml"


def build_spec(
    truck: LoadedTruck,
    road: Road,
    *,
    force_limit: float | None = ACTUATOR_FORCE_LIMIT,
    tire_liftoff: bool = False,
    timestep: float = 0.001,
    hub_drop: float = DEFAULT_HUB_DROP,
    damping: str = "joint",
    tire_forces: str = "actuator",
    rollout_sensors: bool = False,
    energy: bool = True,
    visuals: bool = True,
) -> mujoco.MjSpec:
    """The truck carrying its cargo on ``road``, as an MjSpec edited from the template scene.

    Parameters
    ----------
    truck : LoadedTruck
        The truck with its cargo (masses kg, inertia kg m², lengths m).
    road : Road
        The road; its grid becomes the heightfield's columns.
    force_limit : float or None
        Active suspension force limit, N (symmetric); ``None`` leaves the actuators unlimited.
    tire_liftoff : bool
        If true, the tire force is clipped at 0 (the tire leaves the road instead of pulling it).
    timestep : float
        Physics timestep, s.
    hub_drop : float
        Height of the pitch axis (the CG) above the hubs, m; 0 by default (see ``DEFAULT_HUB_DROP``).
    damping : str
        ``"joint"``: the suspension dampers are the joints' ``damping`` and the tire dampers the tire actuators'
        velocity bias, which MuJoCo integrates itself (a model complete on its own, for the viewer).
        ``"control"``: both are zero in the model and the rollout applies them (the ``damper_*`` motors and the
        tire actuators' ctrl) with the velocity at the middle of the step, as it applies its state feedback:
        see :mod:`mjsusp.laws.controller` for why. Such a model is a rollout's, and it steps for less with the same
        trajectory bit for bit: with the ``Euler`` integrator (without velocity-dependent forces it is
        ``implicitfast``'s step) and with the constraint stage off (the model has no constraint: no contact,
        limit or equality; ~0.1 of ~2.7 µs a step).
    tire_forces : str
        ``"actuator"``: the tire actuators act along world z (the linear and limited modes). ``"applied"``: they
        are inert (zero gain and bias) and the complex model (:mod:`mjsusp.model.driving`) applies the tire's normal
        and longitudinal forces in the road's frame to the wheels itself.
    rollout_sensors : bool
        True keeps only the sensors a rollout reads: without the accelerometers and frame-acceleration sensors (a
        rollout takes the accelerations from ``qacc``; their ``mj_rnePostConstraint`` is ~0.3 of ~2.7 µs a step)
        and without :data:`VIEWER_SENSORS` (~0.1 µs). Nothing else moves.
    energy : bool
        False leaves MuJoCo's energy (``<flag energy>``) off: ``data.energy`` is then computed only where a run
        asks for it (``mj_energyPos``, ``mj_energyVel``), not at every step (~0.1 µs).
    visuals : bool
        False leaves out every geom but the road's and every texture, for a run that is not rendered: every geom
        is visual only (the bodies' inertia is explicit and contacts are off), so the trace is bit for bit the
        same, while MuJoCo's step spends no time placing 50 geoms (~0.5 of 3.7 µs) and the model compiles in
        ~1 instead of ~15 ms (the skybox's texture).
    """
    if tire_forces not in TIRE_FORCE_MODES:
        raise InputError(f"tire_forces must be one of {', '.join(TIRE_FORCE_MODES)}, got {tire_forces!r}")
    if damping not in DAMPING_MODES:
        raise InputError(f"damping must be one of {', '.join(DAMPING_MODES)}, got {damping!r}")
    if force_limit is not None and not force_limit > 0:
        raise InputError(f"force limit must be positive or None, got {force_limit!r}")
    if not timestep > 0:
        raise InputError(f"timestep must be positive, got {timestep!r}")
    spec = _template(visuals).copy()
    spec.option.timestep = timestep
    if damping == "control":
        # no velocity-dependent force is left to the integrator: implicitfast's (M − dt·D) is M, and Euler gives
        # its step bit for bit without forming D (~0.4 µs of ~3.2 a step)
        spec.option.integrator = mujoco.mjtIntegrator.mjINT_EULER
        spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
    if rollout_sensors:
        unread = [s for s in spec.sensors if s.type in ACCELERATION_SENSORS or s.name in VIEWER_SENSORS]
        for sensor in unread:
            spec.delete(sensor)
    if not energy:
        spec.option.enableflags &= ~int(mujoco.mjtEnableBit.mjENBL_ENERGY)
    _set_sprung_body(spec, truck, road, hub_drop)
    _set_cargo(spec, truck, visuals)
    for axle in AXLES:
        _set_axle(spec, truck, axle, hub_drop, damping == "joint", visuals)
    _set_tires(spec, truck, tire_liftoff, damping == "joint", tire_forces == "applied")
    _set_active_suspension(spec, force_limit)
    if visuals:
        set_visual_layout(spec, truck, hub_drop, hub_rest_height(truck))
    set_road(spec, road, visuals)
    set_view(spec, road, chassis_start(truck, road, hub_drop))
    return spec


@functools.lru_cache(maxsize=2)
def _template(visuals: bool) -> mujoco.MjSpec:
    """The template scene as loaded (copied for each model: a spec is edited in place); without ``visuals``, every
    geom but the road's (which :func:`heightfield_profile` reads), every texture, camera and light taken out (MuJoCo
    places the cameras and lights at every step: ~0.07 µs)."""
    spec = mujoco.MjSpec.from_file(str(scene_path()))
    if not visuals:
        for geom in [geom for geom in spec.geoms if geom.name != "road"]:
            spec.delete(geom)
        for material in spec.materials:
            material.textures = [""] * len(material.textures)
        for element in [*spec.textures, *spec.cameras, *spec.lights]:
            spec.delete(element)
    return spec


def exported_spec(
    truck: LoadedTruck, road: Road, mode: str, force_limit: float | None, timestep: float
) -> mujoco.MjSpec:
    """The model ``mjsusp mjcf`` writes for a run in ``mode`` with a design's ``force_limit`` (N): complete on its
    own (MuJoCo's own dampers, every visual), the limited model outside ``linear`` mode (the complex model's
    forces need the package)."""
    limited = mode != "linear"
    return build_spec(
        truck, road, force_limit=force_limit if limited else None, tire_liftoff=limited, timestep=timestep
    )


def build_model(truck: LoadedTruck, road: Road, **options: Any) -> mujoco.MjModel:
    """The compiled model of :func:`build_spec` (the same keyword options)."""
    return build_spec(truck, road, **options).compile()


# --------------------------------------------------------------------------------------------------- the builder


def hub_rest_height(truck: LoadedTruck) -> float:
    """World height of the hubs at rest (qpos = 0): the mean wheel radius, m."""
    return 0.5 * (truck.front.wheel_radius + truck.rear.wheel_radius)


def chassis_start(truck: LoadedTruck, road: Road, hub_drop: float) -> list[float]:
    """World position of the chassis's origin (the loaded CG) at qpos = 0, m: x = road.x0 + b, z = hubs + hub drop."""
    return [road.x0 + truck.cg_to_rear, 0.0, hub_rest_height(truck) + hub_drop]


def axle_parameters(truck: LoadedTruck, axle: str) -> AxleParameters:
    """The front or rear axle's parameters."""
    return {"front": truck.front, "rear": truck.rear}[axle]


def sprung_share(truck: LoadedTruck, axle: str) -> float:
    """Sprung mass carried by ``axle`` (Msf or Msr), kg."""
    return {"front": truck.sprung_mass_front, "rear": truck.sprung_mass_rear}[axle]


def axle_x(truck: LoadedTruck, axle: str) -> float:
    """Axle position along the chassis's x from the loaded CG, m (+a front, −b rear)."""
    return {"front": truck.cg_to_front, "rear": -truck.cg_to_rear}[axle]


def static_tire_loads(truck: LoadedTruck) -> tuple[float, float]:
    """Static front and rear tire forces, (Msf + Muf)·g and (Msr + Mur)·g, N."""
    return truck.static_axle_loads


def _set_sprung_body(spec: mujoco.MjSpec, truck: LoadedTruck, road: Road, hub_drop: float) -> None:
    """The chassis: placed at the start, carrying the empty sprung body's mass and pitch inertia."""
    body_parameters = truck.vehicle.body
    chassis = spec.body("chassis")
    chassis.pos = chassis_start(truck, road, hub_drop)
    empty_inertia = body_parameters.pitch_inertia  # roll and yaw are not modelled: the same number
    _set_inertial(
        chassis,
        mass=body_parameters.sprung_mass,
        pos=[body_parameters.cg_to_rear - truck.cg_to_rear, 0.0, 0.0],
        diaginertia=[empty_inertia, empty_inertia, empty_inertia],
    )
    spec.site("tire_reference").pos = [road.x0, 0.0, hub_rest_height(truck)]


def _set_cargo(spec: mujoco.MjSpec, truck: LoadedTruck, visuals: bool = True) -> None:
    """The cargo block: mass Mc at X1 ahead of the rear axle, pitch inertia Mc·(d² + h²)/12; massless with no cargo."""
    cargo_parameters = truck.vehicle.cargo
    mass = truck.cargo_mass
    length, height = cargo_parameters.bed_length, cargo_parameters.bed_height
    cargo = spec.body("cargo")
    cargo.pos = [cargo_parameters.cg_from_rear_axle - truck.cg_to_rear, 0.0, 0.0]
    _set_inertial(
        cargo,
        mass=mass,
        pos=[0.0, 0.0, 0.0],
        diaginertia=[
            mass * (BED_WIDTH**2 + height**2) / 12.0,
            mass * (length**2 + height**2) / 12.0,
            mass * (length**2 + BED_WIDTH**2) / 12.0,
        ],
    )
    if not visuals:
        return
    block = spec.geom("cargo_block")
    visual_height = max(height * mass / cargo_parameters.max_mass, CARGO_VISUAL_HEIGHT_MIN)
    block.size = [0.49 * length, 0.46 * BED_WIDTH, 0.5 * visual_height]
    if mass == 0.0:
        # kept but unseen, so that every cargo mass gives models of one layout (as the batched kernels need)
        block.rgba = [block.rgba[0], block.rgba[1], block.rgba[2], 0.0]


def wheel_mass(axle: AxleParameters) -> float:
    """The wheel's share of the unsprung mass: a uniform disc of the wheel's radius and inertia, kg."""
    disc = 2.0 * axle.wheel_inertia / axle.wheel_radius**2
    return min(disc, WHEEL_MASS_SHARE_MAX * axle.unsprung_mass)


def _set_axle(
    spec: mujoco.MjSpec, truck: LoadedTruck, axle: str, hub_drop: float, joint_damping: bool, visuals: bool = True
) -> None:
    """One unsprung body (axle + wheel) and its suspension joint, in equilibrium at qpos = 0."""
    parameters = axle_parameters(truck, axle)
    spec.frame(f"{axle}_axle_frame").pos = [axle_x(truck, axle), 0.0, 0.0]
    spec.body(f"axle_{axle}").pos = [0.0, 0.0, -hub_drop]

    wheel = wheel_mass(parameters)
    tube = parameters.unsprung_mass - wheel
    tube_end = tube * AXLE_TUBE_LENGTH**2 / 12.0
    _set_inertial(
        spec.body(f"axle_{axle}"),
        mass=tube,
        pos=[0.0, 0.0, 0.0],
        diaginertia=[tube_end, 0.5 * tube * AXLE_TUBE_RADIUS**2, tube_end],
    )
    spin = parameters.wheel_inertia
    _set_inertial(spec.body(f"wheel_{axle}"), mass=wheel, pos=[0.0, 0.0, 0.0], diaginertia=[spin / 2, spin, spin / 2])

    joint = spec.joint(f"suspension_{axle}")
    joint.stiffness = [parameters.suspension_stiffness, 0.0, 0.0]  # linear spring: no polynomial terms
    joint.damping = [parameters.suspension_damping if joint_damping else 0.0, 0.0, 0.0]
    # The joint's axis is the chassis's −z (q = deflection). Its spring force along q, −k·(q − springref), must
    # push the axle down (along +q) with the sprung share's weight at q = 0: k·springref = Ms_axle·g.
    joint.springref = sprung_share(truck, axle) * GRAVITY / parameters.suspension_stiffness

    if visuals:
        set_wheel_visuals(spec, axle, parameters.wheel_radius)


def _set_tires(spec: mujoco.MjSpec, truck: LoadedTruck, liftoff: bool, velocity_bias: bool, inert: bool) -> None:
    """The tire spring-dampers: F = ctrl − kt·length − bt·velocity, clipped at 0 when lift-off is modelled.

    Without ``velocity_bias`` the damping term is left to the ctrl (``damping="control"``); ``inert`` zeroes
    gain and bias (the complex model applies the tire forces itself).

    The clip at 0 alone is not lift-off: with the hub beyond the free tire's reach (spring part ≤ 0) a hub
    coming down would still be pushed by the damper across the gap. An affine actuator cannot switch its
    damping off with its spring, so the rollout does it in the ctrl (``rollout._slack_tires``: there the ctrl
    is the spring part alone, and the force exactly 0). A model with ``velocity_bias`` (the viewer's, the
    environment's) keeps that defect: its damper pushes across the gap.
    """
    for axle in AXLES:
        parameters = axle_parameters(truck, axle)
        actuator = spec.actuator(f"tire_{axle}")
        if inert:
            actuator.gainprm = _padded([0.0])
            actuator.biasprm = _padded([])
            actuator.forcelimited = mujoco.mjtLimited.mjLIMITED_FALSE
            continue
        actuator.gainprm = _padded([1.0])
        bt = parameters.tire_damping if velocity_bias else 0.0
        actuator.biasprm = _padded([0.0, -parameters.tire_stiffness, -bt])
        actuator.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE
        actuator.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE if liftoff else mujoco.mjtLimited.mjLIMITED_FALSE
        actuator.forcerange = [0.0, TIRE_FORCE_CEILING]


def _set_active_suspension(spec: mujoco.MjSpec, force_limit: float | None) -> None:
    """The active suspension motors, symmetric force limit or none."""
    for axle in AXLES:
        actuator = spec.actuator(f"actuator_{axle}")
        actuator.gear = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0]
        actuator.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE
        if force_limit is None:
            actuator.forcelimited = mujoco.mjtLimited.mjLIMITED_FALSE
        else:
            actuator.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
            actuator.forcerange = [-force_limit, force_limit]


def _set_inertial(body: mujoco.MjsBody, *, mass: float, pos: list[float], diaginertia: list[float]) -> None:
    body.explicitinertial = True
    body.mass = mass
    body.ipos = pos
    body.iquat = [1.0, 0.0, 0.0, 0.0]
    body.inertia = diaginertia


def _padded(values: list[float], size: int = 10) -> list[float]:
    return list(values) + [0.0] * (size - len(values))


# ------------------------------------------------------------------------------------------- the compiled model


@dataclass(frozen=True)
class JointAddress:
    """Where a one-dof joint lives in ``qpos`` and ``qvel``."""

    qpos: int
    qvel: int


def joint_address(model: mujoco.MjModel, name: str) -> JointAddress:
    """``qpos``/``qvel`` addresses of the joint ``name``."""
    joint = model.joint(name)
    return JointAddress(qpos=int(joint.qposadr[0]), qvel=int(joint.dofadr[0]))


def sensor_slices(model: mujoco.MjModel) -> dict[str, slice]:
    """Every named sensor's slice of ``sensordata``."""
    slices = {}
    for index in range(model.nsensor):
        sensor = model.sensor(index)
        start = int(sensor.adr[0])
        slices[sensor.name] = slice(start, start + int(sensor.dim[0]))
    return slices


@dataclass(frozen=True, eq=False)
class TruckModel:
    """The compiled truck on its road, with the addresses a rollout needs, looked up by name once.

    Attributes
    ----------
    model : mujoco.MjModel
    truck : LoadedTruck
    road : Road
    drive, heave, pitch, suspension_front, suspension_rear : JointAddress
        Joint addresses (drive m along x, heave m, pitch rad nose-up, suspension deflections m).
    actuator_front, actuator_rear, damper_front, damper_rear, tire_front, tire_rear : int
        Actuator ids.
    sensors : dict[str, slice]
        Each sensor's slice of ``data.sensordata``.
    tire_preload : tuple[float, float]
        Static front and rear tire forces, N.
    tire_stiffness, tire_damping : tuple[float, float]
        Front and rear kt (N/m) and bt (N s/m) of the tire law (the model holds bt only with damping="joint").
    wheel_x_offsets : tuple[float, float]
        Front and rear wheel x from the CG, m: (a, −b).
    x_start : float
        World (= road) x of the CG at qpos[drive] = 0, m.
    road_x, road_z : numpy.ndarray
        The heightfield's column positions and surface heights (its own float32 data), m.
    spin_front, spin_rear : JointAddress
        Wheel-spin joints (rad, about +y: positive when rolling forward, relative to the axle).
    drive_torque : int
        Actuator id of the driveline's torque on the rear wheels (N m).
    wheel_bodies : tuple[int, int]
        Body ids of the front and rear wheels (their origins are the hubs).
    """

    model: mujoco.MjModel
    truck: LoadedTruck
    road: Road
    drive: JointAddress
    heave: JointAddress
    pitch: JointAddress
    suspension_front: JointAddress
    suspension_rear: JointAddress
    actuator_front: int
    actuator_rear: int
    damper_front: int
    damper_rear: int
    tire_front: int
    tire_rear: int
    sensors: dict[str, slice]
    tire_preload: tuple[float, float]
    tire_stiffness: tuple[float, float]
    tire_damping: tuple[float, float]
    wheel_x_offsets: tuple[float, float]
    x_start: float
    road_x: np.ndarray
    road_z: np.ndarray
    spin_front: JointAddress
    spin_rear: JointAddress
    drive_torque: int
    wheel_bodies: tuple[int, int]

    @classmethod
    def build(cls, truck: LoadedTruck, road: Road, **options: Any) -> TruckModel:
        """Build, compile and address the truck on ``road`` (keyword options as :func:`build_spec`)."""
        return cls.from_model(build_model(truck, road, **options), truck, road)

    @classmethod
    def from_model(cls, model: mujoco.MjModel, truck: LoadedTruck, road: Road) -> TruckModel:
        """Address an already compiled truck model (e.g. one re-loaded from :func:`to_xml`)."""
        tire_ids = (model.actuator("tire_front").id, model.actuator("tire_rear").id)
        road_x, road_z = heightfield_profile(model)
        return cls(
            model=model,
            truck=truck,
            road=road,
            drive=joint_address(model, "drive"),
            heave=joint_address(model, "heave"),
            pitch=joint_address(model, "pitch"),
            suspension_front=joint_address(model, "suspension_front"),
            suspension_rear=joint_address(model, "suspension_rear"),
            actuator_front=model.actuator("actuator_front").id,
            actuator_rear=model.actuator("actuator_rear").id,
            damper_front=model.actuator("damper_front").id,
            damper_rear=model.actuator("damper_rear").id,
            tire_front=tire_ids[0],
            tire_rear=tire_ids[1],
            sensors=sensor_slices(model),
            tire_preload=static_tire_loads(truck),
            tire_stiffness=(truck.front.tire_stiffness, truck.rear.tire_stiffness),
            tire_damping=(truck.front.tire_damping, truck.rear.tire_damping),
            wheel_x_offsets=(truck.cg_to_front, -truck.cg_to_rear),
            x_start=float(model.body("chassis").pos[0]),
            road_x=road_x,
            road_z=road_z,
            spin_front=joint_address(model, "spin_front"),
            spin_rear=joint_address(model, "spin_rear"),
            drive_torque=model.actuator("drive_torque").id,
            wheel_bodies=(model.body("wheel_front").id, model.body("wheel_rear").id),
        )

    def road_height(self, x: np.ndarray | float) -> np.ndarray:
        """Road height at world x, m, from the heightfield's own data (linear between columns).

        Outside the field the end heights hold.
        """
        return np.interp(np.asarray(x, dtype=float), self.road_x, self.road_z)

    def set_initial_state(
        self,
        data: mujoco.MjData,
        z_road_front: float,
        z_road_rear: float,
        speed: float,
        state: np.ndarray | None = None,
    ) -> None:
        """Put the truck over the road at rest on its springs (or at the half-car ``state`` about that), driving.

        Parameters
        ----------
        z_road_front, z_road_rear : float
            Road heights under the wheels, m.
        speed : float
            Forward speed, m/s.
        state : array of 8, optional
            The half-car state of eq 6-23 about static equilibrium (deflections m, velocities m/s, rad/s);
            None for static equilibrium. Positions and velocities are set exactly, pitch not taken as small.
        """
        x = np.zeros(8) if state is None else np.asarray(state, dtype=float)
        if x.shape != (8,) or not np.all(np.isfinite(x)):
            raise InputError(f"initial state must be 8 finite numbers (eq 6-23), got {state!r}")
        a, b = self.truck.cg_to_front, self.truck.cg_to_rear
        drop = -float(self.model.body("axle_front").pos[2])  # hubs below the pitch axis, m
        hub_front, hub_rear = z_road_front + x[2], z_road_rear + x[6]  # hub heights about rest
        theta = 0.0
        for _ in range(4):  # hub z = z_cg ± arm·sin θ − (drop + q)·cos θ + drop, solved for z_cg and θ
            lift_front = hub_front + (drop + x[0]) * math.cos(theta) - drop
            lift_rear = hub_rear + (drop + x[4]) * math.cos(theta) - drop
            theta = math.asin((lift_front - lift_rear) / (a + b))
        z_cg = lift_front - a * math.sin(theta)
        data.qpos[self.heave.qpos], data.qpos[self.pitch.qpos] = z_cg, theta
        data.qpos[self.suspension_front.qpos], data.qpos[self.suspension_rear.qpos] = x[0], x[4]
        cos, sin = math.cos(theta), math.sin(theta)
        thetadot, zdot_cg = x[1], x[5]
        # hub velocity = ż_cg ± arm·cos θ·θ̇ + (drop + q)·sin θ·θ̇ − q̇·cos θ, solved for q̇
        data.qvel[self.suspension_front.qvel] = (zdot_cg + (a * cos + (drop + x[0]) * sin) * thetadot - x[3]) / cos
        data.qvel[self.suspension_rear.qvel] = (zdot_cg + (-b * cos + (drop + x[4]) * sin) * thetadot - x[7]) / cos
        data.qvel[self.heave.qvel], data.qvel[self.pitch.qvel] = zdot_cg, thetadot
        data.qvel[self.drive.qvel] = speed

    def wheel_x(self, drive_position: float) -> tuple[float, float]:
        """World x of the front and rear wheels when the CG has travelled ``drive_position`` m (pitch ignored)."""
        cg = self.x_start + drive_position
        return cg + self.wheel_x_offsets[0], cg + self.wheel_x_offsets[1]

    def set_tire_inputs(
        self,
        data: mujoco.MjData,
        z_road_front: float,
        z_road_rear: float,
        zdot_road_front: float = 0.0,
        zdot_road_rear: float = 0.0,
    ) -> None:
        """Write the tire actuators' ctrl, kt·z_road + bt·ż_road + static load (m, m/s → N)."""
        kf, kr = self.tire_stiffness
        bf, br = self.tire_damping
        pf, pr = self.tire_preload
        data.ctrl[self.tire_front] = kf * z_road_front + bf * zdot_road_front + pf
        data.ctrl[self.tire_rear] = kr * z_road_rear + br * zdot_road_rear + pr

    def sensor(self, data: mujoco.MjData, name: str) -> np.ndarray:
        """The named sensor's reading (a view of ``data.sensordata``)."""
        return data.sensordata[self.sensors[name]]
