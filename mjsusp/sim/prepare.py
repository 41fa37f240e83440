"""A run made ready to step: :func:`prepare` checks its spec and builds its road, compiled truck and control law.

Constant-speed runs precompute the road under the wheels at every step; a ``nonlinear`` run (the complex model)
has its own model, with the hubs below the CG and the tire forces applied by :mod:`mjsusp.model.driving`. Compiled
models are shared by the runs that differ only in their controller (:func:`clear_caches` forgets them and the
generated roads).

A scheduled design's gains are taken at the cargo the truck senses at rest before it drives off
(:func:`sensed_cargo`: its static suspension deflections, measured on its MuJoCo model, into
:func:`mjsusp.design.lqr.estimate_cargo`), not at the spec's cargo.
"""

from __future__ import annotations

import functools
import threading
import weakref
from dataclasses import dataclass

import mujoco
import numpy as np

from mjsusp.core.errors import InputError, shown
from mjsusp.design.lqr import estimate_cargo
from mjsusp.laws.controller import FeedbackLaw, check_timestep, feedback_law
from mjsusp.laws.designs import ControllerDesign, load_design
from mjsusp.laws.family import LawFamily
from mjsusp.laws.registry import family_for
from mjsusp.model.driving import AxleAddresses, axle_addresses
from mjsusp.model.mjcf import TruckModel, sprung_share
from mjsusp.model.road import Road, flat_road
from mjsusp.model.road_envelope import contact_length, tire_envelope
from mjsusp.model.vehicle import GRAVITY, LoadedTruck
from mjsusp.sim.native import timers_off
from mjsusp.sim.spec import RunSpec, generated_road, preview_reach

#: Load sensing: the truck stands at rest this long (s) while its static deflections are read and averaged.
REST_TIME = 0.5
#: m: the level road of the model a driving run's timestep is checked on (the truck's wheelbase and then some).
PROXY_ROAD_LENGTH = 50.0


def clear_caches() -> None:
    """Forget the generated roads and compiled models kept for reuse."""
    _level_road.cache_clear()
    generated_road.cache_clear()
    _truck_model.cache_clear()
    _sensed_cargo.cache_clear()
    with _ENVELOPING:
        _ENVELOPES.clear()


@functools.lru_cache(maxsize=32)
def _truck_model(
    truck, road: Road, force_limit: float | None, tire_liftoff: bool, timestep: float, visuals: bool = False
) -> TruckModel:
    """The compiled truck, shared by the runs that differ only in their controller (an MjModel is read-only)."""
    return TruckModel.build(
        truck, road, force_limit=force_limit, tire_liftoff=tire_liftoff, timestep=timestep, damping="control",
        rollout_sensors=True, energy=False, visuals=visuals,
    )  # fmt: skip


@dataclass(frozen=True, eq=False)
class PreparedRun:
    """A run's compiled model, control law and precomputed road inputs."""

    spec: RunSpec
    design: ControllerDesign
    truck_model: TruckModel
    law: FeedbackLaw
    road_start: np.ndarray  # (nstep + 2, 2): road under the front and rear wheel at each step's start, m
    road_rate: np.ndarray  # (nstep + 1, 2): mean road velocity over each step, m/s

    @functools.cached_property
    def axles(self) -> tuple[AxleAddresses, AxleAddresses]:
        """The front and the rear axle's addresses in the compiled truck."""
        return axle_addresses(self.truck_model)

    @property
    def family(self) -> LawFamily:
        """The law family that applies the run's law (:mod:`mjsusp.laws.registry`)."""
        return family_for(self.design.approach)

    @property
    def limited(self) -> bool:
        """Whether lift-off and the design's limits apply (``limited`` and ``nonlinear`` modes)."""
        return self.spec.mode != "linear"

    @property
    def driving(self) -> bool:
        """Whether this is the complex model (``nonlinear`` mode)."""
        return self.spec.mode == "nonlinear"


def prepare(spec: RunSpec, visuals: bool = False) -> PreparedRun:
    """Check ``spec``, build the road, the truck model and the control law.

    ``visuals``: the model keeps the truck's visual geoms, for rendering (:mod:`mjsusp.app.render`); without them
    (the default) it steps faster and gives the same trace bit for bit.
    """
    spec.check()
    design = spec.design()
    design.check_mode(spec.mode)
    truck = spec.vehicle.loaded(spec.cargo)
    check_static_load(truck)
    road = tire_road(truck, spec.make_road())
    needed = spec.speed * spec.duration + truck.wheelbase + preview_reach(design)
    if road.length + 1e-9 < needed and spec.mode != "nonlinear":  # a driving run stops at the road's end
        raise InputError(f"road {road.name} is {road.length:g} m long, the run needs {needed:g} m")
    if spec.mode == "nonlinear":
        return _prepare_driving(spec, design, truck, road, visuals)
    limited = spec.mode == "limited"
    known = _sensed_cargo(_truck_model(truck, road, None, False, spec.dt)) if design.scheduled else None
    truck_model = _truck_model(truck, road, design.force_limit if limited else None, limited, spec.dt, visuals)
    # one step beyond the run, so that the last snapshot's command has its road input too
    t = spec.dt * np.arange(spec.nstep + 2)
    front, rear = truck_model.wheel_x(spec.speed * t)
    road_start = np.column_stack([truck_model.road_height(front), truck_model.road_height(rear)])
    road_rate = np.diff(road_start, axis=0) / spec.dt
    check_tire_controls(truck_model, road_start, road_rate, spec.dt)
    law = feedback_law(
        truck_model,
        design,
        (road_start[:-1, 0], road_start[:-1, 1]),
        (road_rate[:, 0], road_rate[:, 1]),
        apply_limits=limited,
        known_cargo=known,
        seed=spec.seed,
    )
    check_timestep(design, truck_model, law, spec.dt)
    return PreparedRun(spec, design, truck_model, law, road_start, road_rate)


#: Each road's envelope by the radius and contact length of the wheel that envelops it (None: the road itself),
#: kept while the road is (a generated road is one object for all its runs, so its envelope is made once)
_ENVELOPES: weakref.WeakKeyDictionary[Road, dict[tuple[float, float], Road | None]] = weakref.WeakKeyDictionary()
_ENVELOPING = threading.Lock()


def tire_road(truck: LoadedTruck, road: Road) -> Road:
    """``road`` as the run's tires see it: enveloped by the smaller wheel, over the shorter static contact patch,
    where the wheels cannot follow it (:func:`mjsusp.model.road_envelope.tire_envelope`), else ``road`` itself."""
    radius = min(truck.front.wheel_radius, truck.rear.wheel_radius)
    footprint = min(
        contact_length(axle.wheel_radius, load / axle.tire_stiffness)
        for axle, load in zip((truck.front, truck.rear), truck.static_axle_loads)
    )
    with _ENVELOPING:
        known = _ENVELOPES.get(road, {}).get((radius, footprint), False)
    if known is False:
        known = tire_envelope(road, radius, footprint)
        known = None if known is road else known
        with _ENVELOPING:
            _ENVELOPES.setdefault(road, {})[(radius, footprint)] = known
    return road if known is None else known


def check_static_load(truck: LoadedTruck) -> None:
    """InputError naming the cargo where a tire of ``truck`` at rest would be compressed beyond its wheel's radius
    (its hub at or below the road: the validity envelope's bound, :func:`mjsusp.sim.checks.envelope_violations`), in
    every mode: no run of such a truck means anything (a linear one would run on, its tires pulling the road)."""
    for name, axle, load in zip(("front", "rear"), (truck.front, truck.rear), truck.static_axle_loads):
        compression = load / axle.tire_stiffness
        if compression > axle.wheel_radius:
            raise InputError(
                f"cargo {shown(truck.cargo_mass)} kg is more than this truck's tires carry: at rest its {name} tire "
                f"({name}.tire_stiffness {shown(axle.tire_stiffness)} N/m, {load / 1e3:.4g} kN) would be compressed "
                f"{compression:.3g} m, beyond its wheel's radius {shown(axle.wheel_radius)} m (the hub below the road)"
            )


def check_tire_controls(truck_model: TruckModel, road_start: np.ndarray, road_rate: np.ndarray, dt: float) -> None:
    """InputError naming the road's height where a constant-speed run's tire actuator would take a control beyond
    MuJoCo's bound (``mujoco.mjMAXVAL``, 1e10): MuJoCo would warn and zero it, and the truck fall through its tire.

    A tire's control is kt·z_road + bt·ż_road + its static load (:func:`mjsusp.laws.controller.feedback_law`), with
    z_road the road's height itself: the default rear tire (3.36 MN/m) takes roads up to 2976 m high. The complex
    model applies its tire forces itself and takes any height a road may have (``MAX_ROAD_HEIGHT``, 10 km).
    """
    reach = min((mujoco.mjMAXVAL - load) / kt for kt, load in zip(truck_model.tire_stiffness, truck_model.tire_preload))
    rows = min(len(road_start), len(road_rate))
    kt, bt = np.asarray(truck_model.tire_stiffness), np.asarray(truck_model.tire_damping)
    control = np.abs(kt * road_start[:rows] + bt * road_rate[:rows] + np.asarray(truck_model.tire_preload))
    beyond = ~(control <= mujoco.mjMAXVAL)  # (rows, 2); nan is beyond too
    if not beyond.any():
        return
    row = int(np.argmax(beyond.any(axis=1)))  # the earliest, front before rear
    axle = int(np.argmax(beyond[row]))
    raise InputError(
        f"road {truck_model.road.name} is too high for the {('front', 'rear')[axle]} tire of a constant-speed run: at "
        f"z = {road_start[row, axle]:g} m (t = {row * dt:g} s) its control kt·z + bt·dz/dt + load would be "
        f"{control[row, axle]:.3g} N, beyond MuJoCo's bound {mujoco.mjMAXVAL:g} (it would zero it); this truck's "
        f"linear and limited modes take roads within ±{reach:.0f} m (shift the road's heights toward 0, or use "
        "--mode nonlinear)"
    )


@functools.lru_cache(maxsize=1)
def _level_road() -> Road:
    """The short level road of the model a driving run's timestep is checked and its load sensed on (neither
    depends on the road: sharing it lets every run of one truck share that model, compiled once)."""
    return flat_road(PROXY_ROAD_LENGTH)


def _prepare_driving(spec: RunSpec, design: ControllerDesign, truck, road: Road, visuals: bool) -> PreparedRun:
    """A ``nonlinear`` run: its own model (hubs below the CG, tire forces applied), the law without road terms.

    The timestep is checked, and a scheduled design's cargo sensed, on the constant-speed model of the same truck
    on a short level road: its spring, damper and feedback structure is the one that limits the step.
    """
    truck_model = TruckModel.build(
        truck,
        road,
        force_limit=design.force_limit,
        timestep=spec.dt,
        damping="control",
        hub_drop=truck.vehicle.body.cg_above_hubs,
        tire_forces="applied",
        rollout_sensors=True,
        visuals=visuals,
    )
    proxy = _truck_model(truck, _level_road(), None, False, spec.dt)  # one a truck, whatever its road
    known = _sensed_cargo(proxy) if design.scheduled else None
    no_road = (np.zeros(1), np.zeros(1))
    check_timestep(design, proxy, feedback_law(proxy, design, no_road, no_road, False, known), spec.dt)
    law = feedback_law(truck_model, design, no_road, no_road, apply_limits=True, known_cargo=known, seed=spec.seed)
    return PreparedRun(spec, design, truck_model, law, np.zeros((1, 2)), np.zeros((1, 2)))


def static_deflections(truck_model: TruckModel) -> np.ndarray:
    """The truck's front and rear suspension deflections at rest on a level road, m from the empty truck's rest
    (positive in extension): what ride-height sensors calibrated on the empty truck read.

    ``truck_model`` is a constant-speed model (tires as actuators, ``damping="control"``), which carries the
    truck's weight on the same springs as the complex model's at rest. The truck stands on its springs at rest,
    passive (its dampers and tires under the passive law), for ``REST_TIME`` s, and the deflections are averaged
    over that time. A spring's reading is its length against its length on the empty truck at rest,
    q − q_spring + q_spring,empty (q_spring = Ms_axle·g/ks, the joint's ``springref``). (Let down from the empty
    truck's ride height instead, the loaded truck's lightly damped body modes take over 10 s to settle within a
    millimetre: measured at 18 t, ±1 cm after 8 s.)
    """
    model, truck = truck_model.model, truck_model.truck
    joints = (truck_model.suspension_front, truck_model.suspension_rear)
    axles = (("front", truck.front), ("rear", truck.rear))
    empty = truck.vehicle.loaded(0.0)
    empty_rest = np.array([sprung_share(empty, name) * GRAVITY / a.suspension_stiffness for name, a in axles])
    springref = np.array([model.qpos_spring[joint.qpos] for joint in joints])
    no_road = (np.zeros(1), np.zeros(1))
    law = feedback_law(truck_model, load_design("passive"), no_road, no_road, apply_limits=False)
    data = mujoco.MjData(model)
    truck_model.set_initial_state(data, 0.0, 0.0, 0.0)
    mujoco.mj_forward(model, data)
    previous = data.sensordata.copy()
    steps = max(1, round(REST_TIME / model.opt.timestep))
    total = np.zeros(2)
    with timers_off():
        for _ in range(steps):
            mujoco.mj_step1(model, data)
            data.ctrl[:] = law.K @ data.sensordata + law.K_previous @ previous + law.offset_at(0)
            previous[:] = data.sensordata
            mujoco.mj_step2(model, data)
            total += [data.qpos[joint.qpos] for joint in joints]
    return total / steps - springref + empty_rest


def sensed_cargo(truck_model: TruckModel) -> float:
    """The cargo (kg) the truck of ``truck_model`` knows it carries: :func:`mjsusp.design.lqr.estimate_cargo` of its
    :func:`static_deflections` at rest (load sensing)."""
    return estimate_cargo(static_deflections(truck_model), truck_model.truck.vehicle)


@functools.lru_cache(maxsize=32)
def _sensed_cargo(truck_model: TruckModel) -> float:
    """:func:`sensed_cargo`, kept for each model (one a truck, timestep and road, as ``_truck_model`` keeps them):
    every run of a truck senses the same cargo, and each sensing is 0.5 s of steps in Python."""
    return sensed_cargo(truck_model)
