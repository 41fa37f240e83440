"""The truck: its parameters (thesis Table 1.2), the vehicle TOML file, and the truck loaded with cargo.

The loaded truck follows the thesis's Appendix A. The cargo is a uniform block of the bed's length ``d`` and
height ``h`` whose centre of gravity lies ``X1`` ahead of the rear axle. Its own pitch inertia
``Mc·(d² + h²)/12`` is never written in the thesis, but Appendix A's inertia column needs it (without it
J(18 000 kg) would be 26 269 kg m², not the printed 55 699 kg m²).
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from mjsusp.core.errors import InputError, shown
from mjsusp.core.files import read_input_text

GRAVITY = 9.81  # m/s^2, as in Appendix A
HORSEPOWER = 745.69987158227022  # W, mechanical horsepower

#: Half-width of the band of the dynamic index within which Appendix A's status column calls the truck
#: "Decoupled" (DI 0.9926…1.0078 decoupled, 0.9845 and 1.0150 coupled).
THESIS_COUPLING_BAND = 0.01
#: Half-width of eq 2-1's band (Krtolica and Hrovat: 0.8·Ms·a·b < J < 1.2·Ms·a·b), the literature's criterion.
EQ_2_1_COUPLING_BAND = 0.20


NON_NEGATIVE = {"non_negative": True}  # field metadata: 0 is a valid value
#: A vehicle file's values lie within this factor of the thesis truck's, either way (1/1000 to 1000 times):
#: room for any road vehicle, from a car to a mining truck, while no value can overflow the LQR's matrices or
#: MuJoCo's model (a sprung mass of 1e300 kg would).
VEHICLE_RANGE = 1000.0


@dataclass(frozen=True)
class BodyParameters:
    """The sprung body without cargo."""

    sprung_mass: float = 7257.4  # kg
    pitch_inertia: float = 20010.63  # kg m^2, about the empty truck's CG
    cg_to_front: float = 2.31  # m, a0
    cg_to_rear: float = 1.42  # m, b0
    # m, Table 1.2's AC = BD: the CG's height above the hubs, used by the complex model (mode="nonlinear") only;
    # 0 puts the pitch axis at the hubs' height, as the linear models have it
    cg_above_hubs: float = field(default=0.6, metadata=NON_NEGATIVE)


@dataclass(frozen=True)
class AxleParameters:
    """One axle's suspension unit, unsprung mass and tire (the half-car lumps left and right)."""

    unsprung_mass: float  # kg
    suspension_stiffness: float  # N/m
    suspension_damping: float  # N s/m
    tire_stiffness: float  # N/m
    tire_damping: float  # N s/m
    wheel_inertia: float  # kg m^2
    wheel_radius: float  # m


FRONT_AXLE = AxleParameters(276.29, 490000.0, 10000.0, 1680000.0, 1500.0, 10.0, 0.413)
REAR_AXLE = AxleParameters(449.45, 1580000.0, 21800.0, 3360000.0, 2000.0, 18.76, 0.413)


@dataclass(frozen=True)
class CargoParameters:
    """The cargo bed and the cargo block it carries."""

    bed_length: float = 3.9  # m, d
    bed_height: float = 2.1  # m, h
    cg_from_rear_axle: float = 0.32  # m, X1
    max_mass: float = 18000.0  # kg


# The complex model of chapter 4 (``mode="nonlinear"``). Where the thesis gives no number the default is chosen
# and says so; each is a key of the vehicle file.


@dataclass(frozen=True)
class TireParameters:
    """Longitudinal tire forces: slip friction (eqs 4-8, 4-9, Appendix N) and rolling resistance (eq 4-7).

    Both axles share them (Table 1.2 gives μ = 0.7 and k_max = 0.3 for front and rear alike). The thesis gives
    neither Appendix N's low-speed threshold nor eq 4-7's constants or the tire pressure: the defaults are
    chosen. ``slip_speed_min`` is Appendix N's ``vmin``: below it the slip ratio divides by it instead of the
    speed. The rolling constants give a coefficient F_roll/F_z of 0.0060 at 50 kN and 0.0080 at 200 kN
    (an axle's load, empty front to loaded rear) at 758 kPa (110 psi), typical of truck tires.
    """

    friction_coefficient: float = 0.7  # μ, Table 1.2
    slip_saturation: float = 0.3  # k_max, Table 1.2
    slip_speed_min: float = 1.0  # m/s, Appendix N's vmin (chosen)
    pressure: float = 758_423.0  # Pa, 110 psi (chosen)
    rolling_c1: float = field(default=0.0, metadata=NON_NEGATIVE)  # N
    rolling_c2: float = field(default=0.004, metadata=NON_NEGATIVE)  # –, times F_z
    rolling_c3: float = field(default=1000.0, metadata=NON_NEGATIVE)  # Pa, times F_z/P
    rolling_c4: float = field(default=0.01, metadata=NON_NEGATIVE)  # Pa/N, times F_z²/P


@dataclass(frozen=True)
class EngineParameters:
    """Full-load torque against engine speed, linear between the points (Figure 4.5's International DT 530).

    Figure 4.5 is not in the text; the thesis gives its peak torque (1288 N m) and power (310 hp). The default
    map has them: 1288 N m from 1200 to 1400 rpm, 310 hp (231 kW) at 2100 rpm, the governor cutting the torque
    to 0 at 2500 rpm. Below the first speed the first torque holds (a torque converter lets the engine pull
    from rest); above the last there is none.
    """

    speeds: tuple[float, ...] = (600.0, 800.0, 1000.0, 1200.0, 1400.0, 1600.0, 1800.0, 2000.0, 2100.0, 2300.0, 2500.0)
    torques: tuple[float, ...] = field(
        default=(700.0, 950.0, 1150.0, 1288.0, 1288.0, 1260.0, 1190.0, 1100.0, 1052.0, 850.0, 0.0),
        metadata=NON_NEGATIVE,
    )  # N m

    def __post_init__(self) -> None:
        if len(self.speeds) != len(self.torques) or len(self.speeds) < 2:
            raise InputError("engine.speeds and engine.torques must be lists of one length, at least 2")
        if any(b <= a for a, b in zip(self.speeds, self.speeds[1:])):
            raise InputError(f"engine.speeds must increase strictly, got {list(self.speeds)!r}")

    @property
    def peak_torque(self) -> float:
        """N m."""
        return max(self.torques)

    @property
    def peak_power(self) -> float:
        """W, at the map's points."""
        return max(t * n * math.pi / 30.0 for n, t in zip(self.speeds, self.torques))


@dataclass(frozen=True)
class DrivelineParameters:
    """Gearbox and final drive (eq 4-6: T_w = r_G·r_FD·T_e), driving the rear wheels.

    The thesis gives no ratios. The defaults are a six-speed automatic of the kind the International 4700
    carries (3.49 … 0.65) with a 4.33 final drive: 1301 rpm in sixth at 20 m/s. It shifts one gear at a
    time, instantly, at most once every ``shift_interval`` s (``mjsusp.model.driving.shifted_gear``): up above
    ``upshift_speed``, or early when the next gear stays above ``downshift_speed`` and gives the torque asked
    with at most ``light_load_share`` of its full-load torque; down below ``downshift_speed``, or when the
    engine cannot give the torque asked (kick-down). The shift logic sees the torque asked through a
    first-order low-pass of ``demand_time_constant`` s, so that the cruise controller's short answers to a
    bump do not shift gears. The driveline's inertia and losses are not modelled: the engine's work is the
    work done on the wheels.
    """

    gear_ratios: tuple[float, ...] = (3.49, 1.86, 1.41, 1.0, 0.75, 0.65)
    final_drive: float = 4.33
    upshift_speed: float = 2200.0  # rpm
    downshift_speed: float = 1100.0  # rpm
    light_load_share: float = 0.7  # upshift early when the torque asked is below this share of the next gear's
    shift_interval: float = 1.0  # s
    demand_time_constant: float = 1.0  # s, low-pass of the torque asked that the shift logic sees

    def __post_init__(self) -> None:
        if not self.gear_ratios:
            raise InputError("driveline.gear_ratios must list at least one ratio")
        if any(b >= a for a, b in zip(self.gear_ratios, self.gear_ratios[1:])):
            raise InputError(f"driveline.gear_ratios must decrease from first gear, got {list(self.gear_ratios)!r}")
        if self.light_load_share > 1.0:
            raise InputError(f"driveline.light_load_share must be at most 1, got {self.light_load_share!r}")
        if self.downshift_speed >= self.upshift_speed:
            raise InputError(
                f"driveline.downshift_speed ({self.downshift_speed:g} rpm) must be below upshift_speed "
                f"({self.upshift_speed:g} rpm)"
            )


@dataclass(frozen=True)
class CruiseParameters:
    """The PD cruise controller of Figure 4.6: engine torque = kp·e + kd·ė, e = v_set − v, within [0, map].

    The thesis gives no gains (chosen): on a flat road at 20 m/s the steady error is about 0.04 m/s.
    """

    proportional_gain: float = 5000.0  # N m per m/s
    derivative_gain: float = field(default=1000.0, metadata=NON_NEGATIVE)  # N m per m/s²


@dataclass(frozen=True)
class AeroParameters:
    """Aerodynamic drag, eq 4-5: F_D = ½·C_D·A·ρ·v², along the body's x axis at the CG (no wind)."""

    drag_coefficient: float = 0.8  # Table 1.2
    frontal_area: float = 5.2  # m², Table 1.2
    air_density: float = 1.204  # kg/m³, dry air at 20 °C and 101.325 kPa (chosen)


@dataclass(frozen=True)
class BushingParameters:
    """Suspension springs that stiffen into bushings beyond a travel limit (Figure 7.9).

    Past ``travel_*`` (m, either way from static equilibrium) the bushing adds ``stiffness_*`` (N/m) to the
    spring's own. Neither is given by the thesis (chosen): ±0.1 m of travel, bushings ten times the springs.
    """

    travel_front: float = 0.1  # m
    travel_rear: float = 0.1  # m
    stiffness_front: float = 4.9e6  # N/m
    stiffness_rear: float = 1.58e7  # N/m


@dataclass(frozen=True)
class ActuatorParameters:
    """The active suspension's energy supply: how much it draws for the work the actuators do, and how much of
    the work they absorb it gets back (``mjsusp.sim.ledger``; the MuJoCo truck's forces do not depend on it).

    Per physics step and actuator, with P the actuator's mechanical power (force × suspension velocity), the
    supply gives max(P, 0)/η_m and takes back η_g·max(−P, 0): η_m is ``motoring_efficiency``, from the supply
    to the actuator's work, and η_g ``regenerating_efficiency``, from the work the actuator absorbs back into
    the supply. 1 and 1 is an ideal supply: it draws the actuators' net work. η_g = 0 regenerates nothing.

    The defaults are chosen (the thesis gives none) for an electro-hydraulic or electromagnetic truck actuator,
    which at a suspension's stroke speeds works mostly below its peak efficiency:

    * η_m = 0.7. A linear electromagnetic actuator for active suspension measured at most 80 % output
      efficiency in its active mode, 87.5 % in its finite-element model (Shock and Vibration 2020, article
      2572534); an electro-hydraulic unit adds the losses of its pump and valves. 0.7 lies below that peak.
    * η_g = 0.4. Regenerative shock absorbers return 18-27 % (a hydraulic one at 0.08-0.13 m/s: Wang et al.,
      ICAC 2014, Cranfield), 26 % (the electromagnetic actuator above, in its generating mode) and over 60 %
      (one with a mechanical motion rectifier, at high frequency on the bench: Li, Zuo, Kuang and Luhrs, Smart
      Materials and Structures 22, 025008, 2013). 0.4 lies within that range.
    """

    motoring_efficiency: float = field(default=0.7, metadata={"at_most": 1.0})  # η_m, in (0, 1]
    regenerating_efficiency: float = field(default=0.4, metadata={"non_negative": True, "at_most": 1.0})  # η_g

    def __post_init__(self) -> None:
        for item in dataclasses.fields(self):  # a share: not beyond 1 (ideal); the motoring one above 0
            non_negative, at_most = bool(item.metadata.get("non_negative")), item.metadata["at_most"]
            _checked_number(f"actuator.{item.name}", getattr(self, item.name), non_negative, at_most=at_most)

    def drawn(self, positive_work: Any, negative_work: Any) -> Any:
        """Energy drawn from the supply (J; net: what it gives less what it gets back) for the actuators'
        ``positive_work`` (Σ max(P, 0)·dt) and ``negative_work`` (Σ max(−P, 0)·dt, ≥ 0); numbers or arrays."""
        return positive_work / self.motoring_efficiency - self.regenerated(negative_work)

    def regenerated(self, negative_work: Any) -> Any:
        """Energy the supply gets back (J) of ``negative_work`` (Σ max(−P, 0)·dt, ≥ 0) the actuators absorbed."""
        return self.regenerating_efficiency * negative_work


@dataclass(frozen=True)
class Vehicle:
    """A pitch-plane truck; the defaults are the thesis's International 4700 (Table 1.2).

    ``tire``, ``engine``, ``driveline``, ``cruise``, ``aero`` and ``bushings`` belong to the complex model of
    chapter 4 (``mode="nonlinear"``); the linear models use the others only. ``actuator`` is the active
    suspension's energy supply, which only the energy ledgers read (every mode).
    """

    body: BodyParameters = field(default_factory=BodyParameters)
    front: AxleParameters = FRONT_AXLE
    rear: AxleParameters = REAR_AXLE
    cargo: CargoParameters = field(default_factory=CargoParameters)
    tire: TireParameters = field(default_factory=TireParameters)
    engine: EngineParameters = field(default_factory=EngineParameters)
    driveline: DrivelineParameters = field(default_factory=DrivelineParameters)
    cruise: CruiseParameters = field(default_factory=CruiseParameters)
    aero: AeroParameters = field(default_factory=AeroParameters)
    bushings: BushingParameters = field(default_factory=BushingParameters)
    actuator: ActuatorParameters = field(default_factory=ActuatorParameters)

    @property
    def wheelbase(self) -> float:
        """Distance between the axles, m."""
        return self.body.cg_to_front + self.body.cg_to_rear

    def loaded(self, cargo_mass: float, coupling_band: float = EQ_2_1_COUPLING_BAND) -> LoadedTruck:
        """The truck carrying ``cargo_mass`` kg (Appendix A).

        Parameters
        ----------
        cargo_mass : float
            Cargo mass, kg, between 0 and ``cargo.max_mass``.
        coupling_band : float
            Half-width of the band around DI = 1 within which front and rear count as decoupled. The default
            is eq 2-1's ±20 %; Appendix A's status column uses ±1 % (``THESIS_COUPLING_BAND``).
        """
        check_cargo(self, cargo_mass)
        if not (0.0 < coupling_band < 1.0):
            raise InputError(f"coupling band must lie in (0, 1), got {coupling_band!r}")
        body, cargo = self.body, self.cargo
        m0, mc = body.sprung_mass, float(cargo_mass)
        total = m0 + mc
        x_cg = (m0 * body.cg_to_rear + mc * cargo.cg_from_rear_axle) / total  # from the rear axle
        inertia = (
            body.pitch_inertia
            + m0 * (body.cg_to_rear - x_cg) ** 2
            + mc * (x_cg - cargo.cg_from_rear_axle) ** 2
            + mc * (cargo.bed_length**2 + cargo.bed_height**2) / 12.0
        )
        return LoadedTruck(
            vehicle=self,
            cargo_mass=mc,
            sprung_mass=total,
            pitch_inertia=inertia,
            cg_to_front=self.wheelbase - x_cg,
            cg_to_rear=x_cg,
            coupling_band=coupling_band,
        )


@dataclass(frozen=True)
class LoadedTruck:
    """The truck with its cargo: the quantities of Appendix A.

    ``cg_to_front`` (a) and ``cg_to_rear`` (b) are measured from the loaded truck's CG; b is Appendix A's xG.
    """

    vehicle: Vehicle
    cargo_mass: float  # kg
    sprung_mass: float  # kg, Ms = M0 + Mc
    pitch_inertia: float  # kg m^2, J about the loaded CG
    cg_to_front: float  # m, a
    cg_to_rear: float  # m, b = xG
    coupling_band: float = EQ_2_1_COUPLING_BAND

    @property
    def front(self) -> AxleParameters:
        return self.vehicle.front

    @property
    def rear(self) -> AxleParameters:
        return self.vehicle.rear

    @property
    def wheelbase(self) -> float:
        """m."""
        return self.cg_to_front + self.cg_to_rear

    @property
    def sprung_mass_front(self) -> float:
        """Share of the sprung mass on the front axle, Msf = Ms·b/l, kg (eq 5-35)."""
        return self.sprung_mass * self.cg_to_rear / self.wheelbase

    @property
    def sprung_mass_rear(self) -> float:
        """Share of the sprung mass on the rear axle, Msr = Ms·a/l, kg (eq 5-34)."""
        return self.sprung_mass * self.cg_to_front / self.wheelbase

    @property
    def radius_of_gyration(self) -> float:
        """k = sqrt(J/Ms), m."""
        return math.sqrt(self.pitch_inertia / self.sprung_mass)

    @property
    def dynamic_index(self) -> float:
        """DI = k²/(a·b) (Gillespie); 1 means front and rear heave independently."""
        return self.radius_of_gyration**2 / (self.cg_to_front * self.cg_to_rear)

    @property
    def decoupled(self) -> bool:
        """Whether |DI − 1| lies within the coupling band."""
        return abs(self.dynamic_index - 1.0) <= self.coupling_band

    @property
    def status(self) -> str:
        """ "Decoupled" or "Coupled", as Appendix A's status column."""
        return "Decoupled" if self.decoupled else "Coupled"

    @property
    def static_axle_loads(self) -> tuple[float, float]:
        """Static normal force of the road on the front and rear tires, N (sprung share + unsprung mass)."""
        return (
            (self.sprung_mass_front + self.front.unsprung_mass) * GRAVITY,
            (self.sprung_mass_rear + self.rear.unsprung_mass) * GRAVITY,
        )

    def as_dict(self) -> dict[str, Any]:
        """The loaded truck's figures, SI units, for JSON."""
        return {
            "cargo": self.cargo_mass,
            "sprung_mass": self.sprung_mass,
            "sprung_weight": self.sprung_mass * GRAVITY,
            "pitch_inertia": self.pitch_inertia,
            "cg_to_front": self.cg_to_front,
            "cg_to_rear": self.cg_to_rear,
            "sprung_mass_front": self.sprung_mass_front,
            "sprung_mass_rear": self.sprung_mass_rear,
            "unsprung_mass_front": self.front.unsprung_mass,
            "unsprung_mass_rear": self.rear.unsprung_mass,
            "radius_of_gyration": self.radius_of_gyration,
            "dynamic_index": self.dynamic_index,
            "coupling_band": self.coupling_band,
            "status": self.status,
            "static_axle_load_front": self.static_axle_loads[0],
            "static_axle_load_rear": self.static_axle_loads[1],
        }


def check_cargo(vehicle: Vehicle, cargo_mass: float) -> None:
    """Raise ValueError unless 0 ≤ cargo_mass ≤ the vehicle's maximum cargo."""
    if not isinstance(cargo_mass, (int, float)) or not math.isfinite(cargo_mass):
        raise InputError(f"cargo mass must be a finite number of kg, got {cargo_mass!r}")
    if cargo_mass < 0 or cargo_mass > vehicle.cargo.max_mass:
        raise InputError(
            f"cargo mass {shown(cargo_mass)} kg is outside 0..{shown(vehicle.cargo.max_mass)} kg (cargo.max_mass)"
        )


_SECTIONS: dict[str, type] = {
    "body": BodyParameters,
    "front": AxleParameters,
    "rear": AxleParameters,
    "cargo": CargoParameters,
    "tire": TireParameters,
    "engine": EngineParameters,
    "driveline": DrivelineParameters,
    "cruise": CruiseParameters,
    "aero": AeroParameters,
    "bushings": BushingParameters,
    "actuator": ActuatorParameters,
}


def _checked_number(
    name: str, number: Any, non_negative: bool, reference: float | None = None, at_most: float | None = None
) -> float:
    """``number`` as a float; InputError naming ``name`` unless it is a finite number ≥ 0 (> 0 unless
    ``non_negative``) within ``VEHICLE_RANGE`` of ``reference`` (the thesis truck's value) or, for a share such
    as an efficiency, at most ``at_most`` (then ``reference`` is not used)."""
    if isinstance(number, bool) or not isinstance(number, (int, float)):
        raise InputError(f"{name} must be a number, got {number!r}")
    if not math.isfinite(number) or number < 0 or (number == 0 and not non_negative):
        kind = "non-negative" if non_negative else "positive"
        raise InputError(f"{name} must be {kind} and finite, got {number!r}")
    if at_most is not None:
        if number > at_most:
            raise InputError(f"{name} must be at most {shown(at_most)} (1 is ideal), got {shown(number)}")
        return float(number)
    if reference is not None:
        scale = reference if reference > 0 else 1.0  # a default of 0 (rolling_c1, N): 1 in its unit
        low, high = (0.0 if non_negative else scale / VEHICLE_RANGE), scale * VEHICLE_RANGE
        if not low <= number <= high:
            raise InputError(
                f"{name} = {shown(number)} is out of range: {shown(low)}..{shown(high)} ({VEHICLE_RANGE:g} times "
                f"the thesis truck's {shown(reference)} either way)"
            )
    return float(number)


def check_vehicle(vehicle: Vehicle, source: str = "vehicle") -> None:
    """InputError naming the first value of ``vehicle`` that a vehicle file could not give: not a finite number,
    or beyond ``VEHICLE_RANGE`` of the thesis truck's (a Vehicle built in Python is checked as a file is)."""
    defaults = Vehicle()
    for section in _SECTIONS:
        base, mine = getattr(defaults, section), getattr(vehicle, section)
        for item in dataclasses.fields(base):
            name = f"{source}: {section}.{item.name}"
            non_negative = bool(item.metadata.get("non_negative"))
            value, reference = getattr(mine, item.name), getattr(base, item.name)
            if isinstance(reference, tuple):
                for number in value:
                    _checked_number(name, number, non_negative, max(reference))
            else:
                _checked_number(name, value, non_negative, reference, item.metadata.get("at_most"))


def vehicle_from_dict(data: dict[str, Any], source: str = "vehicle") -> Vehicle:
    """Build a Vehicle from the vehicle file's tables; keys left out keep the defaults.

    Raises
    ------
    ValueError
        Naming the key for an unknown section or key, a non-numeric value, a value that is not positive
        (or, where 0 is meaningful, not non-negative) and finite, or lists that do not fit together.
    """
    defaults = Vehicle()
    built: dict[str, Any] = {}
    for section, value in data.items():
        if section not in _SECTIONS:
            raise InputError(f"{source}: unknown section [{section}] (expected one of {', '.join(_SECTIONS)})")
        if not isinstance(value, dict):
            raise InputError(f"{source}: {section} must be a table [{section}]")
        base = getattr(defaults, section)
        fields = {f.name: f for f in dataclasses.fields(base)}
        changes: dict[str, Any] = {}
        for key, number in value.items():
            if key not in fields:
                raise InputError(f"{source}: unknown key {section}.{key}")
            name = f"{source}: {section}.{key}"
            non_negative = bool(fields[key].metadata.get("non_negative"))
            if isinstance(getattr(base, key), tuple):
                if not isinstance(number, list) or not number:
                    raise InputError(f"{name} must be a list of numbers, got {number!r}")
                reference = max(getattr(base, key))
                changes[key] = tuple(_checked_number(name, item, non_negative, reference) for item in number)
            else:
                at_most = fields[key].metadata.get("at_most")
                changes[key] = _checked_number(name, number, non_negative, getattr(base, key), at_most)
        try:
            built[section] = dataclasses.replace(base, **changes)
        except ValueError as error:
            raise InputError(f"{source}: {error}") from None
    vehicle = dataclasses.replace(defaults, **built)
    if vehicle.cargo.cg_from_rear_axle >= vehicle.wheelbase:
        raise InputError(f"{source}: cargo.cg_from_rear_axle must lie inside the wheelbase")
    return vehicle


def load_vehicle(path: str | Path | None = None) -> Vehicle:
    """Read a vehicle TOML file (SI units, every key optional); ``None`` gives the thesis's truck."""
    if path is None:
        return Vehicle()
    path = Path(path)
    try:
        text = read_input_text(path, "vehicle file")
    except FileNotFoundError:
        raise InputError(f"vehicle file not found: {path}") from None
    except OSError as error:
        raise InputError(f"cannot read vehicle file {path}: {error.strerror}") from None
    except UnicodeDecodeError as error:
        raise InputError(f"vehicle file {path} is not TOML text: byte {error.start} is not UTF-8") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise InputError(f"vehicle file {path} is not valid TOML: {error}") from None
    return vehicle_from_dict(data, source=str(path))


def vehicle_to_toml(vehicle: Vehicle) -> str:
    """The vehicle file that reads back as ``vehicle``."""
    lines = []
    for section in _SECTIONS:
        lines.append(f"[{section}]")
        for key, value in dataclasses.asdict(getattr(vehicle, section)).items():
            lines.append(f"{key} = {list(value)!r}" if isinstance(value, tuple) else f"{key} = {value!r}")
        lines.append("")
    return "\n".join(lines)
