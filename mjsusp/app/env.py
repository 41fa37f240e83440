"""The truck as a dm_control task: ``load(task_name, seed=None, **kwargs)`` returns a ``control.Environment``.

The suite's convention (a ``Physics`` subclass with named quantities, a ``Task``, a ``load`` that builds the
``control.Environment``) on the package's own MJCF truck (:class:`mjsusp.model.mjcf.TruckModel`) driving at constant
speed over one of the package's roads (:func:`mjsusp.model.road.make_road`, seeded by ``seed``).

Tasks (``TASKS``)
-----------------
``ride_quality``, ``road_holding``
    The reward of a control step is the instantaneous cost of the half-car LQR weight set of that name,
    cost = |z|² with z = C·x + D·u (:func:`mjsusp.design.lqr.cost_output` on the physical half car of the truck as it is
    loaded): the very integrand the LQR designs minimise. It is mapped to [0, 1] the suite's way,
    ``rewards.tolerance(|z|, bounds=(0, 0), margin=REWARD_MARGIN, sigmoid="gaussian", value_at_margin=0.1)``,
    which is exp(−ln 10·cost/REWARD_MARGIN²): 1 at rest, 0.1 where |z| = REWARD_MARGIN = 3. The deflection
    terms contribute almost nothing (with the thesis's weights 1 mm of tire deflection costs 1.8e-6 against
    1 (m/s²)² of heave acceleration): both costs are mostly the CG's heave and pitch accelerations, and
    ``road_holding``'s larger velocity weights make the hub and heave velocities ~7 % of its passive cost with
    no cargo and ~50 % at 18 t. A step's reward depends on the instant only, so an episode's return grows with
    its number of steps (5000 for 10 s at 2 ms).

Observation (an ``OrderedDict`` of float64 arrays)
--------------------------------------------------
``state`` (8)
    The half-car state of eq 6-23 about static equilibrium (:func:`mjsusp.laws.controller.half_car_state`):
    front suspension deflection m, pitch rate rad/s, front tire deflection m, front hub velocity m/s, rear
    suspension deflection, heave velocity of the CG, rear tire deflection, rear hub velocity.
``accelerations`` (2)
    Heave acceleration of the CG, m/s² (gravity removed), and pitch acceleration, rad/s² (nose-up positive).
``road_preview`` (``len(PREVIEW_DISTANCES)``)
    Road heights ``PREVIEW_DISTANCES`` = 0.5, 1.0, …, 10 m ahead of the front wheel, relative to the road under
    it, m (0.5 m spacing samples the rough road's shortest wavelength, 1 m, at its Nyquist rate; 10 m is
    0.5 s ahead at 20 m/s).

Every sensor reading belongs to the observation's instant: after the last physics step of a control step the
physics runs ``mj_forward`` with the action just applied still held (MuJoCo's accelerations and actuator forces
are otherwise those of the step before).

Action
------
Front and rear active suspension force, N, within ±``FORCE_LIMIT`` (70 kN, the thesis's actuator code), positive
pushing the body up and the axle down: 2 real numbers (a list, a tuple or an array of shape (2,)); a force beyond
the limit (±inf included) is clipped to it before MuJoCo sees it (:func:`suspension_action`; the actuators'
``forcerange`` is the same), so that the force applied is ±``FORCE_LIMIT``. Any other shape, a complex, bool or
text action, and NaN are refused (InputError naming the shape, dtype or value). The tire actuators are not part of
the action: the physics sets them from the road.

Time
----
Physics timestep ``PHYSICS_TIMESTEP`` = 1 ms (docs/design.md, "Timestep");
control timestep ``CONTROL_TIMESTEP`` = 2 ms (500 Hz, 2 physics substeps, the action held over them). The
LQR designs need fast control: on the rough road, empty, at 20 m/s, ``ride_quality_half`` brings the RMS of |z|
from 1.72 (zero action) to 0.95 with 1 ms control, 1.07 with 2 ms, 1.41 with 5 ms, and is worse than zero
action with 10 ms (1.80); ``heavily_road_holding_*`` is unstable when sampled slower than 2 ms.
dm_control 1.0.52's ``control.Environment`` has no per-substep hook (``Task.before_step`` runs once per control
step, so a road input set there would be held over the substeps); the road is the physics' own business here:
:meth:`TruckPhysics.step` sets the tire inputs from the road under the wheels before every physics substep
(kt·z_road + bt·ż_road + static load, :meth:`mjsusp.model.mjcf.TruckModel.set_tire_inputs`): the height at the middle
of the substep and the rate over it, which agrees better with the linear model than the height at its start
(docs/design.md, section 10.5). The model is complete on its own: MuJoCo integrates the suspension
dampers (joint damping) and the tire dampers (the tire actuators' velocity bias) itself, ``implicitfast``.

Episodes
--------
An episode lasts ``episode_length`` s (default 10 s: ``episode_length / control_timestep`` steps, the last one
``LAST`` with discount 1). It starts at static equilibrium over the road under its wheels at the road's start
(body heave and pitch follow the road under the two wheels; the springs keep their static deflections), driving
at ``speed``. No force drives it and none acts along x, so the speed stays constant (to ~1e-6 m of travel over
seconds: the axles swing along x as the body pitches). The road is made once by :func:`load` from ``seed``
(``None`` means 0, as for every road of the package), so every episode of an environment is the same road and
the same episode; another seed is another road. The task's ``random`` (seeded by ``seed``) draws nothing at present.

Tire lift-off is modelled (the tire force is clipped at 0, ``tire_liftoff=True``): with ±70 kN an agent can
lift an empty truck's front wheel (static load ~30 kN), and a tire that pulls the road would be a force it
could exploit.
"""

from __future__ import annotations

import collections
import math
import numbers
from collections.abc import Mapping
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np

from mjsusp.app import gl

gl.choose_backend_for_dm_control()  # before dm_control loads: no GLFW warning on a headless machine

from dm_control import mujoco
from dm_control.mujoco.wrapper import core as wrapper
from dm_control.rl import control
from dm_control.suite import base
from dm_control.utils import rewards
from dm_env import specs

from mjsusp.core.errors import InputError
from mjsusp.design.linear import half_car
from mjsusp.design.lqr import cost_output
from mjsusp.design.weights import weight_set
from mjsusp.laws.controller import half_car_state
from mjsusp.model.mjcf import ACTUATOR_FORCE_LIMIT, TruckModel
from mjsusp.model.road import Road, make_road
from mjsusp.model.vehicle import LoadedTruck, Vehicle, load_vehicle
from mjsusp.sim.prepare import tire_road
from mjsusp.sim.rollout import MAX_DT, MAX_SPEED, MAX_STEPS, MIN_DT, ROAD_MARGIN
from mjsusp.sim.spec import brief, described, plain_number

__all__ = [
    "ACTUATORS", "CONTROL_TIMESTEP", "DEFAULT_EPISODE_LENGTH", "FORCE_LIMIT", "PHYSICS_TIMESTEP", "PREVIEW_DISTANCES",
    "MAX_SEED", "REWARD_MARGIN", "REWARD_VALUE_AT_MARGIN", "TASKS", "EnvOptions", "SuspensionTask", "TruckPhysics",
    "load", "suspension_action",
]  # fmt: skip
TASKS: tuple[str, ...] = ("ride_quality", "road_holding")
PHYSICS_TIMESTEP = 0.001  # s
CONTROL_TIMESTEP = 0.002  # s, 2 physics substeps
DEFAULT_EPISODE_LENGTH = 10.0  # s
FORCE_LIMIT = ACTUATOR_FORCE_LIMIT  # N, |action| bound
PREVIEW_DISTANCES: tuple[float, ...] = tuple(0.5 * k for k in range(1, 21))  # m ahead of the front wheel
#: |z| (the square root of the step's LQR cost) at which the reward is 0.1. At 20 m/s on the rough road, seed
#: 0, zero action: |z| has an RMS of 1.7 and the mean reward is 0.60 (ride_quality) and 0.58 (road_holding)
#: with no cargo, 0.93 and 0.89 at 18 t; the matching half-car LQR design earns 0.78 and 0.63 empty.
REWARD_MARGIN: dict[str, float] = {"ride_quality": 3.0, "road_holding": 3.0}
REWARD_VALUE_AT_MARGIN = 0.1
ACTUATORS = ("actuator_front", "actuator_rear")
MAX_SEED = 2**32 - 1  # the largest seed numpy's RandomState (the task's ``random``) takes
_TIME_TOLERANCE = 1e-9


def suspension_action(action: Any, limit: float) -> np.ndarray:
    """``action`` as the front and rear suspension force, N (float64, shape (2,)), each clipped to ±``limit``.

    Raises
    ------
    InputError
        Naming the shape of an action that is not 2 numbers, the dtype of one that is not real (complex, bool,
        text), or the value of one with a NaN.
    """
    try:
        array = np.asarray(action)
    except (ValueError, TypeError):  # a ragged nesting
        raise InputError(
            f"action must be 2 numbers (front and rear suspension force, N), got {described(action)}"
        ) from None
    if array.shape != (len(ACTUATORS),):
        raise InputError(f"action must be 2 numbers (front and rear suspension force, N), got shape {array.shape}")
    if array.dtype == object and all(
        isinstance(v, numbers.Real) and not isinstance(v, (bool, np.bool_)) for v in array
    ):  # Python ints beyond int64
        array = array.astype(np.float64)
    if array.dtype.kind not in "iuf":
        raise InputError(
            f"action must be real numbers (front and rear suspension force, N), got dtype {array.dtype}: "
            f"{brief(action)}"
        )
    forces = array.astype(np.float64)
    if np.isnan(forces).any():
        raise InputError(f"action must not be NaN (front and rear suspension force, N), got {forces.tolist()}")
    return np.clip(forces, -limit, limit)


class TruckPhysics(mujoco.Physics):
    """The MJCF truck on its road, with its quantities by name and the road input set at every physics step.

    Build it with :meth:`build`. The truck and road behind it travel with :meth:`copy` and pickling.
    """

    _truck_model: TruckModel | None = None  # None while dm_control's constructor runs

    @classmethod
    def build(
        cls,
        truck: LoadedTruck,
        road: Road,
        *,
        timestep: float = PHYSICS_TIMESTEP,
        force_limit: float = FORCE_LIMIT,
        tire_liftoff: bool = True,
    ) -> TruckPhysics:
        """The truck carrying its cargo on ``road`` (:meth:`mjsusp.model.mjcf.TruckModel.build`; timestep s, limit
        N)."""
        truck_model = TruckModel.build(
            truck, road, force_limit=force_limit, tire_liftoff=tire_liftoff, timestep=timestep
        )
        _check_self_contained(truck_model)
        physics = cls.from_model(wrapper.MjModel(truck_model.model))
        physics._attach(truck, road)
        return physics

    def _attach(self, truck: LoadedTruck, road: Road) -> None:
        """Address this physics' own model by name (its truck and road are not in MjData), then forward it."""
        self._truck_model = TruckModel.from_model(self.model.ptr, truck, road)
        self.after_reset()

    def copy(self, share_model: bool = False) -> TruckPhysics:
        """A copy of the physics (state included), with its truck and road."""
        new = super().copy(share_model=share_model)
        new._attach(self._truck_model.truck, self._truck_model.road)
        return new

    def __getstate__(self) -> tuple[Any, LoadedTruck, Road]:
        return super().__getstate__(), self._truck_model.truck, self._truck_model.road

    def __setstate__(self, state: tuple[Any, LoadedTruck, Road]) -> None:
        data, truck, road = state
        super().__setstate__(data)
        self._attach(truck, road)

    # ------------------------------------------------------------------------------------------- stepping

    def step(self, nstep: int = 1) -> None:
        """Advance ``nstep`` physics steps, each with the tire inputs of the road under the wheels over it.

        Then ``mj_forward``, so that every sensor (accelerations, forces included) reads the new instant with
        the current controls held.
        """
        for _ in range(nstep):
            self.set_road_inputs()
            super().step()
        self.set_road_inputs()
        self.forward()

    def after_reset(self) -> None:
        """Forward the reset state with its tire inputs (dm_control's default turns actuation off, tires too)."""
        if self._truck_model is None:
            super().after_reset()
            return
        self.set_road_inputs()
        self.forward()

    def set_road_inputs(self) -> None:
        """Tire inputs for the coming physics step: road height at its middle, road rate over it (m, m/s)."""
        tm, dt = self._truck_model, self.timestep()
        x, v = self.distance_travelled(), self.drive_speed()
        front, rear = tm.wheel_x(np.array([x, x + 0.5 * v * dt, x + v * dt]))
        heights = tm.road_height(np.concatenate([front, rear]))
        z_front, z_rear = heights[:3], heights[3:]
        tm.set_tire_inputs(
            self.data.ptr,
            z_front[1],
            z_rear[1],
            (z_front[2] - z_front[0]) / dt,
            (z_rear[2] - z_rear[0]) / dt,
        )

    def set_suspension_forces(self, forces: Any) -> None:
        """Command the front and rear active suspension forces, N, each clipped to the actuators' force range
        (:func:`suspension_action`: InputError for anything but 2 real numbers, NaN included)."""
        tm = self._truck_model
        actuators = [tm.actuator_front, tm.actuator_rear]
        limited = self.model.actuator_forcelimited[actuators].astype(bool)
        low, high = np.where(limited[:, None], self.model.actuator_forcerange[actuators], [-np.inf, np.inf]).T
        self.data.ctrl[actuators] = np.clip(suspension_action(forces, np.inf), low, high)  # ctrl is force: gear 1

    # ---------------------------------------------------------------------------------- named quantities

    @property
    def truck_model(self) -> TruckModel:
        """The model's addresses, truck and road (:class:`mjsusp.model.mjcf.TruckModel`)."""
        return self._truck_model

    @property
    def truck(self) -> LoadedTruck:
        """The truck with its cargo."""
        return self._truck_model.truck

    def sensor(self, name: str) -> np.ndarray:
        """The named sensor's reading (a copy)."""
        return self._truck_model.sensor(self.data.ptr, name).copy()

    def distance_travelled(self) -> float:
        """Distance the CG has travelled from its start, m."""
        return float(self.data.qpos[self._truck_model.drive.qpos])

    def drive_speed(self) -> float:
        """Forward speed, m/s."""
        return float(self.data.qvel[self._truck_model.drive.qvel])

    def road_under_wheels(self) -> tuple[float, float]:
        """Road height under the front and rear wheel, m."""
        front, rear = self._truck_model.road_height(self._truck_model.wheel_x(self.distance_travelled()))
        return float(front), float(rear)

    def half_car_state(self) -> np.ndarray:
        """The half-car state of eq 6-23 about static equilibrium (8; m, rad/s, m/s)."""
        z_front, z_rear = self.road_under_wheels()
        return half_car_state(self._truck_model, self.data.sensordata, z_front, z_rear)

    def accelerations(self) -> np.ndarray:
        """Heave acceleration of the CG (m/s², gravity removed) and pitch acceleration (rad/s², nose-up)."""
        sensordata, sensors = self.data.sensordata, self._truck_model.sensors
        heave = sensordata[sensors["chassis_linacc"].start + 2] + self.model.opt.gravity[2]  # framelinacc has −g
        pitch = -sensordata[sensors["chassis_angacc"].start + 1]  # pitch turns about −y
        return np.array([heave, pitch])

    def road_preview(self, distances: tuple[float, ...] = PREVIEW_DISTANCES) -> np.ndarray:
        """Road heights ``distances`` m ahead of the front wheel, relative to the road under it, m."""
        front, _ = self._truck_model.wheel_x(self.distance_travelled())
        heights = self._truck_model.road_height(front + np.concatenate([[0.0], distances]))
        return heights[1:] - heights[0]

    def tire_forces(self) -> np.ndarray:
        """Front and rear normal force of the tire on the road, static load included, N (0 when lifted off)."""
        return np.array([self.sensor("tire_front_force")[0], self.sensor("tire_rear_force")[0]])

    def suspension_forces(self) -> np.ndarray:
        """Front and rear active suspension force applied (the action clipped to the force range), N."""
        return np.array([self.sensor("actuator_front_force")[0], self.sensor("actuator_rear_force")[0]])

    def suspension_deflections(self) -> np.ndarray:
        """Front and rear suspension deflection about static equilibrium, sprung − unsprung, m."""
        return np.array([self.sensor("suspension_front_pos")[0], self.sensor("suspension_rear_pos")[0]])


def _check_self_contained(truck_model: TruckModel) -> None:
    """Refuse a model that leaves its suspension or tire dampers to a controller: the environment sets none."""
    model = truck_model.model
    axles = (
        (truck_model.suspension_front, truck_model.tire_front),
        (truck_model.suspension_rear, truck_model.tire_rear),
    )
    for joint, tire in axles:
        if not (model.dof_damping[joint.qvel] > 0.0 and model.actuator_biasprm[tire, 2] < 0.0):
            raise RuntimeError(
                "the truck model leaves its dampers to the controller (no joint damping or tire velocity bias); "
                "the environment needs MuJoCo to apply them"
            )


class SuspensionTask(base.Task):
    """Keep the LQR cost of a weight set low over the road: reward exp(−ln 10·|C·x + D·u|²/margin²) a step.

    Parameters
    ----------
    weights_name : str
        A half-car weight set (:mod:`mjsusp.design.weights`), also the task's name.
    speed : float
        Forward speed at the episode's start, m/s.
    reward_margin : float
        |z| at which the reward is 0.1 (units of √cost).
    preview_distances : tuple of float
        Distances of the road preview ahead of the front wheel, m.
    force_limit : float
        Action bound, N.
    random : numpy.random.RandomState, int or None
        The task's randomness (the suite's convention; nothing is drawn from it at present).
    """

    def __init__(
        self,
        weights_name: str,
        speed: float,
        *,
        reward_margin: float,
        preview_distances: tuple[float, ...] = PREVIEW_DISTANCES,
        force_limit: float = FORCE_LIMIT,
        random: np.random.RandomState | int | None = None,
    ) -> None:
        self._weights = weight_set("half", weights_name)
        self._speed = float(speed)
        self._margin = float(reward_margin)
        self._preview = tuple(float(d) for d in preview_distances)
        self._force_limit = float(force_limit)
        self._cost_output: tuple[LoadedTruck, np.ndarray, np.ndarray] | None = None
        super().__init__(random=random)

    @property
    def weights_name(self) -> str:
        return self._weights.name

    def cost_matrices(self, truck: LoadedTruck) -> tuple[np.ndarray, np.ndarray]:
        """C and D of the cost output z = C·x + D·u of the task's weights on ``truck``'s physical half car."""
        if self._cost_output is None or self._cost_output[0] != truck:
            c_matrix, d_matrix = cost_output(half_car(truck, "physical"), self._weights)
            self._cost_output = (truck, c_matrix, d_matrix)
        return self._cost_output[1], self._cost_output[2]

    def initialize_episode(self, physics: TruckPhysics) -> None:
        """Static equilibrium over the road's start, driving at the task's speed, no suspension force."""
        z_front, z_rear = physics.road_under_wheels()
        physics.truck_model.set_initial_state(physics.data, z_front, z_rear, self._speed)
        super().initialize_episode(physics)

    def action_spec(self, physics: TruckPhysics) -> specs.BoundedArray:
        """Front and rear suspension force, N, within ±force limit (named by their actuators)."""
        bound = np.full(len(ACTUATORS), self._force_limit)
        return specs.BoundedArray((len(ACTUATORS),), np.float64, -bound, bound, name="\t".join(ACTUATORS))

    def before_step(self, action: Any, physics: TruckPhysics) -> None:
        """Command the suspension forces, each clipped to ±the force limit (:func:`suspension_action`; the tire
        inputs are the physics' own)."""
        physics.set_suspension_forces(suspension_action(action, self._force_limit))

    def get_observation(self, physics: TruckPhysics) -> collections.OrderedDict[str, np.ndarray]:
        """``state`` (8), ``accelerations`` (2) and ``road_preview`` (see the module's docstring)."""
        observation = collections.OrderedDict()
        observation["state"] = physics.half_car_state()
        observation["accelerations"] = physics.accelerations()
        observation["road_preview"] = physics.road_preview(self._preview)
        return observation

    def instantaneous_cost(self, physics: TruckPhysics) -> float:
        """|C·x + D·u|² at the current instant, u the suspension forces applied."""
        c_matrix, d_matrix = self.cost_matrices(physics.truck)
        z = c_matrix @ physics.half_car_state() + d_matrix @ physics.suspension_forces()
        return float(z @ z)

    def get_reward(self, physics: TruckPhysics) -> float:
        """The step's reward in [0, 1]: 1 at rest, ``REWARD_VALUE_AT_MARGIN`` where |z| = margin."""
        magnitude = math.sqrt(self.instantaneous_cost(physics))
        return float(
            rewards.tolerance(
                magnitude,
                bounds=(0.0, 0.0),
                margin=self._margin,
                sigmoid="gaussian",
                value_at_margin=REWARD_VALUE_AT_MARGIN,
            )
        )


@dataclass(frozen=True)
class EnvOptions:
    """The options of :func:`load` (keyword arguments), checked by :meth:`check`.

    Attributes
    ----------
    cargo : float
        Cargo mass, kg.
    road : str or Road
        A registered road's name (:data:`mjsusp.model.road_registry.ROADS`: ``rough``, ``iso-C``, …), a CSV path
        (:func:`mjsusp.model.road.make_road`), or a Road.
    speed : float
        m/s.
    episode_length : float
        s; a whole number of control steps.
    control_timestep, physics_timestep : float
        s; the control timestep a whole number of physics timesteps.
    tire_liftoff : bool
        Whether the tire force is clipped at 0.
    vehicle : Vehicle, str, Path or None
        The truck, or a vehicle TOML file; the thesis's by default.
    reward_margin : float or None
        |z| at which the reward is 0.1; the task's ``REWARD_MARGIN`` by default.
    environment_kwargs : mapping or None
        More keyword arguments of ``control.Environment`` (e.g. ``flat_observation``).
    """

    cargo: float = 0.0
    road: str | Road = "rough"
    speed: float = 20.0
    episode_length: float = DEFAULT_EPISODE_LENGTH
    control_timestep: float = CONTROL_TIMESTEP
    physics_timestep: float = PHYSICS_TIMESTEP
    tire_liftoff: bool = True
    vehicle: Vehicle | str | Path | None = None
    reward_margin: float | None = None
    environment_kwargs: Mapping[str, Any] | None = None

    def __post_init__(self) -> None:
        """Numbers of numpy's become the Python numbers they are (``np.float64``, ``np.int64``), and numpy's bool
        a bool; nothing is refused here (:meth:`check` does that)."""
        for name in ("cargo", "speed", "episode_length", "control_timestep", "physics_timestep", "reward_margin"):
            object.__setattr__(self, name, plain_number(getattr(self, name)))
        if isinstance(self.tire_liftoff, np.bool_):
            object.__setattr__(self, "tire_liftoff", bool(self.tire_liftoff))

    @classmethod
    def from_kwargs(cls, kwargs: Mapping[str, Any]) -> EnvOptions:
        """Options from :func:`load`'s keyword arguments; ValueError naming an unknown one."""
        known = [f.name for f in fields(cls)]
        for name in kwargs:
            if name not in known:
                raise InputError(f"unknown option {name!r}; options: {', '.join(known)}")
        options = cls(**kwargs)
        options.check()
        return options

    def check(self) -> None:
        """Raise ValueError naming the first bad value."""
        for name in ("cargo", "speed", "episode_length", "control_timestep", "physics_timestep", "reward_margin"):
            value = getattr(self, name)
            if name == "reward_margin" and value is None:
                continue
            number_ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
            if not number_ok or value < 0 or (value == 0 and name != "cargo"):
                kind = "a number ≥ 0" if name == "cargo" else "a positive number"
                raise InputError(f"{name} must be {kind}, got {brief(value)}")
        if self.physics_timestep > MAX_DT:
            raise InputError(f"physics_timestep {self.physics_timestep:g} s is too large (at most {MAX_DT:g} s)")
        if self.physics_timestep < MIN_DT:
            raise InputError(f"physics_timestep {self.physics_timestep:g} s is too small (at least {MIN_DT:g} s)")
        if self.speed > MAX_SPEED:
            raise InputError(f"speed {self.speed:g} m/s is too high (at most {MAX_SPEED:g} m/s)")
        if self.episode_length / self.physics_timestep > MAX_STEPS:
            raise InputError(
                f"episode_length {self.episode_length:g} s is too long at physics_timestep {self.physics_timestep:g}"
                f" s: at most {MAX_STEPS:,} physics steps"
            )
        substeps = self.control_timestep / self.physics_timestep
        if substeps < 1 - _TIME_TOLERANCE or abs(substeps - round(substeps)) > 1e-6:
            raise InputError(
                f"control_timestep {self.control_timestep:g} s must be a whole number of physics timesteps "
                f"({self.physics_timestep:g} s)"
            )
        steps = self.episode_length / self.control_timestep
        if steps < 1 - _TIME_TOLERANCE or abs(steps - round(steps)) > 1e-6:
            raise InputError(
                f"episode_length {self.episode_length:g} s must be a whole number of control steps "
                f"({self.control_timestep:g} s)"
            )
        if not isinstance(self.tire_liftoff, bool):
            raise InputError(f"tire_liftoff must be true or false, got {brief(self.tire_liftoff)}")
        if not isinstance(self.road, (str, Path, Road)):
            raise InputError(f"road must be a road name, a .csv path or a Road, got {described(self.road)}")
        if self.vehicle is not None and not isinstance(self.vehicle, (Vehicle, str, Path)):
            raise InputError(f"vehicle must be a Vehicle or a vehicle TOML path, got {described(self.vehicle)}")
        if self.environment_kwargs is not None:
            if not isinstance(self.environment_kwargs, Mapping):
                raise InputError(f"environment_kwargs must be a dict, got {described(self.environment_kwargs)}")
            for name in ("time_limit", "control_timestep", "n_sub_steps"):
                if name in self.environment_kwargs:
                    option = "episode_length" if name == "time_limit" else "control_timestep"
                    raise InputError(f"environment_kwargs may not set {name}; use the option {option}")

    @property
    def n_sub_steps(self) -> int:
        """Physics steps per control step."""
        return int(round(self.control_timestep / self.physics_timestep))

    @property
    def n_steps(self) -> int:
        """Control steps per episode."""
        return int(round(self.episode_length / self.control_timestep))

    def make_vehicle(self) -> Vehicle:
        if isinstance(self.vehicle, Vehicle):
            return self.vehicle
        return load_vehicle(self.vehicle)

    def make_road(self, wheelbase: float, seed: int | None) -> Road:
        """The road: long enough for the episode, the wheelbase and the preview (m)."""
        length = self.speed * self.episode_length + wheelbase + max(PREVIEW_DISTANCES) + ROAD_MARGIN
        road = self.road if isinstance(self.road, Road) else make_road(self.road, length, seed)
        if road.length + 1e-9 < length:
            raise InputError(f"road {road.name} is {road.length:g} m long, the episode needs {length:g} m")
        return road


def load(task_name: str, seed: int | None = None, **kwargs: Any) -> control.Environment:
    """The truck's task ``task_name`` as a dm_control ``control.Environment``.

    Parameters
    ----------
    task_name : str
        One of ``TASKS``: ``ride_quality`` or ``road_holding``.
    seed : int or None
        Seed of the road and of the task's ``random``, 0 … ``MAX_SEED`` (2**32 − 1, what numpy's RandomState
        takes; a numpy integer too); ``None`` means 0 for the road (as everywhere in the package).
    **kwargs
        :class:`EnvOptions`: ``cargo`` (kg, 0), ``road`` ("rough"), ``speed`` (m/s, 20), ``episode_length`` (s, 10),
        ``control_timestep`` (s, 0.002), ``physics_timestep`` (s, 0.001), ``tire_liftoff`` (True), ``vehicle``,
        ``reward_margin``, ``environment_kwargs``.

    Raises
    ------
    InputError
        An unknown task (the message lists the tasks), an unknown option, or a bad value (named).
    """
    if not isinstance(task_name, str) or task_name not in TASKS:
        raise InputError(f"unknown task {brief(task_name)}; tasks: {', '.join(TASKS)}")
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0):
        raise InputError(f"seed must be a non-negative integer or None, got {brief(seed)}")
    if seed is not None and seed > MAX_SEED:
        raise InputError(
            f"seed {int(seed)} is too large: at most {MAX_SEED} (2**32 - 1, what numpy's RandomState takes)"
        )
    seed = None if seed is None else int(seed)
    options = EnvOptions.from_kwargs(kwargs)
    truck = options.make_vehicle().loaded(options.cargo)
    road = tire_road(truck, options.make_road(truck.wheelbase, seed))  # as a run's tires see it
    physics = TruckPhysics.build(
        truck, road, timestep=options.physics_timestep, force_limit=FORCE_LIMIT, tire_liftoff=options.tire_liftoff
    )
    task = SuspensionTask(
        task_name,
        options.speed,
        reward_margin=options.reward_margin if options.reward_margin is not None else REWARD_MARGIN[task_name],
        random=seed,
    )
    # the limit half a step short of the last step: dm_control ends the episode when step count ≥ limit
    time_limit = (options.n_steps - 0.5) * options.control_timestep
    return control.Environment(
        physics,
        task,
        time_limit=time_limit,
        n_sub_steps=options.n_sub_steps,
        **dict(options.environment_kwargs or {}),
    )
