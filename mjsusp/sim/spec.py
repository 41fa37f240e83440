"""What a run is: :class:`RunSpec` with its checks, the bounds on a run's size, and the road a spec asks for.

A generated road is made once for all the runs that ask for it (:func:`generated_road`, cleared by
:func:`mjsusp.sim.prepare.clear_caches`); a road file is read for every run, as it may change between runs.
"""

from __future__ import annotations

import functools
import numbers
import os
import reprlib
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from mjsusp.core import defaults
from mjsusp.core.errors import InputError, is_finite_number, shown
from mjsusp.laws.designs import ControllerDesign, load_design
from mjsusp.model.road import MAX_ROAD_LENGTH, Road, check_road_spec, make_road
from mjsusp.model.vehicle import Vehicle, check_cargo, check_vehicle

MODES = defaults.MODES
DRIVING_ROAD_SLACK = 1.25  # a driving run's generated road: this times speed × duration (its speed may rise)
ROAD_MARGIN = 1.0  # m of road beyond the front wheel's last position
# Bounds on a run's size (each one's reason beside its value in mjsusp.core.defaults, where --help reads them): at
# the bounds a run holds about 1 GB, 0.75 GB of per-step arrays (a constant-speed run's road inputs and control
# offsets, ~150 B a step) and 0.5 GB of trace; a generated road is at most MAX_ROAD_LENGTH (mjsusp.model.road).
MIN_DT, MAX_DT = defaults.MIN_DT, defaults.MAX_DT  # s: the smallest and the largest timestep accepted
MAX_STEP_HALVINGS = defaults.MAX_STEP_HALVINGS  # the most times a run may halve its step
MAX_STEPS = defaults.MAX_STEPS  # physics steps a run may take
MAX_TRACE_ROWS = defaults.MAX_TRACE_ROWS  # rows of a run's trace
MAX_SPEED = defaults.MAX_SPEED  # m/s
#: The fields of a RunSpec that hold a number (or None); a number of numpy's is taken as the same Python number
NUMBER_FIELDS = (
    "cargo", "speed", "duration", "seed", "dt", "log_rate", "engine_torque", "engine_off_at", "step_halvings",
)  # fmt: skip
INITIAL_STATE_SIZE = 8  # the half-car state of eq 6-23


def plain_number(value: Any) -> Any:
    """``value`` as the Python int or float it is, where it is a real number of another type (numpy's ``float64``,
    ``int64``, ``float32``, a 0-d array of one, a Fraction); anything else as it is (a bool stays a bool: it is no
    number here), for the checks to refuse."""
    if isinstance(value, (bool, np.bool_)) or type(value) in (int, float):
        return value
    if isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind in "iuf":
        value = value[()]
    if isinstance(value, numbers.Integral):
        return int(value)
    if isinstance(value, numbers.Real):
        return float(value)
    return value


def brief(value: Any) -> str:
    """``value``'s repr as a one-line message shows it: on one line, a long one shortened (:mod:`reprlib`)."""
    return " ".join(reprlib.repr(value).split())


def described(value: Any) -> str:
    """``value`` as a message shows a value of the wrong kind: its type and :func:`brief` repr (``str 'passive'``)."""
    return f"{type(value).__name__} {brief(value)}"


@dataclass(frozen=True)
class RunSpec:
    """What to simulate.

    Attributes
    ----------
    controller : str or ControllerDesign
        A shipped design's name, a design TOML path, or a design.
    cargo : float
        Cargo the truck carries, kg.
    road : str or Road
        ``rough``, ``custom``, ``iso-A`` … ``iso-H``, a CSV path, or a Road.
    speed : float
        m/s.
    duration : float
        s.
    mode : str
        ``linear``, ``limited`` or ``nonlinear`` (:data:`mjsusp.core.defaults.MODES`).
    vehicle : Vehicle
        The truck.
    seed : int or None
        Seed of a generated road (None: 0).
    dt : float
        Physics timestep, s: the largest the run takes (``step_halvings``).
    log_rate : float
        Rows of the trace per second, Hz.
    initial_state : tuple of 8 floats or None
        The half-car state of eq 6-23 at the start (about static equilibrium); None: at rest.
    engine_torque : float or None
        ``nonlinear`` mode: hold this engine torque (N m, clipped to the engine's map) instead of cruise control.
    engine_off_at : float or None
        ``nonlinear`` mode: the engine gives no torque from this time on, s (None: never).
    step_halvings : int
        Where the run's energy ledger misses its bound at ``dt`` (the Euler step's own error over a tire that
        leaves or strikes the road within a step), run it again at half the step, at most this many times
        (:mod:`mjsusp.sim.step_halving`; 0: the run at ``dt`` whatever its ledger says).
    """

    controller: str | ControllerDesign = defaults.CONTROLLER
    cargo: float = defaults.CARGO
    road: str | Road = defaults.ROAD
    speed: float = defaults.SPEED
    duration: float = defaults.DURATION
    mode: str = defaults.MODE
    vehicle: Vehicle = field(default_factory=Vehicle)
    seed: int | None = defaults.SEED
    dt: float = defaults.DT
    log_rate: float = defaults.LOG_RATE
    initial_state: tuple[float, ...] | None = None
    engine_torque: float | None = None
    engine_off_at: float | None = None
    step_halvings: int = defaults.STEP_HALVINGS

    def __post_init__(self) -> None:
        """Numbers of numpy's (or of another real type) become the Python numbers they are, and an initial state
        given as a list or array a tuple of them, so that the spec, its summary and its key are those of the same
        values given as Python numbers; nothing is refused here (:meth:`check` does that)."""
        for name in NUMBER_FIELDS:
            object.__setattr__(self, name, plain_number(getattr(self, name)))
        state = self.initial_state
        if isinstance(state, np.ndarray) and state.ndim >= 1:
            state = tuple(state.tolist())
        if isinstance(state, (list, tuple)):
            object.__setattr__(self, "initial_state", tuple(plain_number(v) for v in state))

    def check(self) -> None:
        """Raise InputError naming the first bad value."""
        for name in ("speed", "duration", "dt", "log_rate"):
            value = getattr(self, name)
            if not (is_finite_number(value) and value > 0):
                raise InputError(f"{name.replace('_', '-')} must be a positive number, got {brief(value)}")
        if not isinstance(self.controller, (str, os.PathLike, ControllerDesign)):
            raise InputError(
                f"controller must be a design's name, a design TOML path or a ControllerDesign, got "
                f"{described(self.controller)}"
            )
        if not is_finite_number(self.cargo):
            raise InputError(f"cargo must be a finite number of kg, got {brief(self.cargo)}")
        if self.seed is not None and (isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0):
            raise InputError(f"seed must be a non-negative integer or None, got {brief(self.seed)}")
        problem = self._initial_state_problem()
        if problem:
            raise InputError(
                f"initial_state must be None or {INITIAL_STATE_SIZE} finite numbers (the half-car state of eq 6-23), "
                f"{problem}"
            )
        if not isinstance(self.mode, str) or self.mode not in MODES:
            raise InputError(f"mode must be one of {', '.join(MODES)}, got {brief(self.mode)}")
        for name in ("engine_torque", "engine_off_at"):
            value = getattr(self, name)
            if value is None:
                continue
            if self.mode != "nonlinear":
                raise InputError(f"{name.replace('_', '-')} needs mode nonlinear (the truck that drives itself)")
            if not is_finite_number(value) or value < 0:
                raise InputError(f"{name.replace('_', '-')} must be a non-negative number, got {brief(value)}")
        if self.mode == "nonlinear" and self.initial_state is not None:
            raise InputError("initial state is for the linear and limited modes; a nonlinear run starts at rest")
        halvings = self.step_halvings
        if isinstance(halvings, bool) or not isinstance(halvings, int) or not 0 <= halvings <= MAX_STEP_HALVINGS:
            raise InputError(
                f"step-halvings must be an integer from 0 to {MAX_STEP_HALVINGS}, got {brief(self.step_halvings)}"
            )
        if self.dt > MAX_DT:
            raise InputError(f"dt {shown(self.dt)} s is too large (at most {MAX_DT:g} s; 0.5-2 ms is right)")
        if self.dt < MIN_DT:
            raise InputError(f"dt {shown(self.dt)} s is too small (at least {MIN_DT:g} s; 0.5-2 ms is right)")
        if self.speed > MAX_SPEED:
            raise InputError(f"speed {shown(self.speed)} m/s is too high (at most {MAX_SPEED:g} m/s)")
        every = 1.0 / (self.log_rate * self.dt)
        if every < 1 - 1e-9 or abs(every - round(every)) > 1e-6:
            raise InputError(f"log-rate {self.log_rate:g} Hz must divide the physics rate {1 / self.dt:g} Hz")
        if not isinstance(self.vehicle, Vehicle):
            raise InputError(f"vehicle must be a Vehicle, got {type(self.vehicle).__name__}")
        check_vehicle(self.vehicle)  # as a vehicle file's values are: each within its key's physical range
        check_cargo(self.vehicle, self.cargo)
        self._check_size()
        if isinstance(self.road, str):
            check_road_spec(self.road)
        elif not isinstance(self.road, Road):
            raise InputError(f"road must be a road's name, a CSV path or a Road, got {described(self.road)}")

    def _initial_state_problem(self) -> str | None:
        """What is wrong with the initial state (the end of InputError's message), or None."""
        state = self.initial_state
        if state is None:
            return None
        if not isinstance(state, tuple):
            return f"got {described(state)}"
        if len(state) != INITIAL_STATE_SIZE:
            return f"got {len(state)} values"
        for index, value in enumerate(state):
            if not is_finite_number(value):
                return f"got {brief(value)} at index {index}"
        return None

    def _check_size(self) -> None:
        """Raise InputError naming the duration where the run would be too short or too large to hold."""
        duration, steps = shown(self.duration), self.duration / self.dt
        interval = 1.0 / self.log_rate
        if self.nstep < self.log_every:
            raise InputError(
                f"duration {duration} s is too short: less than one row of the trace ({interval:g} s at log-rate "
                f"{self.log_rate:g} Hz)"
            )
        if steps > MAX_STEPS:
            raise InputError(
                f"duration {duration} s is too long at dt {self.dt:g} s: {steps:.3g} physics steps, at most "
                f"{MAX_STEPS:,} (a duration of at most {MAX_STEPS * self.dt:g} s)"
            )
        rows = self.nstep // self.log_every + 1
        if rows > MAX_TRACE_ROWS:
            raise InputError(
                f"duration {duration} s is too long at log-rate {self.log_rate:g} Hz: {rows:,} trace rows, at most "
                f"{MAX_TRACE_ROWS:,} (a duration of at most {(MAX_TRACE_ROWS - 1) * interval:g} s; or a lower log-rate)"
            )
        if isinstance(self.road, str) and not self.road.lower().endswith(".csv"):
            slack = DRIVING_ROAD_SLACK if self.mode == "nonlinear" else 1.0  # as make_road builds it
            length = self.speed * self.duration * slack + self.vehicle.wheelbase + ROAD_MARGIN
            if length > MAX_ROAD_LENGTH:
                longest = (MAX_ROAD_LENGTH - self.vehicle.wheelbase - ROAD_MARGIN) / (self.speed * slack)
                raise InputError(
                    f"duration {duration} s is too long at speed {self.speed:g} m/s: it needs {length / 1e3:.4g} km "
                    f"of road, at most {MAX_ROAD_LENGTH / 1e3:g} km (a duration of at most {longest:.6g} s)"
                )

    @property
    def nstep(self) -> int:
        return int(round(self.duration / self.dt))

    @property
    def log_every(self) -> int:
        return int(round(1.0 / (self.log_rate * self.dt)))

    def design(self) -> ControllerDesign:
        return self.controller if isinstance(self.controller, ControllerDesign) else load_design(self.controller)

    def make_road(self) -> Road:
        if isinstance(self.road, Road):
            return self.road
        length = self.speed * self.duration + self.vehicle.wheelbase + ROAD_MARGIN + preview_reach(self.design())
        if self.road.lower().endswith(".csv"):
            return make_road(self.road, length, self.seed)  # a file may change between runs: read it each time
        if self.mode == "nonlinear":  # a driving truck may run faster than its set speed
            length += (DRIVING_ROAD_SLACK - 1.0) * self.speed * self.duration
        return generated_road(self.road, length, self.seed)


def preview_reach(design: ControllerDesign) -> float:
    """How far ahead of the front axle ``design``'s road sensor reads, m (0 without preview): the road a run needs
    beyond its front wheel's last position."""
    return 0.0 if design.preview is None else design.preview.distance + design.preview.sample


@functools.lru_cache(maxsize=16)
def generated_road(name: str, length: float, seed: int | None) -> Road:
    """A generated road, made once for all the runs that ask for it (roads are deterministic in their seed)."""
    return make_road(name, length, seed)
